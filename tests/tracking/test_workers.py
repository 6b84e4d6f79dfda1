"""Frames detected on worker threads or processes: the tables of one frame after the other, in order."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
from omegaconf import OmegaConf

import workbench.tracking as wbt
from workbench.errors import ConfigError, InvalidImageError
from workbench.experiments.tracking_compare import detect_all, experiment_pool, experiment_workers
from workbench.io.sequences import SequenceFrames
from workbench.tracking.detect import FRAMES_IN_FLIGHT_PER_WORKER, DetectorSpec, detect, detect_frames
from workbench.tracking.engine import link_as_detected
from workbench.tracking.linking import TrackerSpec, run_tracker


def test_detect_frames_on_threads_gives_each_frame_s_own_table_in_order(drifting_sequence):
    frames = drifting_sequence.frames[:6]
    one = [detect(f) for f in frames]
    threaded = list(detect_frames(frames, workers=3))
    assert len(threaded) == len(one) and sum(len(t) for t in one) > 100
    for a, b in zip(one, threaded, strict=True):
        pd.testing.assert_frame_equal(a, b, check_exact=True)


def test_batch_and_track_are_the_same_whatever_the_workers(drifting_sequence):
    frames = drifting_sequence.frames[:6]
    spec = DetectorSpec()
    pd.testing.assert_frame_equal(
        wbt.batch(frames, detector=spec), wbt.batch(frames, detector=spec, workers=2), check_exact=True
    )
    one, two = wbt.track(frames, detector=spec), wbt.track(frames, detector=spec, workers=2)
    pd.testing.assert_frame_equal(one, two, check_exact=True)
    assert one["particle"].nunique() >= 20
    assert one.attrs == two.attrs


def test_a_streamed_recording_is_read_a_few_frames_ahead_only(drifting_sequence):
    frames = drifting_sequence.frames[:8]
    read = []

    def open_pass():
        for k, frame in enumerate(frames):
            read.append(k)
            yield frame

    streamed = SequenceFrames(open_pass, len(frames), frames.shape[1:], frames.dtype, "stream")
    workers = 2
    ahead = []
    for k, _ in enumerate(detect_frames(streamed, workers=workers)):
        ahead.append(len(read) - (k + 1))  # frames read but not yet given back
    assert len(ahead) == len(frames)
    assert max(ahead) <= FRAMES_IN_FLIGHT_PER_WORKER * workers
    features = wbt.batch(streamed, detector=DetectorSpec(), workers=workers)
    pd.testing.assert_frame_equal(features, wbt.batch(frames, detector=DetectorSpec()), check_exact=True)


def test_a_bad_frame_on_a_worker_is_refused_with_its_error(drifting_sequence):
    frames = drifting_sequence.frames[:5].astype(np.float64) / 255.0
    frames[3, 10, 10] = np.nan
    with pytest.raises(InvalidImageError, match="NaN"):
        list(detect_frames(frames, DetectorSpec(), workers=2))


@pytest.mark.parametrize("workers", [0, -2, 1.5, True, "2"])
def test_workers_out_of_range_are_refused_before_a_frame_is_read(workers):
    def never():
        raise AssertionError("a frame was read")
        yield  # pragma: no cover

    with pytest.raises(ConfigError, match="workers"):
        detect_frames(never(), workers=workers)
    with pytest.raises(ConfigError, match="workers"):
        wbt.batch(np.zeros((2, 32, 32)), detector=DetectorSpec(), workers=workers)


def test_every_core_is_one_worker_a_core():
    frames = np.zeros((3, 32, 32))
    assert [len(t) for t in detect_frames(frames, workers=-1)] == [0, 0, 0]


def test_the_experiments_option_names_its_key(drifting_sequence):
    assert experiment_workers(OmegaConf.create({})) == 1
    assert experiment_workers(OmegaConf.create({"workers": -1})) == -1
    with pytest.raises(ConfigError, match=r"experiment\.workers"):
        experiment_workers(OmegaConf.create({"workers": 0}))
    frames = drifting_sequence.frames[:4]
    one, _ = detect_all(frames, DetectorSpec())
    two, _ = detect_all(frames, DetectorSpec(), workers=2)
    pd.testing.assert_frame_equal(one, two, check_exact=True)


def test_detect_frames_on_processes_gives_each_frame_s_own_table_in_order(drifting_sequence):
    frames = drifting_sequence.frames[:6]
    one = [detect(f) for f in frames]
    on_processes = list(detect_frames(frames, workers=2, pool="processes"))
    assert len(on_processes) == len(one) and sum(len(t) for t in one) > 100
    for a, b in zip(one, on_processes, strict=True):
        pd.testing.assert_frame_equal(a, b, check_exact=True)


def test_a_bad_frame_on_a_worker_process_is_refused_with_its_error(drifting_sequence):
    frames = drifting_sequence.frames[:5].astype(np.float64) / 255.0
    frames[3, 10, 10] = np.nan
    with pytest.raises(InvalidImageError, match="NaN"):
        list(detect_frames(frames, DetectorSpec(), workers=2, pool="processes"))


def test_an_unknown_pool_is_refused_before_a_frame_is_read():
    def never():
        raise AssertionError("a frame was read")
        yield  # pragma: no cover

    with pytest.raises(ConfigError, match="pool"):
        detect_frames(never(), workers=2, pool="gpu")
    with pytest.raises(ConfigError, match="pool"):
        wbt.track(np.zeros((2, 32, 32)), detector=DetectorSpec(), tracker=TrackerSpec(), pool="gpu")
    assert experiment_pool(OmegaConf.create({})) == "threads"
    with pytest.raises(ConfigError, match=r"experiment\.pool"):
        experiment_pool(OmegaConf.create({"pool": "gpu"}))


@pytest.mark.parametrize("kind", ["enhanced_pcss", "nearest"])
def test_a_given_tracker_links_each_frame_as_detected_with_the_tracks_of_one_table(drifting_sequence, kind):
    frames = drifting_sequence.frames[:8]
    tracker = TrackerSpec(kind=kind)
    features = wbt.batch(frames, detector=DetectorSpec())
    tracks, stats = run_tracker(features, tracker, frames=frames)
    for workers, pool in [(1, "threads"), (2, "threads"), (2, "processes")]:
        streamed = wbt.track(frames, detector=DetectorSpec(), tracker=tracker, workers=workers, pool=pool)
        assert streamed[["frame", "particle", "x_px", "y_px"]].to_numpy().tolist() == (
            tracks[["frame", "particle", "x", "y"]].to_numpy().tolist()
        )
        assert streamed.attrs["link_stats"] == stats
        assert streamed["r_px"].notna().all()
    assert tracks["particle"].nunique() >= 20


def test_linking_as_detected_is_for_the_frame_to_frame_trackers():
    with pytest.raises(ConfigError, match="lap"):
        link_as_detected(iter([]), TrackerSpec(kind="lap"), None)
    with pytest.raises(ConfigError, match="frames"):
        link_as_detected(iter([]), TrackerSpec(kind="enhanced_pcss"), None)


def test_a_given_tracker_with_a_search_range_or_memory_beside_it_is_refused():
    frames = np.zeros((2, 32, 32))
    for options in ({"memory": 3}, {"search_range_px": 5.0}):
        with pytest.raises(ConfigError, match="not both"):
            wbt.track(frames, detector=DetectorSpec(), tracker=TrackerSpec(kind="nearest"), **options)
