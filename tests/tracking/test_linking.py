"""Linkers behind one interface: hand-built point sets and the default drifting sequence."""

from __future__ import annotations

import sys

import numpy as np
import pandas as pd
import pytest

from workbench.errors import ConfigError
from workbench.tracking.linking import MissingPeerError, TrackerSpec, run_tracker
from workbench.tracking.pcss import PatternSpec
from workbench.tracking.scores import score_tracks


def _drifting_points(n_frames: int, drift: tuple[float, float], rng: np.random.Generator, n: int = 150):
    """Random points (min spacing 14 px) translated by ``drift`` per frame; truth and detections."""
    pts: list[np.ndarray] = []
    while len(pts) < n:
        p = rng.uniform([0, 0], [400, 300])
        if all(np.hypot(*(p - q)) >= 14.0 for q in pts):
            pts.append(p)
    base = np.array(pts)
    rows = [(k + 1, i, *(base[i] + np.multiply(drift, k))) for k in range(n_frames) for i in range(n)]
    truth = pd.DataFrame(rows, columns=["frame", "particle", "x", "y"])
    return truth, truth.drop(columns="particle").sample(frac=1.0, random_state=0)


def test_pcss_ignores_a_drift_larger_than_the_bead_spacing():
    truth, det = _drifting_points(6, (24.06, 0.0), np.random.default_rng(1))
    pcss, _ = run_tracker(det, TrackerSpec(kind="pcss", pattern=PatternSpec(radius_px=60.0)))
    s = score_tracks(truth, pcss)
    assert s.alpha == 1.0 and s.id_switches == 0 and pcss["particle"].nunique() == 150
    # (One-to-one NN is also exact here: for a pure translation the identity is the optimal assignment.)


def test_nearest_follows_slow_motion_and_predict_track_follows_constant_velocity():
    truth, det = _drifting_points(6, (3.0, 1.0), np.random.default_rng(2))
    nearest, _ = run_tracker(det, TrackerSpec(kind="nearest", search_radius_px=6.0))
    assert score_tracks(truth, nearest).alpha == 1.0
    truth, det = _drifting_points(6, (20.0, 0.0), np.random.default_rng(2), n=3)
    # Three points are too few for PCSS patterns; with the track's velocity NN keeps up after frame 2.
    tr, _ = run_tracker(det, TrackerSpec(kind="nearest", search_radius_px=25.0, predict="track"))
    assert score_tracks(truth, tr).alpha == 1.0


def test_a_lost_track_ends_and_is_never_joined_to_another_bead():
    det = pd.DataFrame(
        [(1, 10.0, 10.0), (2, 12.0, 10.0), (3, 14.0, 10.0), (4, 100.0, 100.0), (5, 102.0, 100.0)],
        columns=["frame", "x", "y"],
    )
    tr, stats = run_tracker(det, TrackerSpec(kind="nearest", search_radius_px=5.0))
    assert sorted(tr.groupby("particle")["frame"].apply(list).tolist()) == [[1, 2, 3], [4, 5]]
    assert stats["tracks_ended"] == 1
    tr, _ = run_tracker(det, TrackerSpec(kind="pcss"))
    assert tr["particle"].nunique() == 2


def test_one_frame_and_empty_frames():
    det = pd.DataFrame([(1, 5.0, 5.0), (1, 50.0, 5.0)], columns=["frame", "x", "y"])
    tr, _ = run_tracker(det, TrackerSpec(kind="pcss"), n_frames=1)
    assert list(tr.columns) == ["frame", "particle", "x", "y"] and tr["particle"].tolist() == [0, 1]
    gap = pd.DataFrame([(1, 5.0, 5.0), (3, 5.0, 5.0)], columns=["frame", "x", "y"])
    tr, _ = run_tracker(gap, TrackerSpec(kind="nearest"), n_frames=3)
    assert tr["particle"].tolist() == [0, 1]  # frame 2 had nothing: the track ended
    empty, _ = run_tracker(pd.DataFrame(columns=["frame", "x", "y"]), TrackerSpec(kind="pcss"), n_frames=4)
    assert empty.empty


def test_bad_tracker_input():
    with pytest.raises(ConfigError, match="lack column"):
        run_tracker(pd.DataFrame({"x": [1.0]}), TrackerSpec(kind="nearest"))
    with pytest.raises(ConfigError, match="needs the frames"):
        run_tracker(pd.DataFrame({"frame": [1], "x": [1.0], "y": [1.0]}), TrackerSpec(kind="enhanced_pcss"))
    with pytest.raises(ConfigError, match="unknown tracker"):
        TrackerSpec(kind="kalman")
    with pytest.raises(ConfigError, match="rho"):
        TrackerSpec(rho=1.5)


