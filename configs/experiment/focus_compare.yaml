# @package _global_
# The paper's comparison of focus functions (Section 3.2, Figures 5 and 6).
defaults:
  - /schema/experiment/focus_compare@experiment
  - _self_
experiment:
  name: focus_compare
