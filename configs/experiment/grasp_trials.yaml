# @package _global_
# Grasp trials on the rig (Section 5): N trials per condition, each logged to the SQLite trial log
# as it runs; trials_summary.csv gives success rates with Wilson 95% intervals and the median time
# to grip. The paper: 8 of 10 at 0.6 mm/s, under 50 s from the coarse search to the grip.
#   workbench experiment=grasp_trials                                  (rig=sim, 10 trials at 0.6 mm/s)
#   workbench experiment=grasp_trials experiment.speeds_mm_s=[0.2,0.6,1.0,1.5] experiment.concentrations_per_mm2=[5,13,26]
#   workbench experiment=grasp_trials rig=mmcore rig.config_file=/path/to/MMConfig.cfg
# Stop at any step: Ctrl-C, or create the stop file (experiment.stop_file, results/STOP by default).
defaults:
  - /schema/experiment/grasp_trials@experiment
  - /rig: sim
  - _self_

experiment:
  name: grasp_trials
