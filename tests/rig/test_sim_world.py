"""The simulated world's physics: arms and reference plane, grip, lift, flush, adhesion, optics."""

from __future__ import annotations

import numpy as np
import pytest
from rig_helpers import sim_rig

from workbench.focus import score
from workbench.imaging import as_float_image
from workbench.rig.errors import LimitReached
from workbench.rig.sim import WorldSpec, make_sim_rig


def _bead_between_jaws(rig, world, d_um=40.0):
    """Put one bead (of the world's first) centred in the open jaw gap, the tips lowered to its equator."""
    rig.stage.home()
    rig.gripper.set_voltage_v(100.0)  # 90 um gap
    z_stage = world.spec.floor_stage_z_um + d_um / 2.0
    rig.stage.move_to_um(z=z_stage)
    gx, gy = world.tips_xy_um()
    world.xy[0] = (gx, gy - 10.0)
    world.d_um[0] = d_um
    world.r_um[0] = d_um / 2.0
    world.z_um[0] = world.rest_z_um[0] = d_um / 2.0
    world.group[0] = world.group.max() + 1  # a group of its own
    world.jitter_um[:] = 0.0
    return 0


def test_arms_touch_the_floor_first_and_the_stage_refuses_below_the_reference_plane():
    rig, world = sim_rig(concentration_per_mm2=0.0)
    rig.stage.home()
    s = world.spec
    rig.stage.move_to_um(z=s.floor_stage_z_um + s.arm_reach_um + 5.0)
    assert not world.arms_down
    rig.stage.move_to_um(z=s.floor_stage_z_um + s.arm_reach_um - 5.0)
    assert world.arms_down  # bent on the floor, the tips still 35 um above it
    with pytest.raises(LimitReached, match="reference plane"):
        rig.stage.move_to_um(z=s.floor_stage_z_um + s.z_ref_um - 0.5)
    assert world.tips_z_um == pytest.approx(s.arm_reach_um - 5.0)


def test_closing_holds_the_bead_which_then_rides_with_the_gripper():
    rig, world = sim_rig(concentration_per_mm2=0.0 + 1.0)
    i = _bead_between_jaws(rig, world)
    rig.gripper.set_voltage_v(0.0)
    assert world.held_ids() == [i]
    assert world.opening_um() == pytest.approx(40.0)  # the jaws stall on the 40 um bead
    x0, y0 = world.bead_xy_um(i)
    rig.stage.move_by_um(400.0, 400.0, 150.0)
    x1, y1 = world.bead_xy_um(i)
    assert (x1 - x0, y1 - y0) == pytest.approx((400.0, 400.0), abs=1e-6)
    assert world.z_um[i] == pytest.approx(20.0 + 150.0)
    rig.stage.move_by_um(dz=-150.0)
    rig.gripper.set_voltage_v(100.0)
    assert world.held_ids() == [] and world.z_um[i] == pytest.approx(20.0)


def test_a_bead_stuck_to_a_jaw_goes_with_a_slow_move_and_is_flushed_by_a_fast_one():
    rig, world = make_sim_rig(WorldSpec(concentration_per_mm2=1.0, jaw_adhesion=1.0), seed=3)
    i = _bead_between_jaws(rig, world)
    rig.gripper.set_voltage_v(0.0)
    rig.gripper.set_voltage_v(100.0)
    assert world.held_ids() == [i]  # stuck to a jaw although the jaws opened
    rig.stage.set_speed_mm_s(1.0)
    rig.stage.move_by_um(0.0, -200.0)
    assert world.held_ids() == [i]
    rig.stage.set_speed_mm_s(3.0)
    rig.stage.move_by_um(0.0, -500.0)  # the paper's flush: fast along -Y
    assert world.held_ids() == []


def test_a_bead_outside_the_gap_or_off_level_is_not_gripped():
    rig, world = sim_rig(concentration_per_mm2=1.0)
    i = _bead_between_jaws(rig, world)
    world.xy[i, 0] += 40.0  # off the gap's centre by 40 um: under a jaw
    rig.gripper.set_voltage_v(0.0)
    assert world.held_ids() == []
    rig.gripper.set_voltage_v(100.0)
    world.xy[i, 0] -= 40.0
    rig.stage.move_by_um(dz=40.0)  # tips 40 um above the equator
    rig.gripper.set_voltage_v(0.0)
    assert world.held_ids() == []


def test_adhering_beads_are_gripped_together():
    rig, world = sim_rig(concentration_per_mm2=1.0)
    i = _bead_between_jaws(rig, world)
    j = 1
    world.xy[j] = world.xy[i] + (0.0, 40.5)  # touching, just in front of the gap
    world.z_um[j] = world.rest_z_um[j] = 20.0
    world.r_um[j], world.d_um[j] = 20.0, 40.0
    world.group[j] = world.group[i]
    rig.gripper.set_voltage_v(0.0)
    assert sorted(world.held_ids()) == [i, j]


def test_beads_trapped_in_the_notch_are_sheltered_from_the_flow():
    rig, world = make_sim_rig(WorldSpec(concentration_per_mm2=13.0, speed_mm_s=0.6), seed=5)
    rig.stage.home()
    rig.platform.set_velocity_mm_s(0.6)
    s = world.spec
    rig.stage.move_to_um(z=s.floor_stage_z_um + 20.0)
    trapped = np.flatnonzero(world.trapped)
    free = np.flatnonzero(~world.trapped & (np.abs(world.xy[:, 1]) < 200) & (world.xy[:, 0] < -1200))
    assert trapped.size > 0 and free.size > 0
    x0 = world.xy.copy()
    rig.clock.sleep_s(1.0)
    dx = world.xy[:, 0] - x0[:, 0]
    assert np.allclose(dx[free], 600.0, atol=1.0)  # the platform's 0.6 mm/s
    assert np.all(np.abs(dx[trapped]) <= s.leak * 600.0 + 1.0)  # the notch lets through a tenth of it


def test_the_camera_blurs_with_the_focus_drive():
    rig, _world = sim_rig()
    tips_in_focus = score("e_phf2", as_float_image(rig.camera.snap()))
    rig.focus.move_by_revolutions(-5)  # 111 um below the tips
    blurred = score("e_phf2", as_float_image(rig.camera.snap()))
    assert tips_in_focus > blurred
    assert rig.camera.snap().shape == (480, 640)
