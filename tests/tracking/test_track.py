"""experiment=track and the detectors behind it: a real bright-field recording, small spots, auto."""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from hydra import compose, initialize_config_dir
from scipy.spatial import cKDTree

from workbench.cli import CONFIG_DIR, run_experiment
from workbench.errors import ConfigError
from workbench.tracking import DetectorSpec, locate
from workbench.tracking.spots import choose_detector, locate_spots

BRIGHTFIELD = Path(__file__).resolve().parents[1] / "data" / "brightfield"


def _compose(*overrides: str):
    with initialize_config_dir(config_dir=CONFIG_DIR, version_base="1.3"):
        return compose(config_name="config", overrides=["experiment=track", *overrides])


@pytest.fixture(scope="module")
def brightfield_run(tmp_path_factory):
    run_dir = tmp_path_factory.mktemp("bf")
    info = run_experiment(_compose(f"dataset.path={BRIGHTFIELD}", "dataset.pixel_um_x=0.15192872980868",
                                   "dataset.pixel_um_y=0.15192872980868"), run_dir)  # fmt: skip
    return run_dir, info


def test_brightfield_gives_five_whole_tracks(brightfield_run):
    run_dir, _ = brightfield_run
    tracks = pd.read_csv(run_dir / "tracks.csv")
    assert list(tracks.columns) == ["frame", "particle", "x", "y", "x_um", "y_um"]
    assert tracks["frame"].min() == 1
    lengths = tracks.groupby("particle").size()
    assert len(lengths) == 5 and (lengths == 8).all()
    motion = pd.read_csv(run_dir / "motion.csv")
    assert list(motion.columns) == [
        "n_tracks", "n_long_tracks", "drift_um_s_x", "drift_um_s_y",
        "msd_exponent", "msd_A_um2_s", "diffusion_um2_s",  # DESIGN.md's, then the same in px and frames
        "drift_px_frame_x", "drift_px_frame_y", "msd_A_px2_frame", "diffusion_px2_frame",
    ]  # fmt: skip
    assert int(motion["n_tracks"].iloc[0]) == 5
    for name in ("emsd.csv", "features.csv", "tracks_overlay.png", "msd.png"):
        assert (run_dir / name).exists()


def test_brightfield_positions_agree_with_trackpy_ring_locator(brightfield_run):
    trackpy = pytest.importorskip("trackpy")
    import cv2

    run_dir, info = brightfield_run
    assert info["detector"]["kind"] == "hough" and "detector=auto chose hough" in info["detector_choice"]
    tracks = pd.read_csv(run_dir / "tracks.csv")
    dist = []
    trackpy.quiet()
    for k, path in enumerate(sorted(BRIGHTFIELD.glob("*.png"))[:3]):
        frame = cv2.imread(str(path), cv2.IMREAD_GRAYSCALE)
        mine = tracks[tracks["frame"] == k + 1]
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # trackpy's own deprecations under pandas 3
            ref = trackpy.locate_brightfield_ring(frame, 15, previous_coords=mine[["y", "x"]].copy())
        d, _ = cKDTree(ref[["x", "y"]].to_numpy()).query(mine[["x", "y"]].to_numpy())
        dist.extend(d.tolist())
    assert np.median(dist) < 0.5


def _spots(n=60, shape=(200, 260), sigma=2.0, contrast=-0.3, seed=0):
    rng = np.random.default_rng(seed)
    yy, xx = np.mgrid[0 : shape[0], 0 : shape[1]]
    xy = rng.uniform(12, np.array(shape[::-1]) - 12, (n, 2))
    tree = cKDTree(xy)
    xy = xy[[not any(j < i for j in tree.query_ball_point(p, 12.0)) for i, p in enumerate(xy)]]
    frame = np.full(shape, 0.6)
    for x0, y0 in xy:
        frame += contrast * np.exp(-((xx - x0) ** 2 + (yy - y0) ** 2) / (2 * sigma**2))
    frame += rng.normal(0, 0.01, shape)
    return np.clip(frame, 0, 1), xy


@pytest.mark.parametrize(("contrast", "polarity"), [(-0.3, "dark"), (0.3, "bright")])
def test_spots_are_found_sub_pixel_and_auto_names_their_polarity(contrast, polarity):
    frame, xy = _spots(contrast=contrast)
    found = locate_spots(frame, radius_px=4, polarity=polarity)
    d, _ = cKDTree(found[["x", "y"]].to_numpy()).query(xy)
    assert len(found) == len(xy) and np.median(d) < 0.15 and d.max() < 0.5
    choice = choose_detector(frame)
    assert (choice.kind, choice.polarity) == ("spots", polarity)
    auto = locate((frame * 255).astype(np.uint8), detector=DetectorSpec(kind="auto"))
    assert abs(len(auto) - len(xy)) <= 1


