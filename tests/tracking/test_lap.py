"""The online LAP linker (kind ``lap``): one-to-one global assignment, gap closing, bounded state."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from workbench.errors import ConfigError
from workbench.tracking.lap import LapLinker, link_lap
from workbench.tracking.linking import TrackerSpec, run_tracker
from workbench.tracking.motion import Displacements, TrackSpec, choose_linker


def _brownian(n: int, n_frames: int, sigma_px: float, seed: int, extent=(640.0, 424.0)) -> pd.DataFrame:
    """Truth of ``n`` particles diffusing (sd ``sigma_px`` per axis per frame): frame, particle, x, y."""
    rng = np.random.default_rng(seed)
    start = rng.uniform((0.0, 0.0), extent, (n, 2))
    path = start + np.cumsum(rng.normal(0.0, sigma_px, (n_frames, n, 2)), axis=0)
    k, i = np.meshgrid(np.arange(n_frames), np.arange(n), indexing="ij")
    return pd.DataFrame(
        {"frame": k.ravel() + 1, "particle": i.ravel(), "x": path[..., 0].ravel(), "y": path[..., 1].ravel()}
    )


def _split(tracks: pd.DataFrame, truth: pd.DataFrame, who: int) -> int:
    """Tracks the true particle ``who``'s rows fall into (1: kept whole)."""
    rows = truth[truth["particle"] == who]
    merged = rows.merge(tracks, on=["frame", "x", "y"], suffixes=("_true", ""))
    assert len(merged) == len(rows)
    return int(merged["particle"].nunique())


def test_blinking_particle_stays_one_track():
    truth = _brownian(150, 30, 0.5, seed=1)
    blinker = 7
    gone = (truth["particle"] == blinker) & truth["frame"].isin([10, 11, 12, 20, 21])
    tracks = link_lap(truth[~gone].drop(columns="particle"), TrackerSpec(kind="lap", search_radius_px=2.5))
    assert _split(tracks, truth[~gone], blinker) == 1
    # without the memory, the same blink splits it
    no_memory = TrackerSpec(kind="lap", search_radius_px=2.5, lap_memory_frames=0)
    assert _split(link_lap(truth[~gone].drop(columns="particle"), no_memory), truth[~gone], blinker) == 3


def test_one_long_step_stays_one_track():
    truth = _brownian(150, 20, 0.3, seed=2)
    who = 3
    jump = (truth["particle"] == who) & (truth["frame"] >= 10)
    truth.loc[jump, "x"] += 2.2  # one step of about 7 sigma, inside the 2.5 px radius
    tracks = link_lap(truth.drop(columns="particle"), TrackerSpec(kind="lap", search_radius_px=2.5))
    assert _split(tracks, truth, who) == 1
    assert tracks["particle"].nunique() == 150


def test_the_assignment_is_global_not_greedy():
    linker = LapLinker(4.0, memory_frames=0)
    linker.step(1, [[0.0, 0.0], [2.0, 0.0]])
    # the nearest pair (B to a, 0.8 px) would leave A to b (3.5 px): the sum of squares says A-a, B-b
    assert linker.step(2, [[1.2, 0.0], [3.5, 0.0]]).tolist() == [0, 1]


def test_gap_radius_grows_as_sqrt_of_frames_spanned():
    for distance, same in ((5.9, True), (6.1, False)):  # 3 frames missing: radius 3 sqrt(4) = 6 px
        linker = LapLinker(3.0, memory_frames=3)
        linker.step(1, [[50.0, 50.0]])
        assert linker.step(5, [[50.0 + distance, 50.0]]).tolist() == ([0] if same else [1])


def test_a_track_unseen_longer_than_memory_is_closed_and_forgotten():
    linker = LapLinker(3.0, memory_frames=2)
    linker.step(1, [[10.0, 10.0], [40.0, 10.0]])
    for k in (2, 3, 4):
        linker.step(k, [[40.0, 10.0]])
    assert linker.n_open == 1  # the first track, 3 frames unseen, is gone
    assert linker.step(5, [[10.0, 10.0], [40.0, 10.0]]).tolist() == [2, 1]


def test_adaptive_radius_follows_a_fast_track():
    xy = [[10.0 + 2.6 * k, 10.0] for k in range(8)]  # steps of 2.6 px against a 2 px base radius
    fixed, adaptive = LapLinker(2.0, memory_frames=0), LapLinker(2.0, memory_frames=0, step_history=3)
    slow = [[10.0 + 1.5 * k, 10.0] for k in range(3)]
    for k, p in enumerate(slow):  # steps of its own first, then it speeds up
        fixed.step(k + 1, [p])
        adaptive.step(k + 1, [p])
    ids_fixed = [fixed.step(k + 4, [[slow[-1][0] + 2.6 * (k + 1), 10.0]])[0] for k in range(len(xy))]
    ids_adaptive = [adaptive.step(k + 4, [[slow[-1][0] + 2.6 * (k + 1), 10.0]])[0] for k in range(len(xy))]
    assert len(set(ids_fixed)) == len(xy)  # every step beyond the fixed radius starts a track
    assert set(ids_adaptive) == {0}


