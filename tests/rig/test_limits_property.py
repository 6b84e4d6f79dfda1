"""Voltage, speed and Z limits hold under any sequence of commands (property tests)."""

from __future__ import annotations

import math

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from rig_helpers import HAVE_MMCORE, NO_MMCORE, mm_rig, sim_rig

from workbench.rig.errors import LimitReached
from workbench.rig.protocols import MAX_SPEED_MM_S

anything = st.floats(allow_nan=True, allow_infinity=True, width=64)
moderate = st.floats(min_value=-2_000.0, max_value=2_000.0, allow_nan=False)

commands = st.lists(
    st.one_of(
        st.tuples(st.just("volt"), anything),
        st.tuples(st.just("speed"), st.one_of(anything, st.floats(0.01, 3.0))),
        st.tuples(st.just("z_to"), st.one_of(anything, moderate)),
        st.tuples(st.just("z_by"), moderate),
        st.tuples(st.just("xy_by"), st.tuples(moderate, moderate)),
        st.tuples(st.just("platform"), st.one_of(anything, st.floats(-3.5, 3.5))),
        st.tuples(st.just("sleep"), st.floats(0.0, 0.3)),
        st.tuples(st.just("stop"), st.none()),
    ),
    min_size=1,
    max_size=25,
)


def _apply(rig, cmd, arg) -> None:
    if cmd == "volt":
        rig.gripper.set_voltage_v(arg)
    elif cmd == "speed":
        rig.stage.set_speed_mm_s(arg)
    elif cmd == "z_to":
        rig.stage.move_to_um(z=arg, wait=False)
    elif cmd == "z_by":
        rig.stage.move_by_um(dz=arg, wait=False)
    elif cmd == "xy_by":
        rig.stage.move_by_um(arg[0], arg[1], wait=False)
    elif cmd == "platform":
        rig.platform.set_velocity_mm_s(arg)
    elif cmd == "sleep":
        rig.clock.sleep_s(arg)
    else:
        rig.stage.stop()


def _check(rig, world=None) -> None:
    v = rig.gripper.voltage_v()
    assert 0.0 <= v <= 100.0
    assert 0.0 < rig.stage.speed_mm_s <= MAX_SPEED_MM_S
    assert all(abs(c) <= MAX_SPEED_MM_S for c in rig.platform.velocity_mm_s())
    z = rig.stage.position_um()[2]
    assert z >= rig.stage.z_min_um - 1e-6
    if world is not None:  # the physical truth behind the devices
        assert world.tips_z_um >= world.spec.z_ref_um - 1e-6
        assert world.stage_target[2] >= rig.stage.z_min_um - 1e-6
        assert world.last_stage_speed_um_s <= MAX_SPEED_MM_S * 1000.0 + 1e-6
        assert (
            world.spec.jaws.closed_um
            <= world.spec.jaws.opening_um(world.voltage_v)
            <= world.spec.jaws.open_um
        )


def _run(rig, world, sequence) -> None:
    rig.stage.home()
    for cmd, arg in sequence:
        try:
            _apply(rig, cmd, arg)
        except LimitReached:
            pass  # refused: the point is that nothing unsafe happened
        _check(rig, world)
    rig.clock.sleep_s(1.0)  # let the last move run out
    _check(rig, world)


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(sequence=commands)
def test_limits_hold_on_the_sim_rig(sequence):
    rig, world = sim_rig(concentration_per_mm2=2.0)
    _run(rig, world, sequence)


@pytest.mark.skipif(not HAVE_MMCORE, reason=NO_MMCORE)
@settings(
    max_examples=12,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture],
)
@given(
    sequence=st.lists(st.tuples(st.sampled_from(["volt", "speed", "z_to", "z_by"]), anything), max_size=12)
)
def test_limits_hold_on_micro_manager_demo_devices(mm_core, sequence):
    rig = mm_rig(mm_core)
    rig.stage.home()
    for cmd, arg in sequence:
        try:
            _apply(rig, cmd, arg)
            if cmd.startswith("z"):
                rig.stage.wait()
        except LimitReached:
            pass
        _check(rig)
        # what MMCore itself reports: the DA input is the amplifier voltage over its gain of 10
        da = float(mm_core.getProperty("Amplifier", "Voltage"))
        assert 0.0 <= da <= 10.0 and not math.isnan(da)
