"""Nothing lost, nothing hidden: a peer linker (laptrack), failed trackers, empty frames, measured motion,
and no noise added to recorded data unless asked for."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from hydra import compose, initialize_config_dir
from omegaconf import OmegaConf

from workbench.cli import CONFIG_DIR, run_experiment
from workbench.errors import ConfigError
from workbench.io.sequences import write_sequence
from workbench.reports.build import build_report
from workbench.synth.tracking_sequence import SequenceSpec, synth_sequence
from workbench.tracking.linking import (
    MissingPeerError,
    TrackerFailedError,
    TrackerSpec,
    measured_step_px,
    reach_warning,
    run_tracker,
)
from workbench.tracking.scores import score_tracks

PROJECT_ROOT = Path(__file__).resolve().parents[2]  # the source tree the tests run in


def _compose(*overrides: str):
    with initialize_config_dir(config_dir=CONFIG_DIR, version_base="1.3"):
        return compose(config_name="config", overrides=list(overrides))


def _points(
    n_frames: int, *, n: int = 40, step=(24.0, 0.0), sigma: float = 0.0, seed: int = 0
) -> pd.DataFrame:
    """Detections of ``n`` points drifting by ``step`` px a frame with Gaussian steps of ``sigma`` px."""
    rng = np.random.default_rng(seed)
    xy = rng.uniform(0, 400, (n, 2))
    parts = []
    for k in range(n_frames):
        parts.append(pd.DataFrame({"frame": k + 1, "x": xy[:, 0], "y": xy[:, 1], "particle": np.arange(n)}))
        xy = xy + np.asarray(step) + rng.normal(0.0, sigma, xy.shape)
    return pd.concat(parts, ignore_index=True)


# -- the peer linker -----------------------------------------------------------------------


def test_laptrack_links_like_the_other_peers_and_its_particles_are_numbered_canonically():
    pytest.importorskip("laptrack")
    truth = _points(8, step=(3.0, 0.0), sigma=0.5)
    det = truth.drop(columns="particle").sample(frac=1.0, random_state=1)  # any row order
    spec = TrackerSpec(kind="laptrack", search_radius_px=10.0)
    tracks, stats = run_tracker(det, spec)
    assert list(tracks.columns) == ["frame", "particle", "x", "y"] and stats == {}
    assert tracks["particle"].nunique() == 40 and len(tracks) == len(truth)
    assert score_tracks(truth, tracks, eps_px=5.0).alpha == pytest.approx(1.0)
    again, _ = run_tracker(det.iloc[::-1], spec)
    pd.testing.assert_frame_equal(tracks, again)
    # a frame without detections ends every track; gap closing over 2 frames bridges it
    gap = det[det["frame"] != 4]
    assert run_tracker(gap, spec)[0]["particle"].nunique() == 80
    bridged, _ = run_tracker(gap, TrackerSpec(kind="laptrack", search_radius_px=10.0, laptrack_gap_frames=2))
    assert bridged["particle"].nunique() < 45  # LAP gap closing: nearly every track bridged
    assert run_tracker(det.iloc[0:0], spec)[0].empty


def test_laptrack_missing_gives_the_missing_peer_error(monkeypatch):
    monkeypatch.setitem(sys.modules, "laptrack", None)
    with pytest.raises(MissingPeerError, match="pip install 'laptrack"):
        run_tracker(pd.DataFrame({"frame": [1], "x": [1.0], "y": [1.0]}), TrackerSpec(kind="laptrack"))
    with pytest.raises(ConfigError, match="laptrack_gap_frames"):
        TrackerSpec(kind="laptrack", laptrack_gap_frames=-1)


def test_tracking_compare_scores_laptrack_beside_trackpy(tmp_path):
    pytest.importorskip("laptrack")
    cfg = _compose(
        "experiment=tracking_compare",
        "dataset.n_frames=6",
        "experiment.only_sequences=[paper_drift_sparse,drift_0p2]",
        "experiment.only=[trackpy,laptrack]",
        "experiment.detector_variants=[]",
        "experiment.print_table=false",
    )
    run_experiment(cfg, tmp_path / "run")
    metrics = pd.read_csv(tmp_path / "run" / "tracking_metrics.csv").set_index(["sequence", "tracker"])
    assert len(metrics) == 4 and metrics["error"].isna().all()
    lap = metrics.xs("laptrack", level="tracker")
    assert (lap["alpha"] > 0.5).all() and (lap["n_tracks"] > 0).all()
    # slow drift (8 px a frame): both link every bead
    assert lap.loc["drift_0p2", "alpha"] == pytest.approx(
        metrics.loc[("drift_0p2", "trackpy"), "alpha"], abs=0.02
    )
    tracks = pd.read_csv(tmp_path / "run" / "tracks_laptrack.csv")
    assert list(tracks.columns) == ["frame", "particle", "x", "y", "sequence"]


# -- a tracker that fails ------------------------------------------------------------------


def test_trackpy_s_drift_predictor_on_a_frame_that_links_nothing_is_a_tracker_failure():
    det = _points(8)
    jumped = det["frame"] == 4
    det.loc[jumped, ["x", "y"]] += 1000.0  # every particle elsewhere: no link, no drift estimate
    with pytest.raises(TrackerFailedError, match="trackpy failed: ValueError: data must be finite"):
        run_tracker(det, TrackerSpec(kind="trackpy", search_radius_px=30.0, trackpy_predictor="drift"))


@pytest.fixture(scope="module")
def recording(tmp_path_factory):
    """A 5-frame recording whose frames 2 and 3 hold no bead, with its truth, and a wholly blank one."""
    root = tmp_path_factory.mktemp("rec")
    seq = synth_sequence(SequenceSpec(n_frames=5), rng=np.random.default_rng(9))
    frames = seq.frames.copy()
    background = np.median(frames[0])
    frames[1:3] = background.astype(frames.dtype)
    write_sequence(root / "gaps.tif", frames)
    write_sequence(root / "blank.tif", np.full_like(frames, background))
    return root


def _recorded(path, *overrides: str):
    return _compose(
        "experiment=tracking_compare",
        "dataset=tiff_sequence",
        f"dataset.path={path}",
        "experiment.print_table=false",
        *overrides,
    )


def test_a_failed_tracker_records_its_error_and_the_others_are_written(
    recording, tmp_path, monkeypatch, capsys
):
    import workbench.experiments.tracking_compare as tc

    real = tc.run_tracker

    def failing(det, spec, **kw):
        if spec.kind == "trackpy":
            raise TrackerFailedError(
                "trackpy failed: ValueError: data must be finite, check for nan or inf values"
            )
        return real(det, spec, **kw)

    monkeypatch.setattr(tc, "run_tracker", failing)
    run_dir = tmp_path / "results" / "tracking_compare" / "failed"
    run_experiment(_recorded(recording / "gaps.tif", "experiment.only=[pcss,trackpy_drift]"), run_dir)
    printed = capsys.readouterr().out
    assert (
        "warning: sequence gaps: tracker trackpy_drift failed: trackpy failed: ValueError: data must be"
        in printed
    )
    metrics = pd.read_csv(run_dir / "tracking_metrics.csv").set_index("tracker")
    assert metrics.columns[-1] == "error"
    assert metrics.loc["trackpy_drift", "error"].startswith("trackpy failed: ValueError: data must be finite")
    assert np.isnan(metrics.loc["trackpy_drift", "n_tracks"])  # no result, not 0 tracks
    assert pd.isna(metrics.loc["pcss", "error"]) and metrics.loc["pcss", "n_tracks"] > 0
    assert (run_dir / "tracks_pcss.csv").is_file() and (run_dir / "tracks_trackpy_drift.csv").is_file()
    info = json.loads((run_dir / "run.json").read_text())
    assert [f["tracker"] for f in info["tracker_failures"]] == ["trackpy_drift"]
    # the report lists the failed tracker with its reason
    sections, skipped = build_report(tmp_path / "results", tmp_path / "out")
    assert skipped == []
    failed = [t for t in sections[0].tables if t.name == "tracker_failures"]
    assert failed and failed[0].frame["tracker"].tolist() == ["trackpy_drift"]
    assert "data must be finite" in failed[0].frame["error"].iloc[0]


# -- frames without detections --------------------------------------------------------------


def test_frames_without_detections_are_said_on_one_line_and_counted(recording, tmp_path, capsys):
    run_dir = tmp_path / "gaps"
    run_experiment(_recorded(recording / "gaps.tif", "experiment.only=[pcss]"), run_dir)
    printed = capsys.readouterr().out.splitlines()
    said = [line for line in printed if "found no particle" in line]
    assert said == ["warning: sequence gaps: the detector found no particle in frame(s) 2-3 (2 of 5 frames)"]
    counts = pd.read_csv(run_dir / "detection_counts.csv")
    assert counts["frame"].tolist() == [1, 2, 3, 4, 5]
    assert counts["n_detections"].tolist()[1:3] == [0, 0] and counts["n_detections"].iloc[0] > 0
    used = pd.read_csv(run_dir / "sequences.csv").iloc[0]
    assert used["frames_without_detections"] == 2 and used["n_detections"] == counts["n_detections"].sum()
    info = json.loads((run_dir / "run.json").read_text())
    assert "frame(s) 2-3" in info["detector_notes"]["gaps"]
    assert info["frames_without_detections"] == {"gaps": 2}


def test_a_recording_with_nothing_to_track_gives_0_tracks_and_the_report_shows_it(
    recording, tmp_path, capsys
):
    run_dir = tmp_path / "results" / "tracking_compare" / "blank"
    run_experiment(_recorded(recording / "blank.tif", "experiment.only=[pcss,nearest]"), run_dir)
    assert "no particle in any of the 5 frames (0 detections)" in capsys.readouterr().out
    metrics = pd.read_csv(run_dir / "tracking_metrics.csv")
    assert metrics["n_tracks"].tolist() == [0, 0]  # rows, with 0: a result
    sections, skipped = build_report(tmp_path / "results", tmp_path / "out")
    assert skipped == [] and len(sections) == 1
    table = sections[0].tables[0]
    assert table.frame["n_tracks"].tolist() == [0, 0]
    assert "0 tracks" in table.caption and "blank / pcss" in table.caption


# -- how far the particles move -------------------------------------------------------------


@pytest.mark.parametrize(
    ("step", "sigma", "low", "high"),
    [((24.0, 0.0), 0.0, 23.9, 24.1), ((0.0, 0.0), 0.5, 0.8, 2.2), ((3.0, 4.0), 0.3, 5.0, 6.5)],
)
def test_measured_step_follows_drift_and_diffusion(step, sigma, low, high):
    assert low <= measured_step_px(_points(6, n=200, step=step, sigma=sigma)) <= high


def test_reach_warnings_use_the_measured_motion_and_never_suggest_more_than_the_frame():
    spec = TrackerSpec(search_radius_px=3.0)
    warning = reach_warning("nearest", spec, (0.351, 0.351), 0.0417, None, measured_px=4.2, frame_px=640)
    assert warning.endswith("set experiment.trackers.nearest.search_radius_px to at least 6")
    assert reach_warning("nearest", TrackerSpec(search_radius_px=30.0), (0.351, 0.351), 0.0417, None,
                         measured_px=4.2) is None  # fmt: skip
    # the paper's 0.6 mm/s at 0.351 um/px and 24 fps is 71 px a frame: on a 64 px frame nothing follows it
    far = reach_warning("nearest", spec, (0.351, 0.351), 0.0417, 0.6, frame_px=64)
    assert "more than the 64 px frame, which no search radius follows" in far
    assert "search_radius_px to at least" not in far


def test_a_recording_s_own_motion_sets_the_reach_check_when_no_speed_is_given(tmp_path, capsys):
    seq = synth_sequence(SequenceSpec(n_frames=4), rng=np.random.default_rng(9))  # 24 px a frame
    write_sequence(tmp_path / "rec.tif", seq)
    cfg = _recorded(
        tmp_path / "rec.tif", "experiment.only=[pcss]", "experiment.trackers.pcss.search_radius_px=15"
    )
    cfg = OmegaConf.create(OmegaConf.to_container(cfg))  # untyped, to give no speed at all
    cfg.dataset.drift_mm_s = None
    run_experiment(cfg, tmp_path / "run")
    printed = capsys.readouterr().out
    assert "tracker pcss searches 15 px a frame, less than the 2" in printed
    info = json.loads((tmp_path / "run" / "run.json").read_text())
    assert 24.1 < info["measured_step_px"]["rec"] < 27.0  # the drift, and the jitter around it


# -- recorded data is not changed unless asked -----------------------------------------------


def test_recorded_data_gets_no_noise_by_default_and_chosen_noise_is_recorded(tmp_path, capsys):
    seq = synth_sequence(SequenceSpec(n_frames=3), rng=np.random.default_rng(9))
    write_sequence(tmp_path / "rec.tif", seq)
    assert _compose("experiment=focus_compare", "dataset=tiff_stack").noise.kind == "none"
    assert _compose("experiment=tracking_compare", "dataset=tiff_sequence").noise.kind == "none"
    assert _compose("experiment=focus_compare").noise.kind == "variance"  # generated data: the paper's
    assert _compose("dataset=tiff_stack", "noise=paper_26db").noise.kind == "variance"  # asked for
    plain = tmp_path / "plain"
    run_experiment(_recorded(tmp_path / "rec.tif", "experiment.only=[pcss]"), plain)
    info = json.loads((plain / "run.json").read_text())
    assert info["recorded_noise"] is None and not any("noise" in n for n in info["sequence_notes"]["rec"])
    assert np.isnan(pd.read_csv(plain / "sequences.csv")["snr_db"].iloc[0])
    noisy = tmp_path / "noisy"
    run_experiment(_recorded(tmp_path / "rec.tif", "experiment.only=[pcss]", "noise=paper_26db"), noisy)
    info = json.loads((noisy / "run.json").read_text())
    note = (
        "noise added to the recorded frames by choice (noise: Gaussian, variance 0.0008 on [0, 1], clipped)"
    )
    assert info["recorded_noise"]["note"] == note and note in info["sequence_notes"]["rec"]
    assert 20.0 < pd.read_csv(noisy / "sequences.csv")["snr_db"].iloc[0] < 32.0
    assert f"sequence rec: {note}" in capsys.readouterr().out


def test_focus_compare_on_a_recorded_stack_through_the_command_line(tmp_path, cli):
    from workbench.io import write_stack

    frames = np.random.default_rng(0).integers(0, 256, (5, 32, 32), dtype=np.uint8)
    path = write_stack(tmp_path / "stack.tif", frames)

    def run(*extra: str) -> dict:
        run_dir = tmp_path / f"run{len(extra)}"
        args = ["experiment=focus_compare", "dataset=tiff_stack", f"dataset.path={path}"]
        args += ["experiment.print_table=false", f"hydra.run.dir={run_dir}", *extra]
        result = cli(*args, cwd=PROJECT_ROOT)
        assert result.returncode == 0, result.stderr
        return json.loads((run_dir / "run.json").read_text())

    plain = run()
    assert plain["recorded_noise"] is None and plain["snr_db_mean"] is None  # inf: no noise added
    chosen = run("noise=snr")
    assert chosen["recorded_noise"]["kind"] == "snr"
    assert (
        "noise added to the recorded frames by choice (noise: Gaussian, 26 dB (Eq. 8), clipped)"
        in (chosen["stack"]["notes"])
    )
    assert chosen["snr_db_mean"] == pytest.approx(26.0, abs=1.0)
