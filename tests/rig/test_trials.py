"""Success rates: the Wilson interval, the condition grid, the summary table and the judge's classes."""

from __future__ import annotations

import math

import pandas as pd
import pytest

from workbench.rig.grasp import GraspOutcome
from workbench.rig.trials import SUMMARY_COLUMNS, Judge, conditions_grid, summarise, wilson_interval


@pytest.mark.parametrize(
    ("k", "n", "lo", "hi"),
    [(8, 10, 0.4902, 0.9433), (0, 10, 0.0, 0.2775), (10, 10, 0.7225, 1.0), (1, 2, 0.0945, 0.9055)],
)
def test_wilson_95_interval(k, n, lo, hi):
    assert wilson_interval(k, n) == pytest.approx((lo, hi), abs=1e-4)


def test_wilson_refuses_impossible_counts_and_has_no_interval_for_no_trials():
    with pytest.raises(ValueError):
        wilson_interval(11, 10)
    assert all(math.isnan(v) for v in wilson_interval(0, 0))


def test_conditions_grid_is_the_full_product_in_order():
    grid = conditions_grid([0.2, 0.6], [5.0, 13.0, 26.0], [0.2], [0.3], [0, 1])
    assert len(grid) == 12
    assert (grid[0].speed_mm_s, grid[0].concentration_per_mm2, grid[0].seed) == (0.2, 5.0, 0)
    assert (grid[-1].speed_mm_s, grid[-1].concentration_per_mm2, grid[-1].seed) == (0.6, 26.0, 1)


def test_summary_per_condition_with_failure_counts():
    rows = []
    for k in range(10):
        ok = k < 8
        rows.append(
            dict(
                speed_mm_s=0.6,
                concentration_per_mm2=13.0,
                adhesion=0.2,
                jitter_px=0.3,
                seed=0,
                status="success" if ok else "failed",
                reason="" if ok else ("adhesion" if k == 8 else "lost_track"),
                time_to_grip_s=10.0 + k if ok else math.nan,
            )
        )
    rows.append(dict(rows[0], speed_mm_s=1.5, status="aborted", reason="aborted", time_to_grip_s=math.nan))
    s = summarise(pd.DataFrame(rows))
    assert list(s.columns) == SUMMARY_COLUMNS
    slow, fast = s.iloc[0], s.iloc[1]
    assert (slow.n, slow.successes, slow.rate) == (10, 8, 0.8)
    assert (slow.ci_low, slow.ci_high) == pytest.approx((0.4902, 0.9433), abs=1e-4)
    assert slow.median_time_to_grip_s == pytest.approx(13.5)  # median of 10..17 s
    assert (slow.n_adhesion, slow.n_lost_track, slow.n_aborted) == (1, 1, 0)
    assert (fast.n, fast.successes, fast.n_aborted) == (1, 0, 1)


class _Truth:
    def __init__(self, held, group):
        self.held, self.group = held, group

    def nearest_bead(self, x, y):
        return 7, 0.2

    def held_ids(self):
        return self.held

    def group_members(self, i):
        return self.group


@pytest.mark.parametrize(
    ("held", "group", "after", "verdict"),
    [
        ([7], [7], [], ("success", "")),
        ([7, 9], [7, 9], [], ("failed", "adhesion")),  # the target was stuck to another bead
        ([], [7, 9], [], ("failed", "adhesion")),  # ... which spoilt its coordinates: missed
        ([], [7], [], ("failed", "lost_track")),  # the jaws closed on nothing
        ([3], [7], [], ("failed", "wrong_bead")),
        ([7], [7], [7], ("failed", "adhesion")),  # stuck to a jaw after the flush
    ],
)
def test_judge_classifies_what_the_jaws_really_did(held, group, after, verdict):
    truth = _Truth(held, group)
    judge = Judge(truth)
    judge("select", "target_selected", {"x_px": 300.0, "y_px": 200.0})
    judge("grip_transport_release", "grip", {})
    truth.held = after
    judge("grip_transport_release", "flushed", {})
    assert judge.verdict(GraspOutcome(status="completed")) == verdict


def test_judge_passes_procedure_failures_and_unsafe_ends_through():
    judge = Judge(None)
    assert judge.verdict(GraspOutcome(status="completed")) == ("success", "")  # no truth: as judged
    assert judge.verdict(GraspOutcome(status="failed", reason="timeout")) == ("failed", "timeout")
    assert judge.verdict(GraspOutcome(status="aborted", reason="aborted")) == ("aborted", "aborted")
    assert judge.verdict(GraspOutcome(status="failed", reason="timeout", safe=False)) == ("failed", "unsafe")
