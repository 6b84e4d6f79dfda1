# @package rig
# Micro-Manager (pymmcore-plus): your lab's own configuration file, any valid .cfg:
#   workbench experiment=grasp_trials rig=mmcore rig.config_file=/path/to/MMConfig.cfg
#   WORKBENCH_MM_CONFIG=/path/to/MMConfig.cfg workbench experiment=grasp_trials rig=mmcore
#   workbench --config-dir ~/my-lab-configs experiment=grasp_trials rig=my_lab
# (the environment variable keeps the machine's file out of the repo; so does a rig option of the
# lab's own, ~/my-lab-configs/rig/my_lab.yaml = "# @package rig", "defaults: [mmcore, _self_]",
# "config_file: /path/to/MMConfig.cfg" and its rig.devices: docs/tutorials/microscope.md; not
# configs/local/default.yaml, read by rig=sim runs too). The rig's roles take the core's Camera, Focus
# and XYStage (the platform); the manipulator's stages and the amplifier input are detected when one
# device of the type is left, or named: rig.devices.stage_xy=LABEL rig.devices.stage_z=LABEL
# rig.devices.amplifier=LABEL rig.devices.amplifier_property=Volts. With no file it loads the
# offline demo devices of mm-test-adapters, for which rig=mmcore_demo sets the demo stages' travel.
defaults:
  - /schema/rig/mmcore@_here_
  - _self_
config_file: ${oc.env:WORKBENCH_MM_CONFIG,null}