def test_a_flat_frame_has_no_spots_and_auto_says_so():
    flat = np.full((64, 64), 0.5)
    assert locate_spots(flat, radius_px=3).empty
    with pytest.raises(Exception, match="no particle"):
        choose_detector(flat)


def test_detector_spec_checks_polarity_and_um_sizes():
    with pytest.raises(ConfigError, match="polarity"):
        DetectorSpec(polarity="grey")
    assert DetectorSpec(radius_um=(1.0, 2.0)).in_px((0.5, 0.5)).radius_px == (2.0, 4.0)


def test_frames_without_particles_are_reported(tmp_path):
    from workbench.io.sequences import write_sequence

    frame, _ = _spots(n=20)
    frames = np.stack([frame] * 4 + [np.full_like(frame, 0.6)] * 2).astype(np.float32)
    path = write_sequence(tmp_path / "seq.tif", frames)
    overrides = ["detector=spots", "experiment.detector.polarity=dark", "experiment.detector.radius_px=[4,4]"]
    cfg = _compose(f"dataset.path={path}", *overrides, "experiment.min_track_frames=3")
    info = run_experiment(cfg, tmp_path / "run")
    assert info["frames_without_particles"] == [5, 6]
    counts = pd.read_csv(tmp_path / "run" / "features.csv")
    assert counts["n_features"].tolist()[-2:] == [0, 0]


@pytest.mark.slow
def test_walkthrough_like_recording_with_turnover(tmp_path):
    """About 600 dark 1 um colloids per 640 x 424 frame (0.3509 um/px, 24 fps), diffusing in water
    and carried slowly across the field (12.6 um/s, 1.5 px/frame: particles leave and enter), as a
    TIFF; ``experiment=track`` with the calibration and interval only, as the issue's condition runs it.
    """
    from workbench.io.sequences import write_sequence
    from workbench.synth import Camera, NoiseSpec, Optics, SequenceSpec, synth_sequence
    from workbench.synth.scene import BeadAppearance

    spec = SequenceSpec(n_frames=400, n_beads=600, diameter_um=(1.0, 1.0), drift_mm_s=0.0126, jitter_px=0.0,
                        dt_s=0.04171, brownian=True, min_gap_um=0.5, defocus_sd_um=0.5, focus_um=2.5,
                        appearance=BeadAppearance(-0.8, 0.22, -0.8, -0.8))  # fmt: skip
    optics = Optics(na=0.4, pixel_um_x=0.3509, pixel_um_y=0.3509)
    seq = synth_sequence(spec, rng=np.random.default_rng(0), optics=optics, camera=Camera(640, 424),
                         noise=NoiseSpec(), noise_rng=np.random.default_rng(1))  # fmt: skip
    true_lengths = seq.truth.groupby("particle").size()
    path = write_sequence(tmp_path / "colloids.tif", seq.frames)
    cfg = _compose(f"dataset.path={path}", "dataset.pixel_um_x=0.3509", "dataset.pixel_um_y=0.3509",
                   "dataset.dt_s=0.04171")  # fmt: skip
    info = run_experiment(cfg, tmp_path / "run")
    per_frame = pd.read_csv(tmp_path / "run" / "features.csv")["n_features"].mean()
    d_true = spec.diffusion_um2_s(1.0)
    print(
        f"\nturnover check: {len(seq.truth) / spec.n_frames:.0f} true, {per_frame:.0f} found per frame; "
        f"{int((true_lengths >= 25).sum())} true and {info['n_long_tracks']} tracked tracks of >= 25 frames "
        f"({info['n_tracks']} tracks); MSD exponent {info['msd_exponent']:.3f}; "
        f"D {info['diffusion_um2_s']:.4f} um^2/s against {d_true:.4f}; drift {info['drift_um_s_x']:.2f} um/s"
    )
    assert info["detector"]["kind"] == "spots" and info["linker"]["kind"] == "lap"
    assert per_frame >= 400 and info["n_long_tracks"] >= 1000
    true_long = int((true_lengths >= 25).sum())
    assert abs(info["n_long_tracks"] - true_long) <= 0.1 * true_long  # tracks as complete as the truth
    assert 0.9 <= info["msd_exponent"] <= 1.2
    assert info["diffusion_um2_s"] == pytest.approx(d_true, rel=0.25)
    assert info["drift_um_s_x"] == pytest.approx(12.6, rel=0.1)
