# laptrack's LAP linking (Jaqaman et al. 2008; a peer, the 'peers' extra) as it is: frame-to-frame
# assignment on squared distances up to the search radius, no predictor, no gap closing (as trackpy's
# memory=0): the radius must cover the 24.1 px/frame drift. laptrack_gap_frames=2 closes gaps.
defaults:
  - /schema/tracker@_here_
  - _self_
kind: laptrack
search_radius_px: 30.0
