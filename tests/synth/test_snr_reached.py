"""The SNR reached against the SNR asked (Eq. 8): clipping at low SNR, rounding at high SNR."""

from __future__ import annotations

import math

import numpy as np
import pytest

from workbench.synth import NoiseSpec, NoiseTally, apply_noise
from workbench.synth.noise import SNR_TOLERANCE_DB


def _tally(frames, spec, seed=1):
    tally = NoiseTally(spec)
    noisy, snr = apply_noise(frames, spec, np.random.default_rng(seed), tally=tally)
    return tally, noisy, snr


@pytest.mark.parametrize(("asked", "reached"), [(-5.0, "2.29"), (0.0, "3.59"), (5.0, "6.08")])
def test_clipping_keeps_a_low_snr_from_being_reached_and_says_so(default_stack, asked, reached):
    tally, _, snr = _tally(default_stack.frames, NoiseSpec(kind="snr", snr_db=asked))
    assert f"{float(np.mean(snr)):.2f}" == reached == f"{tally.reached_db:.2f}"
    assert tally.asked_db == asked
    assert tally.warning() == (
        f"noise.snr_db={asked:g} asked, {reached} dB reached (Eq. 8): clipping to [0, 1] limits the noise"
    )


def test_no_warning_where_the_snr_is_reached(default_stack):
    frames = default_stack.frames[::7]
    for asked in (12.0, 26.0, 35.0):
        tally, _, _ = _tally(frames, NoiseSpec(kind="snr", snr_db=asked))
        assert abs(tally.reached_db - asked) <= SNR_TOLERANCE_DB / 5
        assert tally.warning() is None
    paper, _, _ = _tally(frames, NoiseSpec())  # a variance asks for no SNR: nothing to compare
    assert paper.asked_db is None and paper.warning() is None


def test_rounding_to_8_bit_levels_names_itself_at_high_snr(default_stack):
    frames = default_stack.frames[10:13]
    adds, _, _ = _tally(frames, NoiseSpec(kind="snr", snr_db=50.0))
    assert adds.reached_db < 49.5
    assert adds.warning().endswith(": rounding to the stack's 8-bit levels adds noise")
    removes, _, _ = _tally(frames, NoiseSpec(kind="snr", snr_db=60.0))
    assert removes.reached_db > 60.5
    assert removes.warning().endswith(
        "rounding to the stack's 8-bit levels removes noise smaller than a level"
    )
    gone, noisy, _ = _tally(frames, NoiseSpec(kind="snr", snr_db=80.0))
    assert np.array_equal(noisy, frames) and gone.reached_db == math.inf
    assert gone.warning().startswith("noise.snr_db=80 asked, no noise left (Eq. 8 infinite): rounding")
    # the same frames as floats are not rounded: 50 dB is reached
    floats, _, _ = _tally(frames.astype(np.float64) / 255, NoiseSpec(kind="snr", snr_db=50.0))
    assert abs(floats.reached_db - 50.0) < 0.05 and floats.warning() is None


def test_the_tally_changes_no_noise(default_stack):
    frames = default_stack.frames[:2]
    spec = NoiseSpec(kind="snr", snr_db=-5.0)
    _, with_tally, snr_a = _tally(frames, spec)
    without, snr_b = apply_noise(frames, spec, np.random.default_rng(1))
    assert np.array_equal(with_tally, without) and np.array_equal(snr_a, snr_b)


def test_the_key_names_where_the_snr_was_asked():
    tally, _, _ = _tally(np.full((2, 32, 32), 200, np.uint8), NoiseSpec(kind="snr", snr_db=0.0))
    assert tally.warning("experiment.snr_db[2]").startswith("experiment.snr_db[2]=0 asked, ")
