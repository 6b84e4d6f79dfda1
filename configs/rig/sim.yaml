# @package rig
# The simulated rig (rig.sim): one physical world (platform flow, flexible arms and their notch,
# jaws, grip and adhesion, synthetic optics) behind the device protocols, on a virtual clock.
#   workbench experiment=grasp_trials rig=sim rig.faults.drop_frame_p=0.05
defaults:
  - /schema/rig/sim@_here_
  - _self_
