# A downward focus scan through the gripper tips and the beads (Section 3.3, Figures 7-8):
# 20 frames one revolution (22.2 um) apart, tips in focus at frame 3, beads at frame 16,
# so the tips are |16 - 3| x 22.2 = 288.6 um above the particles' plane (Eq. 9).
defaults:
  - /schema/dataset/synth_two_plane@_here_
  - _self_
