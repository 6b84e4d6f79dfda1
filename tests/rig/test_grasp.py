"""The nine-step grasp procedure on the simulated rig: a grip, its determinism, stops and faults."""

from __future__ import annotations

import math
import os
import signal

import numpy as np
import pytest

from workbench.rig.grasp import PHASES, GraspProcedure, GraspSpec, OperatorStop
from workbench.rig.sim import FaultSpec, WorldSpec, make_sim_rig
from workbench.rig.trial_log import TrialLog
from workbench.rig.trials import REASONS, Condition, Judge, run_trials, summarise


def _make(**spec):
    def make(cond, ss):
        return make_sim_rig(
            WorldSpec(
                speed_mm_s=cond.speed_mm_s,
                concentration_per_mm2=cond.concentration_per_mm2,
                adhesion=cond.adhesion,
                jitter_px=cond.jitter_px,
                **spec,
            ),
            seed=ss,
        )

    return make


def _trial(seed_trial=(0, 2), stop=None, sink=None, **spec):
    """One trial at the paper's 0.6 mm/s; returns (outcome, judge, rig, world, events)."""
    rig, world = make_sim_rig(WorldSpec(**spec), seed=np.random.SeedSequence(list(seed_trial)))
    judge = Judge(world)
    events = []

    def record(phase, kind, data):
        judge(phase, kind, data)
        events.append((round(rig.clock.now_s(), 6), phase, kind, dict(data)))
        if sink is not None:
            sink(phase, kind, data)

    rig.platform.set_velocity_mm_s(0.6)
    outcome = GraspProcedure(rig, GraspSpec(), stop=stop, events=record).run()
    return outcome, judge, rig, world, events


@pytest.fixture(scope="module")
def gripped():
    return _trial()


def test_a_trial_at_0p6_mm_s_grips_the_target_and_releases_it(gripped):
    outcome, judge, rig, world, _events = gripped
    assert outcome.status == "completed"
    assert judge.verdict(outcome) == ("success", "")
    assert judge.held_at_grip == [judge.target]
    assert world.held_ids() == []  # released and flushed away
    assert outcome.time_to_grip_s < 50.0  # the paper: under 50 s from the coarse search to the grip
    # depth of Eq. 9 between the tips (310 um up) and the beads (equators near 20 um)
    assert 250.0 < outcome.depth_um < 320.0
    assert list(outcome.phases) == list(PHASES)
    assert all(b >= a for a, b in outcome.phases.values())
    assert outcome.safe and rig.is_safe()


def test_same_seed_same_trial(gripped):
    again = _trial()
    assert again[0].time_to_grip_s == gripped[0].time_to_grip_s
    assert [e[:3] for e in again[4]] == [e[:3] for e in gripped[4]]
    assert again[1].held_at_grip == gripped[1].held_at_grip


def test_a_stop_file_aborts_and_leaves_the_rig_safe(tmp_path):
    stop_file = tmp_path / "STOP"

    def press(phase, kind, data):
        if phase == "fine_z" and kind == "phase_start":
            stop_file.touch()

    outcome, judge, rig, world, _events = _trial(stop=OperatorStop(stop_file), sink=press)
    assert (outcome.status, outcome.reason) == ("aborted", "aborted")
    assert judge.verdict(outcome) == ("aborted", "aborted")
    assert "fine_z" in outcome.message
    assert outcome.safe and rig.is_safe()
    assert not rig.stage.is_moving() and rig.platform.velocity_mm_s() == (0.0, 0.0)
    assert world.tips_z_um >= world.spec.arm_reach_um  # raised: the arms are off the floor
    assert rig.gripper.voltage_v() == rig.safe_voltage_v


def test_sigint_during_a_step_aborts_through_the_signal_handler():
    stop = OperatorStop()

    def press(phase, kind, data):
        if phase == "track" and kind == "phase_start":
            os.kill(os.getpid(), signal.SIGINT)

    # Python's default handler, or SIG_IGN when the suite runs as a background job of a shell
    before = signal.getsignal(signal.SIGINT)
    with stop.signals():
        outcome, _, rig, _, _ = _trial(stop=stop, sink=press)
    assert (outcome.status, outcome.reason) == ("aborted", "aborted")
    assert "track" in outcome.message and rig.is_safe()
    assert signal.getsignal(signal.SIGINT) is before  # handler restored