def test_state_key_leaves_ids_out_and_decisions_follow_the_state():
    truth = _brownian(60, 12, 0.5, seed=3)
    frames = [g[["x", "y"]].to_numpy() for _, g in truth.groupby("frame")]
    a, b = LapLinker(2.5, memory_frames=2), LapLinker(2.5, memory_frames=2, first_id=1000)
    for k, xy in enumerate(frames):
        ids_a, ids_b = a.step(k + 1, xy), b.step(k + 1, xy)
        assert (ids_b - ids_a == 1000).all()
        assert a.state_key() == b.state_key()
    key = a.state_key()
    hash(key)
    assert len(key) == a.n_open and len(key[0]) == 3  # (last frame, x, y), no step state
    assert len(LapLinker(2.5, step_history=2).state_key()) == 0


def test_markov_frames_counts_memory_and_step_history():
    assert LapLinker(2.0, memory_frames=3).markov_frames == 4
    assert LapLinker(2.0, memory_frames=3, step_history=2).markov_frames == 12
    assert TrackerSpec(kind="lap", lap_memory_frames=1, lap_step_history=0).markov_frames == 2
    assert TrackerSpec(kind="lap").markov_frames == 404
    assert TrackerSpec(kind="enhanced_pcss").markov_frames is None


def test_step_refuses_bad_input():
    linker = LapLinker(2.0)
    linker.step(3, np.zeros((0, 2)))
    with pytest.raises(ConfigError, match="frame 3"):
        linker.step(3, [[1.0, 1.0]])
    with pytest.raises(ConfigError, match="shape"):
        linker.step(4, [1.0, 2.0, 3.0])
    with pytest.raises(ConfigError, match="search_radius_px"):
        LapLinker(0.0)
    with pytest.raises(ConfigError, match="lap_memory_frames"):
        TrackerSpec(kind="lap", lap_memory_frames=-1)


def test_run_tracker_contract_and_dense_brownian_completeness():
    # the walkthrough's density (600 in 640 x 424) and step (0.58 px sd per axis), positions only
    truth = _brownian(600, 30, 0.58, seed=4)
    det = truth.drop(columns="particle").sample(frac=1.0, random_state=0)
    tracks, stats = run_tracker(det, TrackerSpec(kind="lap", search_radius_px=2.9))
    assert stats == {} and list(tracks.columns) == ["frame", "particle", "x", "y"]
    assert tracks.equals(tracks.sort_values(["particle", "frame"]).reset_index(drop=True))
    lengths = tracks.groupby("particle").size()
    assert abs(int((lengths >= 25).sum()) - 600) <= 6  # within 1% of the truth's 600


def test_choose_linker_picks_lap_for_diffusion_and_trackpy_on_request():
    moves = Displacements((0.05, 0.0), 0.55, 18.0, 5000)
    tracker, why = choose_linker(moves)
    assert (tracker.kind, tracker.search_radius_px, tracker.lap_memory_frames) == ("lap", 2.8, 100)
    assert "chose lap" in why
    forced, _ = choose_linker(moves, TrackSpec(linker="trackpy", memory_frames=2))
    assert (forced.kind, forced.trackpy_memory) == ("trackpy", 2)


def test_a_drifting_track_closes_a_long_gap_around_where_the_drift_carried_it():
    truth = _brownian(80, 40, 0.3, seed=5)
    truth["x"] += 1.5 * (truth["frame"] - 1)  # a slow drift, 1.5 px a frame
    who = 11
    gone = (truth["particle"] == who) & truth["frame"].between(15, 24)  # 10 frames out of focus
    det = truth[~gone].drop(columns="particle")
    carried = TrackerSpec(kind="lap", search_radius_px=1.5, lap_drift_px=(1.5, 0.0))
    assert _split(link_lap(det, carried), truth[~gone], who) == 1
    still = TrackerSpec(kind="lap", search_radius_px=1.5)  # searched for where it was: lost
    assert _split(link_lap(det, still), truth[~gone], who) > 1


def test_a_linker_started_later_links_alike_once_its_state_key_matches():
    truth = _brownian(60, 24, 0.5, seed=6, extent=(200.0, 200.0))
    frames = [g[["x", "y"]].to_numpy() for _, g in truth.groupby("frame")]
    whole, late = (LapLinker(2.5, memory_frames=2, step_history=1) for _ in range(2))
    met_at, pairs = None, set()
    for k, xy in enumerate(frames):
        ids = whole.step(k + 1, xy)
        if k + 1 >= 8:  # the second run starts at frame 8
            ids_late = late.step(k + 1, xy)
            if met_at is not None:
                pairs |= set(zip(ids.tolist(), ids_late.tolist(), strict=True))
            elif late.state_key() == whole.state_key():
                met_at = k + 1
    assert met_at is not None and met_at <= 8 + late.markov_frames
    # the same links from there on: the two runs' ids correspond one to one
    assert len(pairs) == len({a for a, _ in pairs}) == len({b for _, b in pairs}) == 60
    assert all(len(row) == 3 + 1 for row in whole.state_key())  # (frame, x, y, one step)
