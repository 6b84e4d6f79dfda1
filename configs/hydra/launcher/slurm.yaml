# A Slurm cluster through submitit (Hydra's submitit launcher): one array job per sweep.
#   workbench -m hydra/launcher=slurm hydra.launcher.partition=cpu experiment=focus_noise_sweep seed=range(100)
# Each job writes only its own run directory (hydra.sweep.dir/N); submitit's logs go
# to hydra.sweep.dir/.submitit/. The results folder must be on a filesystem the
# nodes share. Values below are a start for the workbench's CPU-only jobs; every
# field of the plugin's SlurmQueueConf can be overridden on the command line.
defaults:
  - submitit_slurm

timeout_min: 60
cpus_per_task: 1
mem_gb: 4
tasks_per_node: 1
nodes: 1
array_parallelism: 64
# Environment the workbench's own .venv expects on the node, e.g.
#   hydra.launcher.setup='[source /path/to/workbench/.venv/bin/activate]'
setup: null
