"""Stack scoring and the focus-curve criteria on hand-made curves with known answers."""

from __future__ import annotations

import math

import numpy as np
import pytest

import workbench.focus as focus
from workbench.errors import ConfigError, InvalidImageError, InvalidStackError
from workbench.focus import criteria


def test_score_stack_is_tidy_and_numbered_from_one(default_stack):
    scores = focus.score_stack(default_stack.frames[:5], ["smd", "e_phf2"], z_um=default_stack.z_um[:5])
    curves = scores.curves
    assert list(curves.columns) == focus.CURVE_COLUMNS
    assert len(curves) == 10
    assert curves["frame"].tolist() == [1, 2, 3, 4, 5] * 2
    assert curves.groupby("measure")["value_norm"].max().tolist() == [1.0, 1.0]
    assert set(scores.ms_per_frame) == {"smd", "e_phf2"}
    direct = focus.get_measure("smd")(default_stack.frames[2])
    assert scores.curve("smd")[2] == pytest.approx(direct, rel=1e-12)


def test_score_stack_accepts_a_list_of_frames(default_stack):
    frames = list(default_stack.frames[:3])
    as_list = focus.score_stack(frames, ["m1"]).curves["value"].to_numpy()
    as_array = focus.score_stack(default_stack.frames[:3], ["m1"]).curves["value"].to_numpy()
    np.testing.assert_array_equal(as_list, as_array)


@pytest.mark.parametrize(
    ("stack", "error", "message"),
    [
        (np.zeros((0, 8, 8)), InvalidStackError, "is empty"),
        (np.zeros((1, 8, 8)), InvalidStackError, "has 1 frame"),
        (np.zeros((3, 8)), InvalidStackError, "expected \\(frame, y, x\\)"),
        ([np.zeros((8, 8)), np.zeros((8, 9))], InvalidStackError, "differ in size"),
        ([np.zeros((8, 8)), np.zeros((2, 8, 8))], InvalidStackError, "expected 2-D frames"),
        ([], InvalidStackError, "is empty"),
        (np.full((3, 8, 8), np.inf), InvalidImageError, "NaN or infinite"),
    ],
)
def test_bad_stacks_are_refused(stack, error, message):
    with pytest.raises(error, match=message):
        focus.score_stack(stack, ["smd"])


def test_unknown_measure_is_refused_before_any_work():
    with pytest.raises(focus.UnknownMeasureError):
        focus.score_stack(np.zeros((0, 8, 8)), ["smd", "nope"])  # the stack is bad too: name first


@pytest.mark.parametrize(
    ("measure", "message"),
    [
        ("m_w", r"measure m_w: image \(5, 5\) is too small for a 3-level"),
        ("dcte", r"measure dcte: image \(5, 5\) is smaller than one 8 x 8 DCT block"),
    ],
)
def test_a_frame_too_small_for_a_measure_names_the_measure(measure, message):
    frames = np.random.default_rng(0).integers(0, 256, (3, 5, 5), dtype=np.uint8)
    with pytest.raises(ConfigError, match=message):
        focus.score_stack(frames, ["normalized_variance", measure])


def test_constant_curve_normalises_to_zeros():
    np.testing.assert_array_equal(focus.normalise_curve([2.0, 2.0, 2.0]), [0.0, 0.0, 0.0])


# --- criteria on hand-made curves ------------------------------------------------------


def test_parabolic_subpeak_recovers_a_parabola_vertex():
    frames = np.arange(1, 12)
    curve = 10.0 - (frames - 6.3) ** 2
    assert criteria.subpeak_parabolic(curve) == pytest.approx(6.3, abs=1e-12)


def test_subpeak_at_the_edge_is_the_integer_peak():
    assert criteria.subpeak_parabolic([5.0, 4.0, 1.0]) == 1.0


def test_width_at_half_of_a_triangle():
    # peak 1 at frame 5 (index 4), linear flanks reaching 0 four steps away: half width = 2 each side
    curve = np.array([0.0, 0.0, 0.25, 0.5, 1.0, 0.5, 0.25, 0.0, 0.0])
    curve = np.array([0.0, 0.0, 0.0, 0.5, 1.0, 0.5, 0.0, 0.0, 0.0])
    assert criteria.width_at_half(curve) == pytest.approx(2.0)
    asymmetric = np.array([0.0, 0.0, 0.25, 0.75, 1.0, 0.0])
    # left crossing between index 2 (0.25) and 3 (0.75): 2.5; right between 4 (1) and 5 (0): 4.5
    assert criteria.width_at_half(asymmetric) == pytest.approx(2.0)


def test_width_is_nan_when_the_curve_does_not_fall_to_half():
    assert math.isnan(criteria.width_at_half([0.0, 0.6, 0.8, 1.0, 0.9]))


def test_range_and_false_maxima():
    curve = np.array([0.2, 0.1, 0.3, 0.6, 1.0, 0.7, 0.4, 0.5, 0.2])
    assert criteria.peak_range(curve) == 5.0  # local minima at frames 2 and 7
    assert criteria.false_maxima(curve) == 1  # the bump at frame 8


def test_monotonicity_and_peak_to_floor():
    ideal = np.array([1.0, 2.0, 3.0, 2.0, 1.0])
    assert criteria.monotonicity(ideal, 3) == pytest.approx(1.0)
    assert criteria.peak_to_floor(ideal) == 3.0
    assert math.isnan(criteria.peak_to_floor([0.0, 1.0, 0.0]))
    assert math.isnan(criteria.monotonicity(ideal, math.nan))


def test_noise_level_is_zero_for_a_quadratic_and_positive_with_noise():
    x = np.linspace(-1, 1, 15)
    assert criteria.noise_level(1 - x**2) == pytest.approx(0.0, abs=1e-12)
    rough = 1 - x**2 + 0.05 * np.where(np.arange(15) % 2, 1.0, -1.0)
    assert criteria.noise_level(rough) > 0.01


def test_summary_has_the_design_columns(default_stack):
    scores = focus.score_stack(default_stack.frames, ["e_phf2"])
    summary = focus.summarise_curves(scores.curves, true_frame=12, ms_per_frame=scores.ms_per_frame)
    assert list(summary.columns) == focus.SUMMARY_COLUMNS
    row = summary.iloc[0]
    assert row["peak_frame"] == 12 and row["error_steps"] == 0
    assert 1.0 < row["width50_steps"] < 8.0
