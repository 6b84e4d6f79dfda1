# The workbench's top-level config. Pick one option per group on the command line:
#   workbench experiment=focus_compare dataset=tiff_stack dataset.path=my_stack.tif noise=none
defaults:
  - workbench_schema
  - noise: paper_26db  # before dataset: a recorded dataset's option sets noise=none
  - dataset: synth_stack
  - focus: paper
  - experiment: focus_compare
  - optional local: default
  - _self_

seed: 0

hydra:
  run:
    dir: ${paths.results}/${experiment.name}/${now:%Y-%m-%d_%H-%M-%S}
  sweep:
    dir: ${paths.results}/multirun/${experiment.name}/${now:%Y-%m-%d_%H-%M-%S}
    subdir: ${hydra.job.num}
  job:
    # the run's log is workbench.log, whichever module starts the Hydra application
    name: workbench
    chdir: false
  callbacks:
    # a sweep whose launcher cannot run here (plugin not installed, Slurm off a cluster): one line, exit 2
    launcher_check:
      _target_: workbench.app.LauncherCheck
    # the folders a run or sweep creates, removed again when it fails
    new_folders:
      _target_: workbench.app.NewFolders
    # a sweep's jobs done / total in the launching process; the run's progress=false for every bar
    progress:
      _target_: workbench.progress.SweepProgress
