"""The public tracking API: locate, link and track on tables with trackpy's column names."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

import workbench.tracking as wbt
from workbench.errors import ConfigError, InvalidStackError
from workbench.synth import NoiseSpec, sequence
from workbench.tracking.detect import detect
from workbench.tracking.linking import link as engine_link


@pytest.fixture(scope="module")
def noisy_sequence():
    """Eight frames of the paper's drift (0.6 mm/s) at 26 dB."""
    return sequence(seed=3, n_frames=8, noise=NoiseSpec())


def test_every_public_name_is_exported_and_documented():
    for name in wbt.__all__:
        obj = getattr(wbt, name)
        doc = obj.__doc__ or ""
        assert "References" in doc and "Examples" in doc, name


def test_locate_gives_trackpy_columns_and_the_detector_positions(noisy_sequence):
    frame = noisy_sequence.frames[0]
    features = wbt.locate(frame, frame_no=1)
    assert list(features.columns) == ["x", "y", "r", "frame"]
    assert (features["frame"] == 1).all() and features["frame"].dtype == np.int64
    pd.testing.assert_frame_equal(features[["x", "y", "r"]], detect(frame).reset_index(drop=True))
    # x is the column, y the row: every truth bead of frame 1 away from the edges has a feature near it.
    truth = noisy_sequence.truth[noisy_sequence.truth["frame"] == 1]
    inner = truth[(truth["x"] > 15) & (truth["x"] < 625) & (truth["y"] > 15) & (truth["y"] < 465)]
    d = np.hypot(
        inner["x"].to_numpy()[:, None] - features["x"].to_numpy()[None, :],
        inner["y"].to_numpy()[:, None] - features["y"].to_numpy()[None, :],
    )
    assert len(inner) >= 10 and (d.min(axis=1) < 1.0).mean() > 0.9
    assert "frame" not in wbt.locate(frame).columns


def test_locate_with_the_zncc_detector_learns_a_template(noisy_sequence):
    features = wbt.locate(noisy_sequence.frames[0], detector=wbt.DetectorSpec(kind="zncc"))
    assert len(features) >= 10 and {"x", "y", "r"} <= set(features.columns)


def test_track_follows_the_beads(noisy_sequence):
    tracks = wbt.track(noisy_sequence.frames)
    assert {"frame", "particle", "x", "y", "r"} <= set(tracks.columns)
    assert sorted(tracks["frame"].unique()) == list(range(1, 9))
    scores = wbt.score_tracks(noisy_sequence.truth, tracks)
    assert scores.alpha > 0.9 and scores.jsc > 0.85 and scores.id_switches <= 1
    assert tracks.attrs["link_stats"]["pcss_accepted"] > 0


def test_link_keeps_the_engine_tracks_and_adds_the_feature_columns(noisy_sequence):
    frames = noisy_sequence.frames
    features = pd.concat([wbt.locate(f, frame_no=k + 1) for k, f in enumerate(frames)], ignore_index=True)
    tracks = wbt.link(features, frames=frames)
    expected, stats = engine_link(features, wbt.TrackerSpec(), frames=frames)
    pd.testing.assert_frame_equal(tracks[["frame", "particle", "x", "y"]], expected, check_dtype=False)
    assert tracks.attrs["link_stats"] == stats
    # rows that are features carry their radius; template-matched positions have none
    located = tracks.merge(features, on=["frame", "x", "y"], how="left", suffixes=("", "_f"))
    assert np.array_equal(located["r"].isna(), located["r_f"].isna())
    assert tracks["r"].notna().mean() > 0.9


def test_link_without_frames_uses_plain_pcss_and_enhanced_pcss_needs_them(noisy_sequence):
    truth = noisy_sequence.truth
    features = truth[["frame", "x", "y"]].sample(frac=1.0, random_state=0)
    tracks = wbt.link(features)
    assert "particle" in tracks.columns and len(tracks) == len(truth)
    assert wbt.score_tracks(truth, tracks).alpha > 0.95
    pcss, _ = engine_link(features, wbt.TrackerSpec(kind="pcss"))
    pd.testing.assert_frame_equal(tracks, pcss, check_dtype=False)
    with pytest.raises(ConfigError, match="needs the frames"):
        wbt.link(features, tracker=wbt.TrackerSpec(kind="enhanced_pcss"))


def test_link_refuses_frames_from_zero_and_missing_columns():
    with pytest.raises(ConfigError, match="from 1"):
        wbt.link(pd.DataFrame({"frame": [0, 1], "x": [1.0, 2.0], "y": [1.0, 1.0]}))
    with pytest.raises(ConfigError, match="frame"):
        wbt.link(pd.DataFrame({"x": [1.0], "y": [1.0]}))


def test_link_of_no_features_is_an_empty_table():
    tracks = wbt.link(pd.DataFrame({"frame": [], "x": [], "y": [], "r": []}))
    assert tracks.empty and {"frame", "particle", "x", "y", "r"} <= set(tracks.columns)


def test_track_refuses_a_single_frame():
    with pytest.raises(InvalidStackError):
        wbt.track(np.zeros((48, 64), np.uint8))