def test_enhanced_pcss_follows_the_default_drifting_sequence_without_the_drift(
    drifting_sequence, drifting_detections
):
    seq = drifting_sequence
    tracks, stats = run_tracker(drifting_detections, TrackerSpec(kind="enhanced_pcss"), frames=seq.frames)
    first = seq.truth[seq.truth["frame"] == 1]
    centre = int(first["particle"].to_numpy()[np.argmin(np.hypot(first["x"] - 319.5, first["y"] - 239.5))])
    s = score_tracks(seq.truth, tracks, target=centre)
    assert s.alpha > 0.9 and s.jsc > 0.9 and s.rmse_px < 0.35
    assert s.id_switches <= 2
    assert s.target_followed is True
    assert stats["pcss_accepted"] > 0.6 * (stats["pcss_accepted"] + stats["fallback_tried"])
    # The naive peer, without the drift, does worse on the same detections.
    nearest, _ = run_tracker(drifting_detections, TrackerSpec(kind="nearest", search_radius_px=30.0))
    assert score_tracks(seq.truth, nearest).alpha < s.alpha


def test_template_fallback_locates_a_bead_the_detector_missed(drifting_sequence, drifting_detections):
    seq = drifting_sequence
    truth = seq.truth
    # Drop one interior bead's detections in frames 5-7: PCSS cannot find it, the template can.
    target = truth[(truth["frame"] == 5) & truth["x"].between(200, 440) & truth["y"].between(120, 360)]
    pid = int(target["particle"].iloc[0])
    t_xy = truth[(truth["particle"] == pid) & truth["frame"].between(5, 7)]
    det = drifting_detections.copy()
    drop = np.zeros(len(det), bool)
    for _, row in t_xy.iterrows():
        drop |= (det["frame"].to_numpy() == row["frame"]) & (
            np.hypot(det["x"].to_numpy() - row["x"], det["y"].to_numpy() - row["y"]) < 5
        )
    det = det[~drop]
    enh, _ = run_tracker(det, TrackerSpec(kind="enhanced_pcss"), frames=seq.frames)
    pcss, _ = run_tracker(det, TrackerSpec(kind="pcss"), frames=seq.frames)
    assert score_tracks(truth, enh, target=pid).target_followed is True
    assert score_tracks(truth, pcss, target=pid).target_followed is False
    # The template positions are sub-pixel close to the truth.
    merged = t_xy.merge(enh, on="frame", suffixes=("", "_e"))
    d = np.hypot(merged["x"] - merged["x_e"], merged["y"] - merged["y_e"]).groupby(merged["frame"]).min()
    assert (d < 1.0).all()


def test_trackpy_peer_with_and_without_drift_predictor(drifting_sequence, drifting_detections):
    pytest.importorskip("trackpy")
    seq = drifting_sequence
    plain, _ = run_tracker(drifting_detections, TrackerSpec(kind="trackpy", search_radius_px=30.0))
    drift, _ = run_tracker(
        drifting_detections, TrackerSpec(kind="trackpy", search_radius_px=30.0, trackpy_predictor="drift")
    )
    assert list(plain.columns) == ["frame", "particle", "x", "y"]
    a_plain = score_tracks(seq.truth, plain).alpha
    a_drift = score_tracks(seq.truth, drift).alpha
    assert a_drift > 0.9 and a_drift > a_plain


def test_trackpy_missing_gives_a_clear_error(monkeypatch):
    monkeypatch.setitem(sys.modules, "trackpy", None)
    with pytest.raises(MissingPeerError, match="pip install 'trackpy"):
        run_tracker(pd.DataFrame({"frame": [1], "x": [1.0], "y": [1.0]}), TrackerSpec(kind="trackpy"))


def test_trackpy_link_strategy_is_named(monkeypatch):
    trackpy = pytest.importorskip("trackpy")
    seen = {}

    def fake_link(df, search_range, **kwargs):
        seen.update(kwargs)
        return df.assign(particle=np.arange(len(df)))

    monkeypatch.setattr(trackpy, "link", fake_link)
    det = pd.DataFrame({"frame": [1, 2], "x": [1.0, 1.5], "y": [1.0, 1.0]})
    run_tracker(det, TrackerSpec(kind="trackpy"))
    assert seen["link_strategy"] == "recursive"  # trackpy's own choice without numba
    run_tracker(det, TrackerSpec(kind="trackpy", trackpy_link_strategy="numba"))
    assert seen["link_strategy"] == "numba"
    with pytest.raises(ConfigError, match="trackpy_link_strategy"):
        TrackerSpec(trackpy_link_strategy="fast")
