"""Brownian sequences with a known D (Stokes-Einstein) and the MSD path measured against it."""

from __future__ import annotations

import numpy as np
import pytest

from workbench.errors import ConfigError
from workbench.synth import Camera, Optics, SequenceSpec, synth_sequence
from workbench.synth.motion import stokes_einstein_um2_s
from workbench.tracking.motion import TrackSpec, motion_summary

COLLOIDS = dict(diameter_um=(1.0, 1.0), drift_mm_s=0.0, jitter_px=0.0, dt_s=0.04171, brownian=True,
                min_gap_um=0.5, defocus_sd_um=0.0, focus_um=3.0)  # fmt: skip


def test_stokes_einstein_water_at_25c():
    assert stokes_einstein_um2_s(1.0, 25.0, 0.89) == pytest.approx(0.4907, rel=1e-3)
    with pytest.raises(ConfigError):
        stokes_einstein_um2_s(0.0, 25.0, 0.89)


@pytest.fixture(scope="module")
def brownian():
    spec = SequenceSpec(n_frames=200, n_beads=100, **COLLOIDS)
    optics = Optics(na=0.4, pixel_um_x=0.3509, pixel_um_y=0.3509)
    return spec, synth_sequence(spec, rng=np.random.default_rng(0), optics=optics, camera=Camera(320, 240))


def test_truth_msd_recovers_d_and_n(brownian):
    spec, seq = brownian
    motion, emsd, _ = motion_summary(seq.truth, seq.pixel_um, seq.dt_s, TrackSpec(max_lag_frames=20))
    assert 0.9 <= motion["msd_exponent"] <= 1.1
    assert motion["diffusion_um2_s"] == pytest.approx(spec.diffusion_um2_s(1.0), rel=0.10)
    assert motion["n_long_tracks"] >= 90
    assert list(emsd.columns) == ["lag_s", "msd_um2", "n", "lag_frames", "msd_px2"]  # DESIGN.md's, then px


def test_brownian_off_keeps_the_sequence_bytes():
    base = SequenceSpec(n_frames=3, n_beads=6)
    a = synth_sequence(base, rng=np.random.default_rng(1), camera=Camera(160, 120))
    b = synth_sequence(SequenceSpec(n_frames=3, n_beads=6, temperature_c=40.0), rng=np.random.default_rng(1),
                       camera=Camera(160, 120))  # fmt: skip
    assert np.array_equal(a.frames, b.frames)


@pytest.mark.slow  # detection and linking of 200 frames; the truth's MSD is checked in the fast suite
def test_tracked_brownian_recovers_d(brownian):
    from workbench.tracking import DetectorSpec, link, locate
    from workbench.tracking.motion import choose_linker, measure_displacements

    spec, seq = brownian
    det = DetectorSpec(kind="auto")
    import pandas as pd

    feats = pd.concat([locate(f, detector=det, frame_no=k + 1) for k, f in enumerate(seq.frames)])
    tracker, _ = choose_linker(measure_displacements(feats))
    assert tracker.kind == "lap"
    tracks = link(feats, tracker=tracker)
    motion, _, _ = motion_summary(tracks, seq.pixel_um, seq.dt_s, TrackSpec(max_lag_frames=20))
    assert 0.9 <= motion["msd_exponent"] <= 1.1
    assert motion["diffusion_um2_s"] == pytest.approx(spec.diffusion_um2_s(1.0), rel=0.10)
