"""A long recording tracked in chunks of time writes the same tracks.csv as one pass."""

from __future__ import annotations

import sys

import numpy as np
import pandas as pd
import pytest

from workbench.errors import ConfigError
from workbench.io import open_sequence, write_sequence
from workbench.tracking import DetectorSpec, TrackerSpec
from workbench.tracking.chunks import (
    ChunkSpec,
    canonical_ids,
    linker_state,
    track_in_chunks,
    tracks_csv_table,
)
from workbench.tracking.detect import detect
from workbench.tracking.linking import checked_detections, run_tracker

N_FRAMES = 240


def blinking_positions(n_frames: int = N_FRAMES, n: int = 25, seed: int = 3) -> np.ndarray:
    """Brownian particles in 120 x 100 px blinking off for 1-4 frames: (frame, particle, x/y), NaN off."""
    rng = np.random.default_rng(seed)
    xy = np.column_stack([rng.uniform(0, 120, n), rng.uniform(0, 100, n)])
    out = np.full((n_frames, n, 2), np.nan)
    off = np.zeros(n, np.int64)  # frames each particle stays off
    for k in range(n_frames):
        xy = np.clip(xy + rng.normal(0.0, 1.2, xy.shape), 0.0, [120.0, 100.0])
        off = np.where(off > 0, off - 1, np.where(rng.random(n) < 0.08, rng.integers(1, 5, n), 0))
        out[k, off == 0] = xy[off == 0]
    return out


def positions(frame: np.ndarray) -> dict[str, np.ndarray]:
    """The detector of a frame of positions: its particles that are on (px)."""
    on = np.isfinite(frame[:, 0])
    return {"x": frame[on, 0], "y": frame[on, 1]}


@pytest.fixture(scope="module")
def recording() -> np.ndarray:
    return blinking_positions()


def one_pass_csv(frames: np.ndarray, detector, tracker: TrackerSpec, pixel_um=None) -> str:
    """tracks.csv of one pass: every frame detected, then linked once by run_tracker."""
    det = pd.concat(
        [pd.DataFrame(detector(f)).assign(frame=k + 1) for k, f in enumerate(frames)], ignore_index=True
    )
    tracks, _ = run_tracker(checked_detections(det), tracker, n_frames=len(frames))
    return tracks_csv_table(tracks, pixel_um).to_csv(index=False, lineterminator="\n")


TRACKERS = {
    "nearest": TrackerSpec(kind="nearest", search_radius_px=4.0),
    "nearest_predict": TrackerSpec(kind="nearest", search_radius_px=4.0, predict="track"),
    "trackpy_memory3": TrackerSpec(kind="trackpy", search_radius_px=5.0, trackpy_memory=3),
    "lap": TrackerSpec(kind="lap", search_radius_px=5.0, lap_memory_frames=3, lap_step_history=0),
    "lap_adaptive": TrackerSpec(kind="lap", search_radius_px=4.0, lap_memory_frames=2, lap_step_history=2),
}


@pytest.fixture(scope="module")
def one_pass(recording) -> dict[str, str]:
    return {name: one_pass_csv(recording, positions, spec) for name, spec in TRACKERS.items()}


def test_one_pass_numbers_particles_by_first_appearance(recording, one_pass):
    for name in TRACKERS:
        table = pd.read_csv(pd.io.common.StringIO(one_pass[name]))
        assert table["particle"].max() + 1 == table["particle"].nunique() > 25
        assert canonical_ids(table)["particle"].tolist() == table["particle"].tolist(), name


