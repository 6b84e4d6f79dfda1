# @package rig
# Micro-Manager (pymmcore-plus): name your configuration file and the device labels in it:
#   workbench experiment=grasp_trials rig=mmcore rig.config_file=/path/to/MMConfig.cfg
#   WORKBENCH_MM_CONFIG=/path/to/MMConfig.cfg workbench experiment=grasp_trials rig=mmcore
# (the environment variable keeps the machine's file out of the repo, as does a git-ignored
# configs/local/default.yaml setting rig.config_file). With no file it loads the offline
# demo devices of mm-test-adapters, for which rig=mmcore_demo sets the demo stages' travel.
defaults:
  - /schema/rig/mmcore@_here_
  - _self_
config_file: ${oc.env:WORKBENCH_MM_CONFIG,null}