@pytest.mark.parametrize(
    ("faults", "reasons"),
    [
        (FaultSpec(drop_frame_p=0.6), {"device_error"}),
        (FaultSpec(timeout_p=0.5), {"timeout"}),
        (FaultSpec(stage_error_p=0.5), {"device_error"}),
        (FaultSpec(uneven_illumination=0.8), {"", *REASONS}),
    ],
    ids=["dropped_frames", "device_timeouts", "stage_errors", "uneven_illumination"],
)
def test_injected_faults_end_as_classified_failures_with_the_rig_safe(faults, reasons):
    outcome, judge, rig, world, _events = _trial(faults=faults)
    status, reason = judge.verdict(outcome)
    assert reason in reasons
    if reasons != {"", *REASONS}:
        assert status == "failed"
        assert outcome.message
    assert outcome.safe and rig.is_safe()
    assert world.tips_z_um >= world.spec.arm_reach_um
    assert rig.gripper.voltage_v() == 0.0


def test_runner_logs_every_trial_and_summarises_with_wilson(tmp_path):
    with TrialLog(tmp_path / "t.sqlite") as log:
        results = run_trials(
            [Condition(seed=0)], 2, _make(faults=FaultSpec(drop_frame_p=0.6)), log, progress=False
        )
        trials = log.trials()
        world = log.events(int(trials.iloc[0]["id"])).query("kind == 'world'")
    # the world's own account is logged beside the procedure's: the jaws closed on nothing when made safe
    assert world["data"].str.contains("jaws closed on nothing").any()
    assert [r.trial for r in results] == [1, 2]
    assert list(trials["status"]) == ["failed", "failed"]
    assert list(trials["reason"]) == ["device_error", "device_error"]
    assert trials["ended_utc"].notna().all() and (trials["safe"] == 1).all()
    s = summarise(trials)
    assert len(s) == 1
    row = s.iloc[0]
    assert (row.n, row.successes, row.rate, row.ci_low) == (2, 0, 0.0, 0.0)
    assert row.ci_high == pytest.approx(0.6576, abs=1e-4)  # Wilson 95% upper bound of 0/2
    assert row.n_device_error == 2 and math.isnan(row.median_time_to_grip_s)


@pytest.mark.parametrize("rule", ["pixel", "index", "nearest_tips"])
def test_target_rules_pick_the_right_bead_in_the_working_space(rule):
    rig, world = make_sim_rig(WorldSpec(), seed=np.random.SeedSequence([0, 2]))
    spec = GraspSpec(target=rule, target_px=(250.0, 230.0), target_index=0)
    seen = {}

    def at_selection(phase, kind, data):
        if kind == "target_selected":
            # the truth at that instant: the beads whose centres lie in the working space
            p = world.to_px(world.xy + world.jitter_um)
            gx, gy = world.tips_px()
            x0, y0, x1, y1 = spec.working_space_px
            inside = (p[:, 0] >= gx + x0) & (p[:, 0] <= gx + x1) & (p[:, 1] >= gy + y0) & (p[:, 1] <= gy + y1)
            chosen, dist = world.nearest_bead(data["x_px"], data["y_px"])
            seen.update(data, ids=np.flatnonzero(inside), p=p, tips=(gx, gy), chosen=chosen, dist=dist)

    proc = GraspProcedure(rig, spec, events=at_selection)
    proc.step_move_in()
    proc.step_coarse_z()
    proc.step_select()
    ids, p = seen["ids"], seen["p"]
    assert seen["dist"] < 5.0  # within a bead radius (6-10 px) of a real bead's centre
    assert seen["chosen"] in ids and len(ids) == seen["n_candidates"]
    if rule == "pixel":
        ref = np.array([250.0, 230.0])
    elif rule == "nearest_tips":
        ref = np.array(seen["tips"])
    else:  # index 0 = the topmost bead
        assert seen["chosen"] == ids[np.argmin(p[ids, 1])]
        return
    assert seen["chosen"] == ids[np.argmin(np.hypot(*(p[ids] - ref).T))]