@pytest.mark.parametrize(
    ("tracker", "chunk_frames", "overlap_frames"),
    [
        ("nearest", 50, 1),
        ("nearest", 37, 9),
        ("nearest", N_FRAMES, 4),  # one chunk
        ("nearest_predict", 45, 6),
        ("trackpy_memory3", 80, 16),
        ("trackpy_memory3", 33, 30),  # overlaps as long as the chunks
        ("lap", 50, 8),
        ("lap_adaptive", 70, 12),
        ("lap_adaptive", 60, None),  # the default overlap: twice the linker's K
    ],
)
def test_chunked_tracks_csv_is_byte_identical_to_one_pass(
    recording, one_pass, tmp_path, tracker, chunk_frames, overlap_frames
):
    out = tmp_path / "tracks.csv"
    run = track_in_chunks(
        recording, positions, TRACKERS[tracker], ChunkSpec(chunk_frames, overlap_frames), out=out
    )
    assert out.read_text() == one_pass[tracker]
    assert run.chunks == -(-N_FRAMES // chunk_frames)
    assert run.linking == "chunked"
    assert run.n_rows == len(one_pass[tracker].splitlines()) - 1
    assert run.features_per_frame.sum() == np.isfinite(recording[:, :, 0]).sum()


def test_an_overlap_too_short_to_agree_runs_the_chunk_again(recording, one_pass, tmp_path):
    # trackpy with memory 3 needs 4 frames of agreeing links: a 4-frame overlap rarely has them
    out = tmp_path / "tracks.csv"
    lines: list[str] = []
    run = track_in_chunks(
        recording, positions, TRACKERS["trackpy_memory3"], ChunkSpec(50, 4), out=out, echo=lines.append
    )
    assert run.reruns >= 1
    assert any("run again from frame" in line for line in lines)
    assert out.read_text() == one_pass["trackpy_memory3"]
    assert run.frames_processed > N_FRAMES + 7 * 4  # the overlaps and the reruns' longer ones


def test_two_worker_processes_write_what_one_process_writes(recording, one_pass, tmp_path):
    spec = ChunkSpec(chunk_frames=60, overlap_frames=8, workers=2, backend="process")
    run = track_in_chunks(recording, positions, TRACKERS["trackpy_memory3"], spec, out=tmp_path / "t.csv")
    assert (tmp_path / "t.csv").read_text() == one_pass["trackpy_memory3"]
    assert run.record()["worker_processes"] == 2


def test_ray_tasks_write_what_one_process_writes(recording, one_pass, tmp_path):
    ray = pytest.importorskip("ray")
    import cloudpickle

    cloudpickle.register_pickle_by_value(sys.modules[__name__])  # the test's detector, in Ray's workers
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    try:
        spec = ChunkSpec(chunk_frames=60, overlap_frames=8, workers=2, backend="ray")
        track_in_chunks(recording, positions, TRACKERS["nearest"], spec, out=tmp_path / "t.csv")
    finally:
        ray.shutdown()
    assert (tmp_path / "t.csv").read_text() == one_pass["nearest"]


def spots(n_frames: int = 40) -> np.ndarray:
    """uint8 frames of 6 bright spots on 32 x 40 px, drifting 0.5 px a frame, two blinking."""
    rng = np.random.default_rng(1)
    yy, xx = np.mgrid[0:32, 0:40]
    start = np.array([[6.0, 6.0], [20.0, 8.0], [33.0, 7.0], [8.0, 22.0], [22.0, 24.0], [33.0, 25.0]])
    frames = np.empty((n_frames, 32, 40), np.uint8)
    for k in range(n_frames):
        img = np.full((32, 40), 20.0)
        xy = start + np.array([0.1 * k, 0.05 * k]) + rng.normal(0, 0.3, start.shape)
        for i, (x, y) in enumerate(xy):
            if not (i < 2 and k % 7 in (3, 4)):
                img += 180.0 * np.exp(-((xx - x) ** 2 + (yy - y) ** 2) / (2 * 1.3**2))
        frames[k] = np.clip(img + rng.normal(0, 2.0, img.shape), 0, 255).astype(np.uint8)
    return frames


def test_a_tiff_read_a_chunk_at_a_time_gives_one_pass_tracks_in_um(tmp_path):
    frames = spots()
    seq = open_sequence(write_sequence(tmp_path / "rec.tif", frames))
    det = DetectorSpec(kind="spots", radius_px=(2.0, 2.0), polarity="bright")
    tracker = TrackerSpec(kind="trackpy", search_radius_px=2.5, trackpy_memory=2)
    run = track_in_chunks(
        seq.frames, det, tracker, ChunkSpec(9, 6), out=tmp_path / "t.csv", pixel_um=(0.5, 0.25)
    )
    expected = one_pass_csv(frames, lambda f: detect(f, det), tracker, (0.5, 0.25))
    assert (tmp_path / "t.csv").read_text() == expected
    table = pd.read_csv(tmp_path / "t.csv")
    assert list(table.columns) == ["frame", "particle", "x", "y", "x_um", "y_um"]
    assert np.allclose(table["y_um"], 0.25 * table["y"])
    assert run.n_tracks == table["particle"].nunique() >= 6


def test_a_linker_with_unbounded_state_is_linked_in_one_pass(tmp_path):
    frames = spots(20)
    det = DetectorSpec(kind="spots", radius_px=(2.0, 2.0), polarity="bright")
    tracker = TrackerSpec(kind="enhanced_pcss", search_radius_px=3.0, template_half_px=4)
    lines: list[str] = []
    run = track_in_chunks(frames, det, tracker, ChunkSpec(6, 2), out=tmp_path / "t.csv", echo=lines.append)
    assert run.linking == "one pass" and run.markov_frames is None
    assert "template" in lines[0]
    found = pd.concat([detect(f, det).assign(frame=k + 1) for k, f in enumerate(frames)])
    tracks, _ = run_tracker(found, tracker, frames=frames)
    assert (tmp_path / "t.csv").read_text() == tracks_csv_table(tracks, None).to_csv(
        index=False, lineterminator="\n"
    )


def test_linker_states():
    assert linker_state(TrackerSpec(kind="nearest"))[0] == 1
    assert linker_state(TrackerSpec(kind="pcss"))[0] == 2
    assert linker_state(TrackerSpec(kind="trackpy", trackpy_memory=0))[0] == 1
    assert linker_state(TrackerSpec(kind="trackpy", trackpy_predictor="drift"))[0] is None
    assert linker_state(TrackerSpec(kind="laptrack"))[0] is None
    assert linker_state(TrackerSpec(kind="lap", lap_memory_frames=3, lap_step_history=0))[0] == 4


@pytest.mark.parametrize(
    ("options", "key"),
    [
        ({"chunk_frames": 0}, "chunk_frames"),
        ({"overlap_frames": 0}, "overlap_frames"),
        ({"workers": 0}, "workers"),
        ({"workers": 2}, "workers"),  # serial runs one
        ({"backend": "spark"}, "backend"),
    ],
)
def test_bad_chunk_options_are_refused_with_the_key(options, key):
    with pytest.raises(ConfigError, match=key):
        ChunkSpec(**options)


def test_an_overlap_shorter_than_the_linker_state_is_refused(recording, tmp_path):
    with pytest.raises(ConfigError, match="overlap_frames"):
        track_in_chunks(recording, positions, TRACKERS["trackpy_memory3"], ChunkSpec(50, 3), out=tmp_path)


def _compose(*overrides: str):
    from hydra import compose, initialize_config_dir

    from workbench.cli import CONFIG_DIR

    with initialize_config_dir(config_dir=CONFIG_DIR, version_base="1.3"):
        return compose(config_name="config", overrides=["experiment=track_long", *overrides])


@pytest.mark.slow  # experiment=track writes its figures and movie too
def test_experiment_track_long_writes_the_tracks_of_experiment_track(tmp_path):
    from workbench.cli import run_experiment

    path = write_sequence(tmp_path / "rec.tif", spots(30))
    info = run_experiment(
        _compose(f"dataset.path={path}", "experiment.chunk_frames=8", "progress=false"), tmp_path / "long"
    )
    run_experiment(_compose(f"dataset.path={path}", "experiment=track", "progress=false"), tmp_path / "one")
    long = pd.read_csv(tmp_path / "long" / "tracks.csv")
    one = pd.read_csv(tmp_path / "one" / "tracks.csv").sort_values(["frame", "particle"], ignore_index=True)
    pd.testing.assert_frame_equal(long, one)
    assert info["linker"]["kind"] == "lap" and info["chunks"]["chunks"] == 4
    assert info["chunks"]["frames_per_s"] > 0 and info["chunks"]["frames_per_s_per_worker"] > 0
    assert pd.read_csv(tmp_path / "long" / "features.csv")["n_features"].sum() == len(long)


@pytest.mark.parametrize(
    ("override", "key"),
    [
        ("experiment.chunk_frames=0", "chunk_frames"),
        ("experiment.backend=spark", "backend"),
        ("experiment.workers=3", "workers"),
    ],
)
def test_experiment_track_long_refuses_bad_chunks_and_leaves_nothing(tmp_path, override, key):
    from workbench.cli import run_experiment

    path = write_sequence(tmp_path / "rec.tif", spots(4))
    with pytest.raises(ConfigError, match=key):
        run_experiment(_compose(f"dataset.path={path}", override), tmp_path / "run")
    assert not (tmp_path / "run").exists()
