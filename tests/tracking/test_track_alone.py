"""``wb.tracking.track(frames)`` alone does what ``experiment=track`` does: bright-field beads, colloids."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
import pandas as pd
import pytest
from colloids import colloid_video
from hydra import compose, initialize_config_dir
from scipy.optimize import linear_sum_assignment
from scipy.spatial import cKDTree

import workbench as wb
from workbench.cli import CONFIG_DIR, run_experiment

TESTS_BRIGHTFIELD = Path(__file__).resolve().parents[1] / "data" / "brightfield"
#: The 50 bright-field frames beside the checkout, when they are there.
SHARED_BRIGHTFIELD = Path(__file__).resolve().parents[3] / "shared" / "data" / "real" / "brightfield"


def _experiment_tracks(path: Path, run_dir: Path) -> pd.DataFrame:
    overrides = ["experiment=track", "dataset=tiff_sequence", f"dataset.path={path}"]
    with initialize_config_dir(config_dir=CONFIG_DIR, version_base="1.3"):
        cfg = compose(config_name="config", overrides=overrides)
    run_experiment(cfg, run_dir)
    return pd.read_csv(run_dir / "tracks.csv")


@pytest.mark.parametrize(
    "path",
    [
        TESTS_BRIGHTFIELD,
        pytest.param(
            SHARED_BRIGHTFIELD,
            marks=[
                pytest.mark.slow,
                pytest.mark.skipif(not SHARED_BRIGHTFIELD.is_dir(), reason="no shared bright-field frames"),
            ],
        ),
    ],
    ids=["tests-data-8-frames", "shared-50-frames"],
)
def test_track_of_the_frames_as_an_array_gives_the_experiments_tracks(path, tmp_path):
    paths = sorted(path.glob("*.png"))
    frames = np.stack([cv2.imread(str(p), cv2.IMREAD_GRAYSCALE) for p in paths])
    tracks = wb.tracking.track(frames)
    expected = _experiment_tracks(path, tmp_path)
    lengths = tracks.groupby("particle").size()
    assert len(lengths) == 5 and (lengths == len(paths)).all()
    assert tracks.attrs["detector"]["kind"] == "hough" and tracks.attrs["linker"]["kind"] == "lap"
    assert (expected.groupby("particle").size() == lengths).all()
    joined = tracks.merge(expected, on=["frame", "particle"], validate="one_to_one")
    assert len(joined) == len(tracks) == len(expected)
    diff = np.hypot(joined["x_px"] - joined["x"], joined["y_px"] - joined["y"])
    assert diff.max() < 1e-9  # the same positions, to the CSV's digits


def _matched(truth: pd.DataFrame, found: pd.DataFrame, eps_px: float) -> tuple[np.ndarray, np.ndarray]:
    """For each truth row, whether a feature lies within ``eps_px`` (one-to-one per frame); the distances."""
    hit = np.zeros(len(truth), bool)
    dist = []
    for frame, t in truth.groupby("frame"):
        f = found[found["frame"] == frame]
        d = np.hypot(t["x"].to_numpy()[:, None] - f["x_px"].to_numpy()[None, :],
                     t["y"].to_numpy()[:, None] - f["y_px"].to_numpy()[None, :])  # fmt: skip
        r, c = linear_sum_assignment(np.where(d < eps_px, d, 1e9))
        ok = d[r, c] < eps_px
        hit[truth.index.get_indexer(t.index[r[ok]])] = True
        dist.extend(d[r[ok], c[ok]].tolist())
    return hit, np.asarray(dist)


@pytest.mark.parametrize("polarity", ["dark", "bright"])
def test_track_alone_finds_hundreds_of_colloids_a_frame(polarity):
    frames, truth = colloid_video(polarity, n_frames=8)
    truth = truth.reset_index(drop=True)
    tracks = wb.tracking.track(frames)
    assert tracks.attrs["detector"]["kind"] == "spots" and tracks.attrs["detector"]["polarity"] == polarity
    assert tracks.attrs["linker"]["kind"] == "lap"  # diffusing particles
    per_frame = tracks.groupby("frame").size()
    assert len(per_frame) == 8 and per_frame.min() >= 250  # hundreds a frame (290 in the frame)
    hit, dist = _matched(truth, tracks, 2.0)
    # each kind, alone (no other particle within 10 px) and away from the frame edge: a spot cut by
    # the edge is left out, and two closer than the centroid disk are one spot (as trackpy's locate)
    alone = np.zeros(len(truth), bool)
    for _, t in truth.groupby("frame"):
        d, _ = cKDTree(t[["x", "y"]].to_numpy()).query(t[["x", "y"]].to_numpy(), k=2)
        alone[truth.index.get_indexer(t.index)] = d[:, 1] > 10.0
    alone &= ((truth["x"] > 8) & (truth["x"] < 631) & (truth["y"] > 8) & (truth["y"] < 415)).to_numpy()
    kind = truth["kind"].to_numpy()
    # measured (dark, bright): in focus 1.0, 1.0; out of focus 0.83, 0.94; everything 0.735, 0.754
    # (the flipped 10% show the other polarity); precision 0.815, 0.759; 0.38, 0.37 px RMS
    assert hit[alone & (kind == "focus")].mean() > 0.99 and hit[alone & (kind == "wide")].mean() > 0.8
    assert hit.mean() > 0.7 and hit.sum() / len(tracks) > 0.72 and np.sqrt(np.mean(dist**2)) < 0.45
    # particles followed through all 8 frames (measured 212, 221)
    assert (tracks.groupby("particle").size() == 8).sum() > 200
