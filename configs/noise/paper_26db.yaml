# The paper's noise (Section 3.2): Gaussian, variance 0.0008 on [0, 1] images,
# clipped; 26 +/- 0.2 dB by Eq. 8 on its images (and on the default synthetic stack).
defaults:
  - /schema/noise@_here_
  - _self_
kind: variance
variance: 0.0008
