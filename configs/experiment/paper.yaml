# Everything the paper reports, one workbench run per step (make reproduce runs this,
# then workbench-report). Each step gets the paper run's seed.
defaults:
  - /schema/experiment/paper@_here_
  - _self_
name: paper
steps:
  focus_compare: [experiment=focus_compare]
  depth_estimation: [experiment=depth_estimation]
  # the paper's conditions (0.6 mm/s) at three densities, with rotation, adhesion and the drift sweep
  tracking_compare:
    - experiment=tracking_compare
    - experiment.print_table=false
    - "experiment.only_sequences=[paper_drift_sparse,paper_drift,paper_drift_dense,drift_0p2,drift_1p0,drift_1p5,rotation,adhesion]"
  # 10 grasp trials at 0.6 mm/s on the simulated rig (the paper: 8 of 10, under 50 s)
  grasp_trials: [experiment=grasp_trials, rig=sim]
