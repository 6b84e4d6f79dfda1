# @package _global_
# The paper's beads: circular Hough transform refined to sub-pixel (radius 5-11 px at 2.49 um/px).
# Pick one on the command line: detector=auto (default of experiment=track), detector=spots, detector=hough.
defaults:
  - /schema/detector@experiment.detector
  - _self_

experiment:
  detector:
    kind: hough
