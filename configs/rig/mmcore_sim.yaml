# @package rig
# The simulated world of rig=sim loaded into a Micro-Manager core (pymmcore-plus's unicore Python
# devices), so every trial runs through MMCore's own calls, as on a lab's microscope. The world's
# keys are rig=sim's (rig.optics.na, rig.jaws.*, ...); the Micro-Manager backend's are under
# rig.core (rig.core.exposure_ms, rig.core.timeout_s, rig.core.devices.*); the world sets the
# stages' travels and reference plane.
#   workbench experiment=grasp_trials rig=mmcore_sim
defaults:
  - /schema/rig/mmcore_sim@_here_
  - _self_
