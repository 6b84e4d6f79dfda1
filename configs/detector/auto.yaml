# @package _global_
# Size and polarity from the first frames: spots of one polarity (visible extent up to 6 px, radius
# up to 7 px by the scale-normalised Laplacian of Gaussian) to the spot locator, rings and larger
# beads to the refined Hough transform (workbench.tracking.spots).
# Pick one on the command line: detector=auto (default of experiment=track), detector=spots, detector=hough.
defaults:
  - /schema/detector@experiment.detector
  - _self_

experiment:
  detector:
    kind: auto
