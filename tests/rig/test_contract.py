"""Contract tests: one set of tests against the protocols, run for the sim and the Micro-Manager devices."""

from __future__ import annotations

import math

import numpy as np
import pytest

from workbench.rig.errors import LimitReached, NotHomed
from workbench.rig.protocols import MAX_SPEED_MM_S


def test_camera_snaps_frames_of_its_shape(any_rig):
    frame = any_rig.camera.snap()
    assert frame.shape == any_rig.camera.shape
    assert frame.dtype in (np.uint8, np.uint16)
    assert frame.std() > 0  # a real picture, not a blank buffer


def test_camera_exposure_round_trips_and_refuses_nonsense(any_rig):
    any_rig.camera.set_exposure_ms(12.5)
    assert any_rig.camera.exposure_ms == pytest.approx(12.5)
    for bad in (0.0, -1.0, math.nan, 20_000.0):
        with pytest.raises(LimitReached):
            any_rig.camera.set_exposure_ms(bad)
    assert any_rig.camera.exposure_ms == pytest.approx(12.5)


def test_stage_refuses_to_move_before_homing(any_rig):
    with pytest.raises(NotHomed):
        any_rig.stage.move_to_um(10.0, 0.0)


def test_stage_moves_to_and_by_in_um(any_rig):
    stage = any_rig.stage
    stage.home()
    x, y, z = stage.position_um()
    stage.move_to_um(x + 120.0, y - 80.0, z + 30.0)
    assert stage.position_um() == pytest.approx((x + 120.0, y - 80.0, z + 30.0), abs=0.05)
    stage.move_by_um(-20.0, 10.0, -5.0)
    assert stage.position_um() == pytest.approx((x + 100.0, y - 70.0, z + 25.0), abs=0.05)
    assert not stage.is_moving()


def test_stage_refuses_z_below_the_reference_plane_and_stays(any_rig):
    stage = any_rig.stage
    stage.home()
    before = stage.position_um()
    with pytest.raises(LimitReached, match="reference plane"):
        stage.move_to_um(z=stage.z_min_um - 1.0)
    assert stage.position_um() == pytest.approx(before, abs=0.05)
    stage.move_to_um(z=stage.z_min_um)  # exactly on the plane is allowed
    assert stage.position_um()[2] == pytest.approx(stage.z_min_um, abs=0.05)


def test_stage_refuses_travel_and_speed_limits(any_rig):
    stage = any_rig.stage
    stage.home()
    with pytest.raises(LimitReached, match="travel"):
        stage.move_to_um(x=stage.travel["x"].high_um + 1.0)
    with pytest.raises(LimitReached):
        stage.move_to_um(y=math.inf)
    stage.set_speed_mm_s(2.0)
    for bad in (MAX_SPEED_MM_S + 0.01, 0.0, -1.0, math.nan):
        with pytest.raises(LimitReached):
            stage.set_speed_mm_s(bad)
    assert stage.speed_mm_s == 2.0
    stage.set_speed_mm_s(MAX_SPEED_MM_S)
    assert stage.speed_mm_s == MAX_SPEED_MM_S


def test_focus_drive_revolutions_and_steps(any_rig):
    focus = any_rig.focus
    assert focus.revolutions_to_um(13) == pytest.approx(288.6)  # Eq. 9 with the paper's 16 - 3 revolutions
    assert focus.steps_to_um(200) == pytest.approx(22.2)
    focus.move_to_um(0.0)
    focus.move_by_revolutions(1)
    assert focus.position_um() == pytest.approx(22.2, abs=0.06)
    focus.move_by_steps(-100)
    assert focus.position_um() == pytest.approx(11.1, abs=0.06)
    with pytest.raises(LimitReached):
        focus.move_by_steps(0.5)
    with pytest.raises(LimitReached, match="travel"):
        focus.move_to_um(focus.travel.high_um + 10.0)


def test_gripper_voltage_is_clamped_to_0_100_v(any_rig):
    g = any_rig.gripper
    assert g.set_voltage_v(150.0) == 100.0
    assert g.voltage_v() == pytest.approx(100.0)
    assert g.opening_um() == pytest.approx(90.0)  # 20-90 um at 0-100 V (Section 2.1)
    assert g.set_voltage_v(-7.0) == 0.0
    assert g.voltage_v() == pytest.approx(0.0)
    assert g.opening_um() == pytest.approx(20.0)
    assert g.open_to_um(55.0) == pytest.approx(50.0)
    with pytest.raises(LimitReached):
        g.set_voltage_v(math.nan)
    assert g.voltage_v() == pytest.approx(50.0, abs=1e-3)


def test_platform_moves_at_constant_velocity_and_stops(any_rig):
    p = any_rig.platform
    with pytest.raises(LimitReached):
        p.set_velocity_mm_s(3.5)
    x0, y0 = p.position_um()
    p.set_velocity_mm_s(0.6)
    assert p.velocity_mm_s() == (0.6, 0.0)
    any_rig.clock.sleep_s(0.5)
    x1, y1 = p.position_um()
    assert x1 - x0 == pytest.approx(300.0, abs=1.0)
    assert y1 == pytest.approx(y0, abs=0.05)
    p.stop()
    assert p.velocity_mm_s() == (0.0, 0.0)
    any_rig.clock.sleep_s(0.5)
    assert p.position_um()[0] == pytest.approx(x1, abs=0.05)


def test_clock_sleeps_in_rig_time(any_rig):
    t0 = any_rig.clock.now_s()
    any_rig.clock.sleep_s(0.25)
    assert any_rig.clock.now_s() - t0 == pytest.approx(0.25, abs=1e-9)
    with pytest.raises(LimitReached):
        any_rig.clock.sleep_s(-0.1)


def test_make_safe_stops_raises_and_rests_the_jaws(any_rig):
    rig = any_rig
    rig.stage.home()
    rig.gripper.set_voltage_v(80.0)
    rig.platform.set_velocity_mm_s(0.6)
    z0 = rig.stage.position_um()[2]
    assert not rig.is_safe()
    assert rig.make_safe() == []
    assert rig.is_safe()
    assert rig.gripper.voltage_v() == pytest.approx(rig.safe_voltage_v)
    assert rig.platform.velocity_mm_s() == (0.0, 0.0)
    z1 = rig.stage.position_um()[2]
    assert z1 >= min(z0 + rig.safe_raise_um, rig.stage.travel["z"].high_um) - 0.05 or z1 >= rig.safe_z_um
