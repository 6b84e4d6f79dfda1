"""experiment=tracking_compare end to end on a small config, through Hydra's compose API."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest
from hydra import compose, initialize_config_dir

from workbench.cli import CONFIG_DIR, run_experiment
from workbench.errors import ConfigError, DataReadError, InvalidStackError
from workbench.io.sequences import write_sequence
from workbench.synth.tracking_sequence import SequenceSpec, synth_sequence

SMALL = [
    "experiment=tracking_compare",
    "dataset.n_frames=6",
    "experiment.only_sequences=[paper_drift,paper_drift_sparse,drift_0p2,adhesion,missed_10pct]",
    "experiment.only=[nearest,pcss,enhanced_pcss,trackpy_drift]",
    "experiment.print_table=false",
    "experiment.overlay_frame=4",
]


def _compose(overrides: list[str]):
    with initialize_config_dir(config_dir=CONFIG_DIR, version_base="1.3"):
        return compose(config_name="config", overrides=overrides)


#: tracking_compare on a recorded sequence (the path follows).
RECORDING = ["experiment=tracking_compare", "dataset=tiff_sequence"]


def _compose_recording(path, *overrides: str):
    """The config of tracking_compare on the recording at ``path``, with ``overrides``."""
    return _compose([*RECORDING, f"dataset.path={path}", *overrides])


def _record(tmp_path, n_frames: int, *, truth: bool = True, name: str = "rec.tif"):
    """A synthetic sequence of ``n_frames`` (seed 9) written to ``name``; with ``truth``, truth.csv too."""
    seq = synth_sequence(SequenceSpec(n_frames=n_frames), rng=np.random.default_rng(9))
    write_sequence(tmp_path / name, seq, truth_path=tmp_path / "truth.csv" if truth else None)
    return seq


def _scored(tmp_path, path, *overrides: str, run: str = "run") -> pd.DataFrame:
    """The metrics of tracking_compare on the recording at ``path`` against truth.csv, no noise added."""
    cfg = _compose_recording(path, f"dataset.truth={tmp_path / 'truth.csv'}", "noise=none", *overrides)
    run_experiment(cfg, tmp_path / run)
    return pd.read_csv(tmp_path / run / "tracking_metrics.csv")


@pytest.fixture(scope="module")
def two_runs(tmp_path_factory):
    pytest.importorskip("trackpy")
    dirs = []
    for k in range(2):
        run_dir = tmp_path_factory.mktemp(f"track{k}")
        run_experiment(_compose(SMALL), run_dir)
        dirs.append(run_dir)
    return dirs


def test_writes_the_contracted_tables_and_figures(two_runs):
    run_dir = two_runs[0]
    names = {p.name for p in run_dir.iterdir()}
    for tracker in ("nearest", "pcss", "enhanced_pcss", "trackpy_drift"):
        assert f"tracks_{tracker}.csv" in names
    assert {
        "tracking_metrics.csv",
        "truth.csv",
        "sequences.csv",
        "detection_metrics.csv",
        "alpha_vs_drift.png",
        "alpha_vs_density.png",
        "tracks_overlay.png",
        "run.json",
    } <= names
    metrics = pd.read_csv(run_dir / "tracking_metrics.csv")
    assert list(metrics.columns) == [
        "sequence", "tracker", "alpha", "beta", "jsc", "jsc_theta",
        "rmse_px", "id_switches", "target_followed", "ms_per_frame",  # DESIGN.md's columns, in order
        "n_tracks", "mean_track_frames", "median_speed_mm_s", "median_speed_px_frame",  # truth-free
        "error",  # empty, or why the tracker failed
    ]  # fmt: skip
    assert metrics["error"].isna().all()
    assert len(metrics) == 5 * 4
    tracks = pd.read_csv(run_dir / "tracks_enhanced_pcss.csv")
    assert list(tracks.columns) == ["frame", "particle", "x", "y", "sequence"]
    assert tracks["frame"].min() == 1 and tracks["frame"].max() == 6
    enh = metrics[metrics["tracker"] == "enhanced_pcss"].set_index("sequence")
    assert enh.loc["paper_drift", "alpha"] > 0.9
    counted = tracks[tracks["sequence"] == "paper_drift"].groupby("particle").size()
    assert enh.loc["paper_drift", "n_tracks"] == counted.size
    assert enh.loc["paper_drift", "mean_track_frames"] == pytest.approx(counted.mean())
    assert enh.loc["paper_drift", "median_speed_mm_s"] == pytest.approx(0.6, abs=0.02)  # the platform's
    assert enh.loc["drift_0p2", "median_speed_mm_s"] == pytest.approx(0.2, abs=0.02)
    assert bool(enh.loc["paper_drift", "target_followed"]) is True
    # A detector missing 10% of the beads: the template fallback (Figure 10) keeps the tracks.
    missed = metrics[metrics["sequence"] == "missed_10pct"].set_index("tracker")["alpha"]
    assert missed["enhanced_pcss"] > missed["pcss"] + 0.1
    info = json.loads((run_dir / "run.json").read_text())
    assert abs(info["snr_db_mean"]["paper_drift"] - 26.0) < 0.5
    assert info["tracker_failures"] == []


def test_same_config_and_seed_same_bytes(two_runs):
    a, b = two_runs
    for name in ("tracks_pcss.csv", "tracks_enhanced_pcss.csv", "tracks_trackpy_drift.csv", "truth.csv"):
        assert (a / name).read_bytes() == (b / name).read_bytes()
    ma = pd.read_csv(a / "tracking_metrics.csv").drop(columns="ms_per_frame")
    mb = pd.read_csv(b / "tracking_metrics.csv").drop(columns="ms_per_frame")
    pd.testing.assert_frame_equal(ma, mb)


def test_recorded_sequence_with_truth(tmp_path):
    _record(tmp_path, 4)
    metrics = _scored(
        tmp_path, tmp_path / "rec.tif", "experiment.only=[pcss,enhanced_pcss]", "experiment.print_table=false"
    )
    assert metrics["sequence"].tolist() == ["rec", "rec"]
    assert (metrics["alpha"] > 0.85).all()


def test_detector_variants_choose_the_detection_comparison_of_a_recording(tmp_path):
    _record(tmp_path, 3)
    rec = tmp_path / "rec.tif"
    common = [
        f"dataset.truth={tmp_path / 'truth.csv'}",
        "experiment.only=[pcss]",
        "experiment.print_table=false",
    ]
    variants = "experiment.detector_variants"
    run_experiment(_compose_recording(rec, *common, f"{variants}=[hough_raw,hough_edges]"), tmp_path / "a")
    detection = pd.read_csv(tmp_path / "a" / "detection_metrics.csv")
    assert detection["detector"].tolist() == ["hough_raw", "hough_edges"]
    assert detection.set_index("detector").loc["hough_edges", "recall"] > 0.9
    # no detector variants, as for a long recording
    run_experiment(_compose_recording(rec, *common, f"{variants}=[]"), tmp_path / "b")
    assert not (tmp_path / "b" / "detection_metrics.csv").exists()
    assert pd.read_csv(tmp_path / "b" / "tracking_metrics.csv")["alpha"].iloc[0] > 0.85
    with pytest.raises(ConfigError, match=r"detector_variants.*'sift'"):
        run_experiment(_compose_recording(rec, *common, f"{variants}=[sift]"), tmp_path / "c")


def test_recorded_sequence_without_truth_reports_its_tracks(tmp_path, capsys):
    _record(tmp_path, 4, truth=False)
    cfg = _compose_recording(tmp_path / "rec.tif", "experiment.only=[pcss]", "noise=none")
    run_experiment(cfg, tmp_path / "run")
    metrics = pd.read_csv(tmp_path / "run" / "tracking_metrics.csv")
    tracks = pd.read_csv(tmp_path / "run" / "tracks_pcss.csv")
    assert metrics["alpha"].isna().all()
    assert metrics.loc[0, "n_tracks"] == tracks["particle"].nunique() > 0
    assert metrics.loc[0, "mean_track_frames"] == pytest.approx(len(tracks) / tracks["particle"].nunique())
    printed = capsys.readouterr().out
    assert "n_tracks" in printed and "None" not in printed and "alpha" not in printed
    # the one picture of a recording's tracks: its last frame (overlay_frame 10 > 4 frames), the tracker run
    info = json.loads((tmp_path / "run" / "run.json").read_text())
    assert info["overlay"] == {"sequence": "rec", "tracker": "pcss", "frame": 4}
    assert (tmp_path / "run" / "tracks_overlay.png").is_file()
    assert not (tmp_path / "run" / "alpha_jsc_bars.png").exists()


def test_an_overlay_frame_below_1_is_refused_at_start(tmp_path):
    cfg = _compose([*SMALL, "experiment.overlay_frame=0"])
    with pytest.raises(ConfigError, match=r"overlay_frame 0"):
        run_experiment(cfg, tmp_path / "run")
    assert not (tmp_path / "run").exists() or not any((tmp_path / "run").iterdir())


def test_a_negative_drift_of_a_recording_is_refused_at_start(tmp_path):
    _record(tmp_path, 3, truth=False)
    cfg = _compose_recording(tmp_path / "rec.tif", "dataset.drift_mm_s=-0.6")
    with pytest.raises(ConfigError, match=r"dataset.drift_mm_s = -0.6 must be a speed >= 0"):
        run_experiment(cfg, tmp_path / "run")
    assert not (tmp_path / "run").exists() or not any((tmp_path / "run").iterdir())


def test_a_12_bit_recording_tracks_as_its_8_bit_twin_with_its_bit_depth(tmp_path, capsys):
    seq = _record(tmp_path, 4, name="rec8.tif")
    twelve = np.rint(seq.frames.astype(np.float64) * (4095 / 255)).astype(np.uint16)
    write_sequence(tmp_path / "rec12.tif", twelve)

    def alpha(path, *extra):
        metrics = _scored(
            tmp_path, path, "experiment.only=[enhanced_pcss]", *extra, run=f"run_{path.stem}{len(extra)}"
        )
        return float(metrics["alpha"].iloc[0])

    eight = alpha(tmp_path / "rec8.tif")
    capsys.readouterr()
    # read on the 16-bit range the beads are a few levels deep: the detector sees nothing, and says why
    assert alpha(tmp_path / "rec12.tif") < 0.1
    assert "sequence rec12: uint16 levels reach only" in capsys.readouterr().out
    assert eight > 0.85
    # the same picture, but for the 12-bit rounding that the sub-pixel refinement sees
    assert alpha(tmp_path / "rec12.tif", "dataset.bit_depth=12") == pytest.approx(eight, abs=0.005)


def test_a_recording_at_another_magnification_gets_a_warning_naming_the_detector_sizes(tmp_path, capsys):
    _record(tmp_path, 3, truth=False)
    common = ["experiment.only=[pcss]", "experiment.print_table=false"]
    rec = tmp_path / "rec.tif"
    run_experiment(
        _compose_recording(rec, *common, "dataset.pixel_um_x=1.25", "dataset.pixel_um_y=1.25"), tmp_path / "a"
    )
    printed = capsys.readouterr().out
    assert (
        "warning: sequence rec: the beads' radii 12.0-20.0 px lie outside the detector's 5-11 px" in printed
    )
    notes = json.loads((tmp_path / "a" / "run.json").read_text())["detector_notes"]
    assert list(notes) == ["rec"] and "radius_px=[11,21]" in notes["rec"]
    paper_camera = ["dataset.pixel_um_x=2.494", "dataset.pixel_um_y=2.491"]
    run_experiment(_compose_recording(rec, *common, *paper_camera), tmp_path / "b")  # 2.49 um/px: sizes fit
    assert "warning" not in capsys.readouterr().out
    # without a calibration the beads' size in um has no size in px: not checked, and said so
    run_experiment(_compose_recording(rec, *common), tmp_path / "n")
    assert "warning" not in capsys.readouterr().out
    info = json.loads((tmp_path / "n" / "run.json").read_text())
    assert info["detector_notes"] == {}
    assert (
        "dataset.bead_diameter_um not checked against the detector's px sizes: no calibration"
        in (info["sequence_notes"]["rec"])
    )
    with pytest.raises(ConfigError, match=r"dataset\.bead_diameter_um = \[50, 30\]"):
        run_experiment(_compose_recording(rec, *common, "dataset.bead_diameter_um=[50,30]"), tmp_path / "c")


def test_a_recording_s_own_calibration_and_interval_reach_the_checks_and_the_speeds(tmp_path, capsys):
    import tifffile

    seq = synth_sequence(SequenceSpec(n_frames=4), rng=np.random.default_rng(9))  # 0.6 mm/s at 2.49 um/px
    meta = {"axes": "TYX", "PhysicalSizeX": 1.25, "PhysicalSizeY": 1.25, "TimeIncrement": 0.1}
    tifffile.imwrite(tmp_path / "rec.ome.tif", seq.frames, ome=True, metadata=meta)
    cfg = _compose_recording(tmp_path / "rec.ome.tif", "experiment.only=[pcss]")
    run_experiment(cfg, tmp_path / "run")
    printed = capsys.readouterr().out
    assert (
        "sequence rec.ome: calibration: 1.25 x 1.25 um/px (file: OME PhysicalSizeX/Y); "
        "frame interval 0.1 s (file: OME TimeIncrement)" in printed
    )
    assert json.loads((tmp_path / "run" / "run.json").read_text())["calibration"] == {
        "pixel_um": [1.25, 1.25],
        "pixel_um_source": "file: OME PhysicalSizeX/Y",
        "dt_s": 0.1,
        "dt_s_source": "file: OME TimeIncrement",
    }
    assert "the beads' radii 12.0-20.0 px lie outside the detector's 5-11 px" in printed
    used = pd.read_csv(tmp_path / "run" / "sequences.csv").iloc[0]
    assert (used["pixel_um_x"], used["pixel_um_y"], used["dt_s"]) == (1.25, 1.25, 0.1)
    assert used["pixel_um_source"] == "file: OME PhysicalSizeX/Y"
    speed = pd.read_csv(tmp_path / "run" / "tracking_metrics.csv")["median_speed_mm_s"].iloc[0]
    assert speed == pytest.approx(0.6 * 1.25 / 2.4925, rel=0.05)  # 24 px a frame, at the file's 1.25 um/px


def test_a_tracker_whose_radius_misses_the_paper_s_drift_in_a_recording_gets_a_warning(tmp_path, capsys):
    _record(tmp_path, 3, truth=False)
    common = ["experiment.only=[pcss]", "experiment.print_table=false"]
    rec = tmp_path / "rec.tif"
    fine = [
        *common,
        "dataset.pixel_um_x=1.25",
        "dataset.pixel_um_y=1.25",
        "dataset.dt_s=0.1",
        "dataset.bead_diameter_um=[15,25]",  # the beads' 12-20 px at 1.25 um/px: the detector's sizes fit
    ]
    run_experiment(_compose_recording(rec, *fine), tmp_path / "a")  # 70 px at 1.25 um/px: 0.875 mm/s, enough
    assert "warning" not in capsys.readouterr().out
    # the paper's platform speed, given: at 1.25 um/px it is 48 px a frame
    paper = "dataset.drift_mm_s=0.6"
    run_experiment(
        _compose_recording(rec, *fine, paper, "experiment.trackers.pcss.search_radius_px=30"), tmp_path / "b"
    )
    printed = capsys.readouterr().out
    assert (
        "warning: sequence rec: tracker pcss follows drifts up to 0.38 mm/s "
        "(search radius 30 px at 1.25 um/px, 0.1 s a frame), below the 0.6 mm/s the recording may drift by"
        in printed
    )
    assert "search_radius_px to at least 58" in printed  # 48 px a frame, and a fifth more
    notes = json.loads((tmp_path / "b" / "run.json").read_text())["tracker_notes"]
    assert list(notes) == ["rec"] and len(notes["rec"]) == 1
    # at the paper's calibration a longer interval moves the beads as far
    paper_camera = ["dataset.pixel_um_x=2.494", "dataset.pixel_um_y=2.491"]
    slower = [
        *common,
        *paper_camera,
        paper,
        "dataset.dt_s=0.2",
        "experiment.trackers.pcss.search_radius_px=30",
    ]
    run_experiment(_compose_recording(rec, *slower), tmp_path / "c")
    assert "tracker pcss follows drifts up to 0.37 mm/s" in capsys.readouterr().out
    # a platform known to move slower needs no more reach: 0.3 mm/s is 12 px a frame at 1.25 um/px
    slow = [*fine, "experiment.trackers.pcss.search_radius_px=30", "dataset.drift_mm_s=0.3"]
    run_experiment(_compose_recording(rec, *slow), tmp_path / "d")
    assert "warning" not in capsys.readouterr().out
    # a faster one needs more: at 1.5 mm/s the default 70 px (0.875 mm/s here) falls short; 1.2 x 120 px
    run_experiment(_compose_recording(rec, *fine, "dataset.drift_mm_s=1.5"), tmp_path / "e")
    assert (
        "below the 1.5 mm/s the recording may drift by (dataset.drift_mm_s): set "
        "experiment.trackers.pcss.search_radius_px to at least 144" in capsys.readouterr().out
    )
    # with no speed given the motion is measured on the detections: 24 px a frame, beyond 15 px
    run_experiment(
        _compose_recording(rec, *fine, "experiment.trackers.pcss.search_radius_px=15"), tmp_path / "f"
    )
    printed = capsys.readouterr().out
    assert "tracker pcss searches 15 px a frame, less than the" in printed
    assert "measured on its detections" in printed


def test_recorded_sequence_takes_one_channel_of_an_ome_tiff(tmp_path):
    import tifffile

    seq = _record(tmp_path, 4)
    data = np.stack([np.zeros_like(seq.frames), seq.frames], axis=1)  # (T, C, Y, X): channel 0 is blank
    tifffile.imwrite(tmp_path / "tc.ome.tif", data, metadata={"axes": "TCYX"})
    overrides = ["dataset.select={C:1}", "experiment.only=[pcss]", "experiment.print_table=false"]
    metrics = _scored(tmp_path, tmp_path / "tc.ome.tif", *overrides)
    assert metrics["sequence"].tolist() == ["tc.ome"] and metrics.loc[0, "alpha"] > 0.85


def test_truth_with_missing_columns_fails_without_output(tmp_path):
    _record(tmp_path, 2, truth=False)
    (tmp_path / "bad.csv").write_text("frame,x,y\n1,2,3\n")
    cfg = _compose_recording(
        tmp_path / "rec.tif", f"dataset.truth={tmp_path / 'bad.csv'}", "experiment.only=[pcss]"
    )
    run_dir = tmp_path / "run"
    with pytest.raises(DataReadError, match="lacks column"):
        run_experiment(cfg, run_dir)
    assert not run_dir.exists() or not any(p.suffix == ".csv" for p in run_dir.iterdir())


def test_a_bad_frame_late_in_a_streamed_recording_fails_the_run_without_output(tmp_path):
    seq = synth_sequence(SequenceSpec(n_frames=4), rng=np.random.default_rng(9))
    frames = seq.frames.astype(np.uint16) * 16
    frames[3, 5, 5] = 4096  # past the 12-bit full scale, in frame 4 only
    write_sequence(tmp_path / "rec.tif", frames)
    cfg = _compose_recording(
        tmp_path / "rec.tif",
        "dataset.bit_depth=12",
        "experiment.only=[enhanced_pcss]",
        "experiment.print_table=false",
    )
    run_dir = tmp_path / "run"
    with pytest.raises(InvalidStackError, match="frame 4"):
        run_experiment(cfg, run_dir)
    assert not run_dir.exists() or not any(run_dir.iterdir())


def test_every_tracker_config_builds_a_tracker():
    cfg = _compose(["experiment=tracking_compare"])
    from workbench.params import build
    from workbench.tracking.linking import TrackerSpec

    kinds = {name: build(TrackerSpec, node).kind for name, node in cfg.experiment.trackers.items()}
    assert kinds == {
        "nearest": "nearest",
        "pcss": "pcss",
        "enhanced_pcss": "enhanced_pcss",
        "pcss_knn": "enhanced_pcss",
        "trackpy": "trackpy",
        "trackpy_drift": "trackpy",
        "laptrack": "laptrack",
    }
    assert cfg.dataset.kind == "synth_sequence" and cfg.dataset.drift_mm_s == 0.6


def test_unknown_tracker_or_sequence_names_fail_at_start(tmp_path):
    from workbench.errors import ConfigError

    for override, message in (
        ("experiment.only=[kalman]", "unknown tracker"),
        ("experiment.only_sequences=[nope]", "unknown sequence"),
    ):
        with pytest.raises(ConfigError, match=message):
            run_experiment(_compose(["experiment=tracking_compare", override]), tmp_path / "r")
        assert not (tmp_path / "r").exists()


def test_saved_sequences_read_back_as_recorded_data(tmp_path):
    from workbench.io.sequences import read_sequence

    cfg = _compose(
        [
            "experiment=tracking_compare",
            "dataset.n_frames=3",
            "experiment.only_sequences=[paper_drift]",
            "experiment.only=[pcss]",
            "experiment.save_sequences=true",
            "experiment.print_table=false",
        ]
    )
    run_experiment(cfg, tmp_path / "run")
    back = read_sequence(
        tmp_path / "run" / "sequence_paper_drift.tif", truth=tmp_path / "run" / "truth_paper_drift.csv"
    )
    assert back.frames.shape == (3, 480, 640) and back.frames.dtype == np.uint8
    truth = pd.read_csv(tmp_path / "run" / "truth.csv")
    assert len(back.truth) == len(truth[truth["sequence"] == "paper_drift"])


def test_cli_bad_sequence_path_is_one_line_and_exit_2(tmp_path, cli):
    run_dir = tmp_path / "run"
    proc = cli(*RECORDING, f"dataset.path={tmp_path / 'missing.tif'}", f"hydra.run.dir={run_dir}")
    assert proc.returncode == 2
    assert proc.stderr.strip().splitlines()[-1].startswith("workbench: error: sequence path")
    assert not run_dir.exists()


@pytest.mark.slow
def test_default_comparison_pins_the_reported_findings(tmp_path):
    """The full default run (14 sequences x 6 trackers, about 100 s): the claims of the closing note."""
    pytest.importorskip("trackpy")
    run_experiment(_compose(["experiment=tracking_compare", "experiment.print_table=false"]), tmp_path)
    m = pd.read_csv(tmp_path / "tracking_metrics.csv").set_index(["sequence", "tracker"])
    alpha = m["alpha"]
    for seq in ("paper_drift_sparse", "paper_drift", "paper_drift_dense", "rotation", "shear", "drift_1p5"):
        assert alpha[seq, "enhanced_pcss"] > 0.95, seq
        assert bool(m.loc[(seq, "enhanced_pcss"), "target_followed"]) is True
    assert alpha["adhesion", "enhanced_pcss"] > 0.9
    # Without a drift estimate, NN and plain trackpy fall behind as density rises: a step above half
    # the bead spacing defeats nearest-neighbour linking (Crocker & Grier 1996), not PCSS (Ruan & Zhao 2005).
    assert alpha["paper_drift_dense", "nearest"] < alpha["paper_drift_dense", "pcss"] - 0.1
    assert alpha["paper_drift_dense", "trackpy"] < alpha["paper_drift_dense", "trackpy_drift"] - 0.3
    # A detector missing 10% of the beads: only the template fallback keeps the tracks.
    assert alpha["missed_10pct", "enhanced_pcss"] > alpha["missed_10pct", "pcss"] + 0.2
