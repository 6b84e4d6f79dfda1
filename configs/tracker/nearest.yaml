# Nearest neighbour, one-to-one (linear_sum_assignment), no drift estimate: the naive peer.
# The search radius has to cover the paper's 24.1 px/frame drift.
defaults:
  - /schema/tracker@_here_
  - _self_
kind: nearest
search_radius_px: 30.0
