# Parallel jobs on one machine (Hydra's joblib launcher, loky processes).
#   workbench -m hydra/launcher=joblib hydra.launcher.n_jobs=2 experiment=focus_noise_sweep seed=range(10)
# Each job runs in its own process and writes only its own run directory
# (hydra.sweep.dir/N). n_jobs: -1 uses every core.
_target_: hydra_plugins.hydra_joblib_launcher.joblib_launcher.JoblibLauncher
n_jobs: -1
backend: null
prefer: processes
require: null
verbose: 0
timeout: null
pre_dispatch: 2*n_jobs
batch_size: auto
temp_folder: null
max_nbytes: null
mmap_mode: r
