# @package rig
# Micro-Manager's demo devices (mm-test-adapters, offline): DCam, two DStage (focus, manipulator Z),
# two DXYStage (manipulator, platform) and D-DA (amplifier input). The demo Z stages accept about
# +-300 um, hence the small travels; the demo camera cannot see a gripper, so trials end as classified
# failures (see rig/mmcore.py). A virtual clock keeps a demo trial short.
defaults:
  - /schema/rig/mmcore@_here_
  - _self_
config_file: null
stage_travel_um: [-15000.0, 15000.0, -15000.0, 15000.0, -300.0, 300.0]
focus_travel_um: [-300.0, 300.0]
z_reference_um: -250.0
start_z_um: 100.0
start_focus_um: 150.0
safe_raise_um: 100.0
clock: virtual
