# trackpy.link as it is (a peer; needs the 'peers' extra), no predictor: the search range
# must cover the 24.1 px/frame drift.
defaults:
  - /schema/tracker@_here_
  - _self_
kind: trackpy
search_radius_px: 30.0
trackpy_predictor: none
