# A generated tracking sequence: 25 beads per field drifting with the platform at the paper's
# 0.6 mm/s (24.1 px/frame at 10 Hz) orthogonal to the gripper axis, 0.5 px jitter, 30 frames.
#   workbench experiment=tracking_compare dataset.n_frames=20 dataset.jitter_px=1.0
defaults:
  - /schema/dataset/synth_sequence@_here_
  - _self_
