# A generated focus stack with the paper's Figure 4 geometry: 29 frames,
# 22.2 um apart (one focus-drive revolution), best focus at frame 12.
defaults:
  - /schema/dataset/synth_stack@_here_
  - _self_
