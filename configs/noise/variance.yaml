# Noise of a fixed variance on the [0, 1] scale.
#   workbench noise=variance noise.variance=0.002
defaults:
  - /schema/noise@_here_
  - _self_
kind: variance
variance: 0.0008
