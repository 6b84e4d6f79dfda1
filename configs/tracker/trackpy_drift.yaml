# trackpy.link with its drift predictor (trackpy.predict.DriftPredict): the mean displacement of
# the particles linked in the previous frames shifts the search. The first link needs the wide range.
defaults:
  - /schema/tracker@_here_
  - _self_
kind: trackpy
search_radius_px: 30.0
trackpy_predictor: drift
