# The workbench's online LAP linker for diffusing particles (Jaqaman et al. 2008's one-to-one
# assignment frame by frame, gap closing over lap_memory_frames with the radius grown as sqrt(g+1),
# an adaptive radius from each track's last lap_step_history steps). It predicts only a uniform drift
# given in lap_drift_px (px per frame): on the paper's platform, lap_drift_px=[24.1,0.0].
defaults:
  - /schema/tracker@_here_
  - _self_
kind: lap
search_radius_px: 3.0
