# @package _global_
# Every focus measure x SNR x scene (beads, tips, both, sparse, dense) for one seed.
# A Hydra multirun sweeps SNR and seed; `python -m workbench.collect DIR` joins the runs:
#   workbench -m experiment=focus_noise_sweep noise=snr noise.snr_db=10,15,20,26,30,40 seed=0,1,2
#   workbench -m experiment=focus_noise_sweep noise=none seed=0,1,2
#   python -m workbench.collect results/multirun/focus_noise_sweep
# Faster (each clean stack rendered once per run, all levels inside it):
#   workbench -m experiment=focus_noise_sweep 'experiment.snr_levels=[null,40,30,26,20,15,10]' seed=0,1,2
defaults:
  - /schema/experiment/focus_noise_sweep@experiment
  - override /focus: all
  - _self_
experiment:
  name: focus_noise_sweep
