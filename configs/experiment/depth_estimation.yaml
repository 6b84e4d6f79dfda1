# @package _global_
# Two-plane identification and depth between the gripper tips and the particles
# (Section 3.3, Eq. 9, Figures 7 and 8). On recorded data:
#   workbench experiment=depth_estimation dataset=tiff_stack dataset.path=scan.tif \
#       dataset.z_step_um=22.2 noise=none experiment.template=tips.tif
defaults:
  - /schema/experiment/depth_estimation@experiment
  - override /dataset: synth_two_plane
  - _self_
experiment:
  name: depth_estimation
