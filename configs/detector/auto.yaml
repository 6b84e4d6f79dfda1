# @package _global_
# Size and polarity from the first frames: small spots of one polarity to the spot locator,
# rings and beads wider than 4 px to the refined Hough transform (workbench.tracking.spots).
# Pick one on the command line: detector=auto (default of experiment=track), detector=spots, detector=hough.
defaults:
  - /schema/detector@experiment.detector
  - _self_

experiment:
  detector:
    kind: auto
