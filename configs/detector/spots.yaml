# @package _global_
# Small bright or dark spots (radius 2-6 px; Crocker & Grier): radius_px=[r,r] or radius_um=[r,r],
# polarity bright or dark, min_snr the least peak over noise.
# Pick one on the command line: detector=auto (default of experiment=track), detector=spots, detector=hough.
defaults:
  - /schema/detector@experiment.detector
  - _self_

experiment:
  detector:
    kind: spots
    radius_px: [5.0, 5.0]
