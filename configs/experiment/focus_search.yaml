# @package _global_
# Peak-search strategies on the virtual focus drive: global scan, coarse-to-fine, hill
# climbing, Fibonacci, golden section and Brent, each with and without a parabolic
# refinement, per measure and SNR, on a single-peak and a two-peak (tips above beads) curve.
#   workbench experiment=focus_search experiment.snr_db=[null,26,15]
defaults:
  - /schema/experiment/focus_search@experiment
  - _self_
experiment:
  name: focus_search
