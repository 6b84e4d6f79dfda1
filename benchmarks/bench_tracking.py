"""Benchmark: the tracking pipeline per 640 x 480 frame, against trackpy's locate + link.

``run(quick)`` (``make bench``, through ``benchmarks/run.py``) returns one entry of
``bench.json`` per sequence, ``tracking pipeline, N beads (per frame)`` for N = 40 and
150 beads per field (:func:`workbench.synth.tracking_sequence.synth_sequence`, the paper's
noise, 26 dB; drift 0.6 mm/s; seeds fixed):

* ``median_s``: seconds per frame of the whole pipeline on one core, detection (refined
  Hough, the default :class:`~workbench.tracking.detect.DetectorSpec`) of every frame in
  one thread with OpenCV's threads off (``cv2.setNumThreads(1)``) plus enhanced PCSS
  linking (the default :class:`~workbench.tracking.linking.TrackerSpec`), the median over
  repeats of the time for the sequence divided by its frames;
* ``reference_median_s``: the same for trackpy on the same frames, ``trackpy.batch``
  (locate) then ``trackpy.link`` with its drift predictor (:data:`TRACKPY`; the settings
  with the best alpha found on these frames, see ``note``); ``ratio`` = trackpy / ours;
* ``extra``: ``fps`` (ours, one core), ``fps_2_workers`` (the same pipeline with
  :data:`TARGET_WORKERS` threads detecting frames, ``workers=2`` of
  :func:`workbench.tracking.detect.detect_frames`, OpenCV's threads as they are,
  ``opencv_threads``; the tracks checked equal to one core's), ``fps_long_1``,
  ``fps_long_2_threads`` and ``fps_long_2_processes`` (one whole call each over a
  recording of ``long_frames`` = :data:`LONG_FRAMES` frames: one core, then 2 threads or
  2 worker processes detecting while the calling thread links each frame as it comes,
  the pool's start-up included), ``fps_2_cores`` (the faster of ``fps_2_workers`` and
  ``fps_long_2_processes``), ``detect_ms`` and
  ``link_ms`` (the two stages timed on their own on one core, ms per frame: detection of
  every frame, then linking those detections),
  ``laptrack_link_ms`` and ``alpha_laptrack`` (laptrack, :data:`LAPTRACK`, linking the same
  detections; None without laptrack),
  ``alpha_ours`` and ``alpha_reference`` (Chenouard alpha against the sequence's truth,
  :func:`workbench.tracking.scores.score_tracks`), the frames, the measured SNR; ``met``
  is ``fps_2_cores >= 100`` and faster than trackpy (one process) at an alpha at least
  trackpy's.

Every entry that times trackpy runs it as a user who cares about speed does: with numba's
engine (``trackpy.batch(..., engine="numba")``, ``trackpy.link(..., link_strategy="numba")``;
the ``peers`` extra installs numba, and ``make bench`` installs that extra), after a warm-up
call on its first 3 frames that compiles it: numba's compile time is left out of the timings
and given apart as ``compile_s`` (:func:`trackpy_compile_s`). ``reference`` names the peer
with its engine (:func:`trackpy_reference`, e.g. ``trackpy 0.7 batch+link, numba engine``);
without numba it says ``pure-Python engine (numba not installed)``. Each such entry has the
1-minute load average at its start, ``loadavg_1min``.

``tracking end to end: wb.tracking.track on a walkthrough-like recording`` (:func:`end_to_end_entry`):
480 frames of the dense case below, 8-bit, tracked by :func:`workbench.tracking.track` with its
defaults against trackpy's walkthrough pipeline (:data:`TRACKPY_WALKTHROUGH`: ``batch`` with
diameter 11, ``link`` within 5 px with memory 3) on the same frames; ``median_s`` and
``reference_median_s`` are seconds for the whole recording, ``fps`` and ``fps_reference``
frames per second; ``met`` is ``ratio >= 2`` at an alpha at least trackpy's.

``tracking dense, 600 dark 1 um spots on 640 x 424 (per frame)`` (:func:`dense_entry`): the
dense small-particle case of trackpy's walkthrough, synthetic (:data:`DENSE_SPEC`: 600 dark
1 um colloids per field, 0.3509 um/px, 24 fps, Brownian by Stokes-Einstein, 2 um out of focus,
the paper's noise; seeded), tracked by the workbench's defaults as ``experiment=track`` runs them
(:func:`workbench_default_pipeline`: ``detector=auto``, then the linker chosen from the measured
displacements) against ``trackpy.batch`` + ``trackpy.link`` (:data:`TRACKPY_DENSE`) on the same
frames; ``met`` is faster than trackpy. Every tracking entry carries ``alpha_*``, ``tracks_*``
(tracks), ``long_tracks_*`` (of at least 25 frames) and ``per_frame_*`` (positions per frame)
for ``ours``, ``reference`` and the ``true`` sequence.

``bright-field bead R px beside a D`` (:func:`bright_field_entries`): one still bright-field
bead of radius R = 15, 20, 35 and 60 px with a distractor D touching it (an irregular moving
body, debris on its rim, a second bead out of focus;
:func:`workbench.synth.bright_field.bead_with_distractor`, sub-pixel truth, seeded). ``median_s``
is ``detector=auto``'s seconds per frame (its choice made once, then every frame detected);
``extra`` has each detector's ``rmse_px_*`` (centre against the truth, of the detection nearest
to it; NaN when a frame has none), ``false_per_frame_*`` (the other detections: the
distractor taken for a bead) and ``radius_px_*`` (median), for ``auto``, the refined Hough
transform given the right radius range (``hough_edges``, ``hough_centroid``), Canny contours
(``edges``), and the two circle-fit peers given the true radius and a start near the true centre:
``ransac`` (scikit-image ``CircleModel`` by ``ransac`` on Canny edges of a window of 2 R,
:func:`workbench.tracking.circle_fit.ransac_circle`) and ``trackpy_ring``
(``locate_brightfield_ring``), started 0.72 px off the truth (:data:`PEER_START_OFFSET_PX`:
trackpy returns its start where its fit fails); ``met`` is auto's RMSE at or below ransac's, its radius within
15% and no false bead.

``large frame: one 4096 x 4096 frame tracked ...`` (:func:`large_frame_entry`): one synthetic
frame of the paper's beads at 1024^2, 2048^2 and 4096^2 px, each tracked by
``wb.tracking.track`` with its defaults in a fresh interpreter; the peak memory above the
process's before the call (``VmHWM`` reset by ``clear_refs``) and the seconds per megapixel at
each size; ``met`` is the 4096^2 frame's peak at most 10 times the frame as float64 (1.34 GB)
and a time growing as the pixels to a power of at most 1.1.

``stream N frames: tracking_compare ...`` (N = 500 and 2000; :func:`stream_entries`): the
whole experiment on a recorded TIFF of N frames, streamed; ``peak_rss_mb`` should not grow
with N.

It also writes the detail table ``results/bench/bench_tracking.csv``: per sequence, the
ms per frame of every detector, of the stages of the default detector, of every
tracker's linking (on the same refined Hough detections; trackpy's on its own) and of
trackpy's locate. ``python benchmarks/bench_tracking.py [--quick]`` prints that table.
Timings are of this machine; nothing is asserted.
"""

from __future__ import annotations

import argparse
import gc
import importlib.metadata
import importlib.util
import sys
import time
import warnings
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import replace
from pathlib import Path
from typing import Any

import cv2
import numpy as np
import pandas as pd

from workbench.synth import Camera, NoiseSpec, Optics
from workbench.synth.bright_field import BrightFieldBeadSpec, bead_with_distractor
from workbench.synth.scene import BeadAppearance
from workbench.synth.tracking_sequence import SequenceSpec, synth_sequence
from workbench.tracking.centroid import refine_on_frame
from workbench.tracking.circle_fit import ransac_circle, trackpy_ring
from workbench.tracking.columns import with_plain_names
from workbench.tracking.contours import edge_beads
from workbench.tracking.detect import DetectorSpec, bead_template, detect, detect_frames, joined_by_frame
from workbench.tracking.hough import hough_circles
from workbench.tracking.linking import TrackerSpec, run_tracker
from workbench.tracking.motion import TrackSpec, choose_linker, measure_displacements
from workbench.tracking.pcss import PatternSpec
from workbench.tracking.pixels import detector_frame, smoothed_uint8
from workbench.tracking.scores import score_tracks
from workbench.tracking.spots import resolve

sys.path.insert(0, str(Path(__file__).resolve().parent))
from harness import Entry, Timing, entry, peak_rss_mb, reset_peak_rss, time_call, time_streams

ROOT = Path(__file__).resolve().parents[1]
DENSITIES = (40, 150)
TARGET_FPS = 100.0
#: Threads detecting frames for the target (the machine's 2 cores): ``fps_2_workers``.
TARGET_WORKERS = 2
TARGET = "fps_2_cores >= 100 and faster than trackpy at >= alpha"
#: The longer recording the two pools are compared on (frames): a pool of processes starts once a call.
LONG_FRAMES = 400
#: trackpy's settings, the best alpha found on these frames: features of 15 px (beads are 12-20 px;
#: 11-17 tried), minmass 700 (noise maxima reach a mass of about 520, beads start near 880),
#: linked within 35 px (25-50 tried; memory 1-2 does not help) with its drift predictor (24 px of
#: drift per frame: without it alpha falls to about 0.83 at 40 beads and 0.30 at 150).
TRACKPY = {
    "diameter": 15, "minmass": 700.0, "search_range_px": 35.0, "predictor": "drift", "adaptive_stop_px": 2.0
}  # fmt: skip
#: The dense small-particle case (trackpy's walkthrough sample, synthetic): 600 dark 1 um colloids
#: per 640 x 424 field at 0.3509 um/px and 24 fps, diffusing (Stokes-Einstein, water at 25 C),
#: 2 um out of focus (0.5 um spread), the paper's noise.
DENSE_SPEC = SequenceSpec(
    n_beads=600, diameter_um=(1.0, 1.0), drift_mm_s=0.0, jitter_px=0.0, dt_s=0.04171, brownian=True,
    min_gap_um=0.5, defocus_sd_um=0.5, focus_um=2.5, appearance=BeadAppearance(-0.8, 0.22, -0.8, -0.8),
)  # fmt: skip
DENSE_OPTICS = Optics(na=0.4, pixel_um_x=0.3509, pixel_um_y=0.3509)
DENSE_CAMERA = Camera(640, 424)
#: trackpy on the dense case: dark features (invert) of 7 px, minmass 100 (7-11 px and minmass
#: 0-100 tried: 7 px has the best alpha, minmass 100 leaves about 500 features per frame where
#: lower ones add noise maxima), linked within 5 px with memory 3 (the walkthrough's settings).
TRACKPY_DENSE = {"diameter": 7, "minmass": 100.0, "search_range_px": 5.0, "memory": 3}
#: The end-to-end case: trackpy's walkthrough pipeline on a walkthrough-like recording of the dense
#: case (:data:`DENSE_SPEC`, 480 frames): ``trackpy.batch`` with diameter 11, then ``trackpy.link``
#: within 5 px with memory 3 (the walkthrough's calls); minmass 100 leaves about 650 features a frame
#: for the 600 spots (150 leaves about 460, 300 about 390, at the same alpha).
TRACKPY_WALKTHROUGH = {"diameter": 11, "minmass": 100.0, "search_range_px": 5.0, "memory": 3}
WALKTHROUGH_FRAMES = 480
#: The workbench end to end against trackpy's batch + link: at least this many times faster.
END_TO_END_RATIO = 2.0
#: The end-to-end entry's alphas: the mean over windows of this many frames (:func:`windowed_alpha`).
ALPHA_WINDOW = 20
PIPELINE_DETECTOR = DetectorSpec()
#: laptrack, the other peer, linking the pipeline's detections: within trackpy's 35 px (it has no
#: motion predictor; the drift is 24 px a frame), no gap closing.
LAPTRACK = TrackerSpec(kind="laptrack", search_radius_px=35.0)
PIPELINE_TRACKER = TrackerSpec()
TRACKERS = {
    "nearest": TrackerSpec(kind="nearest", search_radius_px=30.0),
    "pcss": TrackerSpec(kind="pcss"),
    "enhanced_pcss": TrackerSpec(kind="enhanced_pcss"),
    "pcss_knn": TrackerSpec(
        kind="enhanced_pcss", predict="track", pattern=PatternSpec(neighbours="knn", k=8)
    ),
    "trackpy": TrackerSpec(kind="trackpy", search_radius_px=30.0),
    "trackpy_drift": TrackerSpec(kind="trackpy", search_radius_px=30.0, trackpy_predictor="drift"),
}
DETECTORS = {
    "hough_raw": DetectorSpec(refine="none"),
    "hough_centroid": DetectorSpec(refine="centroid"),
    "hough_edges": DetectorSpec(refine="edges"),
    "edges": DetectorSpec(kind="edges", refine="none"),
    "zncc": DetectorSpec(kind="zncc"),
}


def _sequence(n_beads: int, n_frames: int):
    """Return the benchmark's sequence: 640 x 480, ``n_beads`` per field, the paper's noise (26 dB)."""
    return synth_sequence(
        SequenceSpec(n_frames=n_frames, n_beads=n_beads),
        rng=np.random.default_rng([0, n_beads]),
        noise=NoiseSpec(),
        noise_rng=np.random.default_rng([1, n_beads]),
    )


def _dense_sequence(n_frames: int):
    """Return the dense small-particle case (:data:`DENSE_SPEC`), seeded."""
    return synth_sequence(
        replace(DENSE_SPEC, n_frames=n_frames),
        rng=np.random.default_rng([0, 600, 1]),
        noise=NoiseSpec(),
        noise_rng=np.random.default_rng([1, 600, 1]),
        optics=DENSE_OPTICS,
        camera=DENSE_CAMERA,
    )


#: The public name of the dense case, for the other benchmarks.
dense_sequence = _dense_sequence


def workbench_default_pipeline(frames: np.ndarray) -> tuple[pd.DataFrame, str]:
    """``experiment=track``'s choices without the CLI: ``detector=auto``, then the linker of the motion."""
    spec, _ = resolve(DetectorSpec(kind="auto"), frames)
    features = detect_all(frames, spec)[["frame", "x", "y", "r"]]
    tracker, _ = choose_linker(measure_displacements(features), TrackSpec())
    tracks, _ = run_tracker(features, tracker, frames=frames, n_frames=len(frames))
    return tracks, f"{spec.kind} ({spec.polarity}, radius {spec.radius_px[1]:g} px) + {tracker.kind} " + (
        f"(search {tracker.search_radius_px:g} px, memory {tracker.gap_memory_frames})"
    )


def trackpy_dense(
    frames: np.ndarray, settings: dict[str, Any] = TRACKPY_DENSE, processes: int | str = 1
) -> pd.DataFrame:
    """Trackpy's locate (dark features, ``settings``) of every frame, then ``trackpy.link``.

    Both with the engine of :func:`trackpy_engine` (numba's when numba is installed);
    ``batch`` on ``processes`` processes (trackpy's own default is ``"auto"``, one per core).
    """
    import trackpy

    engine = trackpy_engine()
    trackpy.quiet()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # trackpy 0.7 on pandas 3 (deprecations in trackpy's code)
        found = trackpy.batch(
            frames,
            settings["diameter"],
            minmass=settings["minmass"],
            invert=True,
            processes=processes,
            engine=engine["engine"],
        )
        found["frame"] = found["frame"].astype(np.int64) + 1
        return trackpy.link(
            found,
            settings["search_range_px"],
            memory=settings["memory"],
            link_strategy=engine["link_strategy"],
        )


def _have_numba() -> bool:
    """Whether numba is installed (found without importing it: trackpy imports it when it runs)."""
    return importlib.util.find_spec("numba") is not None


def trackpy_engine() -> dict[str, str]:
    """Return trackpy's ``batch`` engine and ``link`` strategy as a user who cares about speed runs them.

    numba's (``engine="numba"``, ``link_strategy="numba"``) when numba is installed (the
    ``peers`` extra), else trackpy's pure-Python ones (``"python"``, ``"recursive"``),
    which :func:`trackpy_reference` then names.
    """
    if _have_numba():
        return {"engine": "numba", "link_strategy": "numba"}
    return {"engine": "python", "link_strategy": "recursive"}


def trackpy_reference(stages: str) -> str:
    """Return the ``reference`` of an entry that times trackpy: its version, ``stages`` and its engine.

    Examples
    --------
    >>> trackpy_reference("batch+link")  # doctest: +SKIP
    'trackpy 0.7 batch+link, numba engine'
    """
    version = ".".join(importlib.metadata.version("trackpy").split(".")[:2])
    engine = "numba engine" if _have_numba() else "pure-Python engine (numba not installed)"
    return f"trackpy {version} {stages}, {engine}"


#: numba's compile time of trackpy's engine, the first time in this process, by frame dtype (s).
_COMPILE_S: dict[str, float] = {}


def trackpy_compile_s(warm: Callable[[], object], dtype: np.dtype) -> float | None:
    """Call ``warm`` (trackpy on a few frames) twice; return numba's compile time, None without numba.

    The compile time is the first call's time less the second's, the first time frames of
    ``dtype`` meet trackpy's numba engine in this process (numba compiles once per process
    and argument types); later entries report that same figure. The timings that follow
    exclude it.
    """
    if not _have_numba():
        warm()
        return None
    key = str(np.dtype(dtype))
    first = time_call(warm, warmup=0, repeats=1).median_s
    second = time_call(warm, warmup=0, repeats=1).median_s
    _COMPILE_S.setdefault(key, max(first - second, 0.0))
    return round(_COMPILE_S[key], 3)


def _loadavg() -> float | None:
    """Return the 1-minute load average (``/proc/loadavg``), None where there is none."""
    try:
        return float(Path("/proc/loadavg").read_text().split()[0])
    except (OSError, ValueError, IndexError):
        return None


#: The public name of the load average, for the other benchmarks.
loadavg = _loadavg


def windowed_alpha(truth: pd.DataFrame, tracks: pd.DataFrame, window: int) -> float:
    """Return the mean Chenouard alpha over consecutive windows of ``window`` frames, each scored alone.

    For recordings whose whole-recording score does not fit in memory: the scorer pairs
    every true track with every estimated one over every frame (657 true tracks, 48,000
    of trackpy's and 480 frames would take 227 GiB). Frames are numbered from 1.
    """
    alphas = []
    for start in range(1, int(truth["frame"].max()) + 1, window):
        t = truth[(truth["frame"] >= start) & (truth["frame"] < start + window)]
        e = tracks[(tracks["frame"] >= start) & (tracks["frame"] < start + window)]
        alphas.append(score_tracks(t, e).alpha)
    return float(np.mean(alphas))


def _counts(
    truth: pd.DataFrame, tracks: pd.DataFrame, suffix: str, alpha_window: int | None = None
) -> dict[str, Any]:
    """Alpha against the truth, tracks, tracks of >= 25 frames, features per frame, for ``suffix``.

    With ``alpha_window``, alpha is :func:`windowed_alpha`'s over windows of that many frames.
    """
    lengths = tracks.groupby("particle").size()
    alpha = (
        score_tracks(truth, tracks).alpha
        if alpha_window is None
        else windowed_alpha(truth, tracks, alpha_window)
    )
    return {
        f"alpha_{suffix}": round(alpha, 4),
        f"tracks_{suffix}": len(lengths),
        f"long_tracks_{suffix}": int((lengths >= 25).sum()),
        f"per_frame_{suffix}": round(len(tracks) / max(tracks["frame"].nunique(), 1), 1),
    }


def dense_entry(quick: bool) -> Entry:
    """``tracking dense, 600 spots``: the workbench's defaults against trackpy's locate + link."""
    n_frames, repeats, ref_repeats, warmup = (5, 1, 1, 0) if quick else (40, 5, 2, 1)
    seq = _dense_sequence(n_frames)
    frames, n = seq.frames, seq.n_frames
    ours, (tracks, chosen) = _time_kept(lambda: workbench_default_pipeline(frames), n, repeats, 1)
    true_len = seq.truth.groupby("particle").size()
    extra: dict[str, Any] = {
        "fps": round(1.0 / ours.median_s, 1),
        **_counts(seq.truth, tracks, "ours"),
        "tracks_true": len(true_len),
        "long_tracks_true": int((true_len >= 25).sum()),
        "per_frame_true": round(len(seq.truth) / n, 1),
        "frames": n,
        "snr_db": round(float(np.mean(seq.snr_db_frames)), 2),
    }
    name = "tracking dense, 600 dark 1 um spots on 640 x 424 (per frame)"
    note = f"workbench defaults (detector=auto, experiment=track's linker): {chosen}"
    if not _have_trackpy():
        return entry(name, ours, target="faster than trackpy", note=f"{note}; trackpy not installed", **extra)
    extra["compile_s"] = trackpy_compile_s(lambda: trackpy_dense(frames[:3]), frames.dtype)
    extra["loadavg_1min"] = _loadavg()
    ref, ref_tracks = _time_kept(lambda: trackpy_dense(frames), n, ref_repeats, warmup)
    extra.update(_counts(seq.truth, ref_tracks, "reference"))
    note += f"; {_trackpy_dense_line(TRACKPY_DENSE)}"
    reference = trackpy_reference("batch+link")
    e = entry(name, ours, reference, ref, target="faster than trackpy", note=note, **extra)
    e.met = bool(e.ratio is not None and e.ratio > 1.0)
    return e


def end_to_end_entry(quick: bool) -> Entry:
    """``wb.tracking.track`` on a walkthrough-like recording against trackpy's ``batch`` + ``link``.

    The recording is :data:`WALKTHROUGH_FRAMES` frames of the dense case (10 when quick),
    8-bit as a camera writes them; ours is :func:`workbench.tracking.track` with its
    defaults (detector and linker chosen from the recording, as ``experiment=track``
    chooses them), the reference :func:`trackpy_dense` with :data:`TRACKPY_WALKTHROUGH`.
    Each is warmed up on the first frames (imports, OpenCV's set-up; numba's compile,
    reported as ``compile_s``), then timed on the whole recording (``median_s`` is the
    seconds for the recording, the median of 3 runs); the alphas are :func:`windowed_alpha`'s
    over windows of :data:`ALPHA_WINDOW` frames; ``choose_s`` (``detector=auto``'s choice, s)
    and ``detect_ms_per_frame`` (detection with that choice) are two of its stages on their own.
    ``median_s`` and ``reference_median_s`` are each on one core (``workers=1``, trackpy's
    ``processes=1``); on two cores, ``fps_2_workers`` is ours with ``workers=2`` (frames detected
    on two threads) and ``fps_reference_2_processes`` trackpy's ``batch`` with ``processes=2``
    (its default ``"auto"`` on a 2-core machine), one run each, and ``ratio_2_cores`` theirs.
    ``met``: ``ratio`` at least :data:`END_TO_END_RATIO` at an alpha at least trackpy's.
    """
    import workbench as wb

    n_frames, repeats = (10, 1) if quick else (WALKTHROUGH_FRAMES, 3)
    seq = _dense_sequence(n_frames)
    frames, n = seq.frames, seq.n_frames
    name = "tracking end to end: wb.tracking.track on a walkthrough-like recording (whole recording)"
    target = f"ratio >= {END_TO_END_RATIO:g} at alpha >= trackpy's"
    true_len = seq.truth.groupby("particle").size()
    extra: dict[str, Any] = {
        "frames": n,
        "frame_shape": list(frames.shape[1:]),
        "alpha_window_frames": ALPHA_WINDOW,
        "tracks_true": len(true_len),
        "long_tracks_true": int((true_len >= 25).sum()),
        "per_frame_true": round(len(seq.truth) / n, 1),
        "loadavg_1min": _loadavg(),
    }
    wb.tracking.track(frames[:5])  # warm-up: imports, caches, OpenCV's first calls
    ours, tracks = _time_kept(lambda: wb.tracking.track(frames), 1, repeats, 0)
    extra["fps"] = round(n / ours.median_s, 1)
    # two of its stages on their own: the detector's choice (once a recording), then detection
    choose_t, (spec, _) = _time_kept(lambda: resolve(DetectorSpec(kind="auto"), frames), 1, repeats, 0)
    detect_t, _ = _time_kept(lambda: detect_all(frames, spec), n, repeats, 0)
    extra["choose_s"] = round(choose_t.median_s, 3)
    extra["detect_ms_per_frame"] = round(1e3 * detect_t.median_s, 2)
    extra.update(_counts(seq.truth, tracks, "ours", ALPHA_WINDOW))
    detector, linker = tracks.attrs["detector"], tracks.attrs["linker"]
    note = (
        f"wb.tracking.track(frames) defaults: {detector['kind']} ({detector['polarity']}) + "
        f"{linker['kind']} (search {linker['search_range_px']:g} px, memory {linker['memory']})"
    )
    if not _have_trackpy():
        return entry(name, ours, target=target, note=f"{note}; trackpy not installed", **extra)
    extra["compile_s"] = trackpy_compile_s(
        lambda: trackpy_dense(frames[:3], TRACKPY_WALKTHROUGH), frames.dtype
    )
    ref, ref_tracks = _time_kept(lambda: trackpy_dense(frames, TRACKPY_WALKTHROUGH), 1, repeats, 0)
    extra["fps_reference"] = round(n / ref.median_s, 1)
    extra.update(_counts(seq.truth, ref_tracks, "reference", ALPHA_WINDOW))
    two, two_tracks = _time_kept(lambda: wb.tracking.track(frames, workers=2), 1, 1, 0)
    if not two_tracks.equals(tracks):
        raise AssertionError("wb.tracking.track(workers=2) gave other tracks than workers=1")
    ref_two = time_call(lambda: trackpy_dense(frames, TRACKPY_WALKTHROUGH, processes=2), warmup=0, repeats=1)
    extra["fps_2_workers"] = round(n / two.median_s, 1)
    extra["fps_reference_2_processes"] = round(n / ref_two.median_s, 1)
    extra["ratio_2_cores"] = round(ref_two.median_s / two.median_s, 3)
    extra["loadavg_1min_end"] = _loadavg()
    note += f"; {_trackpy_dense_line(TRACKPY_WALKTHROUGH)}"
    e = entry(name, ours, trackpy_reference("batch+link"), ref, target=target, note=note, **extra)
    e.met = bool(
        e.ratio is not None
        and e.ratio >= END_TO_END_RATIO
        and extra["alpha_ours"] >= extra["alpha_reference"]
    )
    return e


def _trackpy_dense_line(settings: dict[str, Any]) -> str:
    """Return the calls :func:`trackpy_dense` makes with ``settings``, for an entry's ``note``."""
    engine = trackpy_engine()
    return (
        f"trackpy.batch(diameter={settings['diameter']}, minmass={settings['minmass']:g}, invert=True, "
        f"processes=1, engine={engine['engine']!r}) then trackpy.link({settings['search_range_px']:g} px, "
        f"memory={settings['memory']}, link_strategy={engine['link_strategy']!r}); numba's compile "
        "time (compile_s) excluded"
    )


def detect_all(
    frames: np.ndarray, spec: DetectorSpec = PIPELINE_DETECTOR, template=None, workers: int = 1
) -> pd.DataFrame:
    """Return the detections of every frame, ``frame`` numbered from 1; ``workers`` threads detect frames."""
    return joined_by_frame(detect_frames(frames, spec, template=template, workers=workers))


def pipeline(frames: np.ndarray, workers: int = 1, pool: str = "threads") -> pd.DataFrame:
    """Return the benchmarked pipeline's tracks ``frame, particle, x, y``: refined Hough, then enhanced PCSS.

    :func:`workbench.tracking.track` with the detector and the linker given
    (:data:`PIPELINE_DETECTOR`, :data:`PIPELINE_TRACKER`): ``workers`` threads or processes
    (``pool``) detect the frames while this thread links each one as it is detected.
    """
    import workbench as wb

    tracks = wb.tracking.track(
        frames, detector=PIPELINE_DETECTOR, tracker=PIPELINE_TRACKER, workers=workers, pool=pool
    )
    return with_plain_names(tracks)[["frame", "particle", "x", "y"]]


@contextmanager
def opencv_threads(n: int | None) -> Iterator[int]:
    """Run the block with OpenCV's thread count set to ``n`` (None: as it is); yield the count in force."""
    before = cv2.getNumThreads()
    if n is not None:
        cv2.setNumThreads(n)
    try:
        yield cv2.getNumThreads()
    finally:
        cv2.setNumThreads(before)


def trackpy_pipeline(frames: np.ndarray) -> pd.DataFrame:
    """Trackpy on the same frames: ``trackpy.batch`` (locate) with :data:`TRACKPY`, then its linking.

    ``trackpy.predict.DriftPredict().link_df`` within :data:`TRACKPY`'s search range, with
    the link strategy of :func:`trackpy_engine`, and trackpy's adaptive search (the range
    shrinks by 0.9 down to :data:`TRACKPY`'s ``adaptive_stop_px`` where a subnetwork is too
    large to solve, as the workbench's ``trackpy`` linker runs it; at 150 beads, 35 px makes
    subnetworks of about 100 points).
    """
    import trackpy

    found = trackpy_locate(frames)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # trackpy 0.7 on pandas 3 (deprecations in trackpy's code)
        linked = trackpy.predict.DriftPredict().link_df(
            found,
            TRACKPY["search_range_px"],
            link_strategy=trackpy_engine()["link_strategy"],
            adaptive_stop=TRACKPY["adaptive_stop_px"],
            adaptive_step=0.9,
        )
    return linked[["frame", "particle", "x", "y"]].reset_index(drop=True)


def trackpy_locate(frames: np.ndarray) -> pd.DataFrame:
    """``trackpy.batch`` of every frame with :data:`TRACKPY`, ``frame`` numbered from 1."""
    import trackpy

    trackpy.quiet()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # trackpy 0.7 on pandas 3 (deprecations in trackpy's code)
        found = trackpy.batch(
            frames,
            TRACKPY["diameter"],
            minmass=TRACKPY["minmass"],
            processes=1,
            engine=trackpy_engine()["engine"],
        )
    found = found.copy()
    found["frame"] = found["frame"].astype(np.int64) + 1
    return found[["frame", "x", "y"]].reset_index(drop=True)


def _have_laptrack() -> bool:
    try:
        import laptrack  # noqa: F401
    except ImportError:
        return False
    return True


def _have_trackpy() -> bool:
    try:
        import trackpy  # noqa: F401
    except ImportError:
        return False
    return True


def _per_frame(timing: Timing, n_frames: int) -> Timing:
    return Timing(timing.median_s / n_frames, timing.peak_rss_mb, [s / n_frames for s in timing.samples_s])


#: The public name of the per-frame timing, for the other benchmarks.
per_frame = _per_frame


def _time(fn: Callable[[], object], n_frames: int, repeats: int, warmup: int = 1) -> Timing:
    return _per_frame(time_call(fn, warmup=warmup, repeats=repeats), n_frames)


def _time_kept(fn: Callable[[], Any], n_frames: int, repeats: int, warmup: int) -> tuple[Timing, Any]:
    """:func:`_time`, and the result of the last call (the tracks to score)."""
    out: list[Any] = []
    timing = _time(lambda: out.append(fn()), n_frames, repeats, warmup)
    return timing, out[-1]


def _row(n_beads: int, stage: str, name: str, timing: Timing, **extra: Any) -> dict[str, Any]:
    return {
        "beads_per_field": n_beads,
        "stage": stage,
        "name": name,
        "ms_per_frame": 1e3 * timing.median_s,
        **extra,
    }


def _detection_stages(frames: np.ndarray, n_beads: int, repeats: int, warmup: int) -> list[dict[str, Any]]:
    """Return the default detector's stages, each over every frame (the public functions of its modules)."""
    spec = PIPELINE_DETECTOR
    raw = [detector_frame(f) for f in frames]
    g8 = [smoothed_uint8(f, spec.blur_sigma_px) for f in raw]
    circles = [hough_circles(g, spec) for g in g8]
    edges = [edge_beads(g, spec)[0] for g in g8]
    rest = []  # the Hough beads with no closed edge contour: refined by the contrast centroid
    for c, e in zip(circles, edges, strict=True):
        d = np.hypot(c[:, None, 0] - e[None, :, 0], c[:, None, 1] - e[None, :, 1]) if len(e) else None
        near = d.min(axis=1) <= spec.snap_edges_px + 0.75 if d is not None else np.zeros(len(c), bool)
        rest.append((c[~near, :2], c[~near, 2], e))
    n = len(frames)
    stages = {
        "blur_to_uint8": lambda: [smoothed_uint8(f, spec.blur_sigma_px) for f in raw],
        "hough_circles": lambda: [hough_circles(g, spec) for g in g8],
        "canny_contours": lambda: [edge_beads(g, spec) for g in g8],
        "refine_centroid": lambda: [
            refine_on_frame(f, xy, r, iterations=spec.refine_iterations, others=e)
            for f, (xy, r, e) in zip(raw, rest, strict=True)
        ],
    }
    n_rest = float(np.mean([len(xy) for xy, _, _ in rest]))
    rows = [_row(n_beads, "detect_stage", k, _time(fn, n, repeats, warmup)) for k, fn in stages.items()]
    rows[-1]["beads_refined"] = n_rest
    return rows


def _details(seq, n_beads: int, repeats: int, warmup: int, quick: bool) -> list[dict[str, Any]]:
    """Time every detector (quick: not zncc), the default detector's stages and every linker (ms/frame)."""
    frames, n = seq.frames, seq.n_frames
    template = None if quick else bead_template(frames)  # learnt once per sequence, not timed
    rows = []
    for name, spec in DETECTORS.items():
        if spec.kind == "zncc" and template is None:
            continue
        timing = _time(lambda spec=spec: detect_all(frames, spec, template), n, repeats, warmup)
        rows.append(_row(n_beads, "detect", name, timing))
    rows += _detection_stages(frames, n_beads, repeats, warmup)
    det = detect_all(frames)
    det_s = rows[[r["name"] for r in rows].index("hough_edges")]["ms_per_frame"]
    for name, spec in TRACKERS.items():
        if spec.kind == "trackpy" and not _have_trackpy():
            continue
        timing, (tracks, _) = _time_kept(
            lambda spec=spec: run_tracker(det, spec, frames=frames), n, repeats, warmup
        )
        alpha = score_tracks(seq.truth, tracks).alpha
        rows.append(_row(n_beads, "link", name, timing, alpha=alpha))
        rows.append(
            {
                "beads_per_field": n_beads,
                "stage": "total",
                "name": name,
                "ms_per_frame": det_s + 1e3 * timing.median_s,
                "alpha": alpha,
            }
        )
    if _have_laptrack():
        timing, (tracks, _) = _time_kept(lambda: run_tracker(det, LAPTRACK), n, repeats, warmup)
        alpha = score_tracks(seq.truth, tracks).alpha
        rows.append(_row(n_beads, "link", "laptrack", timing, alpha=alpha))
    if _have_trackpy() and not quick:
        rows.append(_row(n_beads, "detect", "trackpy_locate", _time(lambda: trackpy_locate(frames), n, 1, 0)))
    return rows


def _entry(seq, n_beads: int, repeats: int, ref_repeats: int, warmup: int, long_frames: int) -> Entry:
    frames, n = seq.frames, seq.n_frames
    # one core: one thread detecting, OpenCV's own threads off; the target's cores: TARGET_WORKERS
    # threads detecting, OpenCV's threads as they are (it runs each call on one thread when called
    # from several)
    with opencv_threads(1):
        ours, tracks = _time_kept(lambda: pipeline(frames), n, repeats, 1)
        # The two stages of the pipeline on their own (ms per frame, one core): detection of every
        # frame, then the linking of those detections.
        detect_t, det = _time_kept(lambda: detect_all(frames), n, repeats, 1)
        link_t, _ = _time_kept(lambda: run_tracker(det, PIPELINE_TRACKER, frames=frames), n, repeats, 1)
    with opencv_threads(None) as cv_threads:
        two, tracks_two = _time_kept(lambda: pipeline(frames, TARGET_WORKERS), n, repeats, 1)
    if not tracks_two.equals(tracks):
        raise AssertionError("the tracks differ with detection on worker threads")
    fps, fps_two = 1.0 / ours.median_s, 1.0 / two.median_s
    long_fps = _long_recording_fps(_sequence(n_beads, long_frames).frames)
    if _have_laptrack():
        # the other peer, linking the same detections (laptrack links; it does not detect)
        lap_t, (lap_tracks, _) = _time_kept(lambda: run_tracker(det, LAPTRACK), n, 1, 0)
        laptrack: dict[str, float | None] = {
            "laptrack_link_ms": round(1e3 * lap_t.median_s, 2),
            "alpha_laptrack": round(score_tracks(seq.truth, lap_tracks).alpha, 4),
        }
    else:
        laptrack = {"laptrack_link_ms": None, "alpha_laptrack": None}
    true_len = seq.truth.groupby("particle").size()
    extra: dict[str, Any] = {
        "fps": round(fps, 1),
        "fps_2_workers": round(fps_two, 1),
        **long_fps,
        "fps_2_cores": round(max(fps_two, long_fps["fps_long_2_processes"]), 1),
        "opencv_threads": cv_threads,
        "detect_ms": round(1e3 * detect_t.median_s, 2),
        "link_ms": round(1e3 * link_t.median_s, 2),
        **laptrack,
        **_counts(seq.truth, tracks, "ours"),
        "tracks_true": len(true_len),
        "per_frame_true": round(len(seq.truth) / n, 1),
        "frames": n,
        "snr_db": round(float(np.mean(seq.snr_db_frames)), 2),
    }
    name = f"tracking pipeline, {n_beads} beads (per frame)"
    detector = (
        "refined Hough detection + enhanced PCSS linking, defaults; median_s and fps on one core "
        f"(detection in one thread, cv2.setNumThreads(1)), fps_2_workers with {TARGET_WORKERS} threads "
        f"detecting frames (OpenCV's {cv_threads} threads); fps_long_* one call each over "
        f"{extra['long_frames']} frames, {TARGET_WORKERS} threads or worker processes detecting while "
        "the calling thread links each frame as it comes (the pool's start-up included)"
    )
    if not _have_trackpy():
        note = f"{detector}; trackpy not installed: no reference"
        return entry(name, ours, target=TARGET, note=note, **extra)
    extra["compile_s"] = trackpy_compile_s(lambda: trackpy_pipeline(frames[:3]), frames.dtype)
    extra["loadavg_1min"] = _loadavg()
    ref, ref_tracks = _time_kept(lambda: trackpy_pipeline(frames), n, ref_repeats, warmup)
    extra.update(_counts(seq.truth, ref_tracks, "reference"))
    alpha_ours, alpha_ref = extra["alpha_ours"], extra["alpha_reference"]
    engine = trackpy_engine()
    note = (
        f"{detector}; trackpy.batch(diameter={TRACKPY['diameter']}, minmass={TRACKPY['minmass']:g}, "
        f"processes=1, engine={engine['engine']!r}) then trackpy.predict.DriftPredict().link_df "
        f"(search_range {TRACKPY['search_range_px']:g} px, adaptive_stop {TRACKPY['adaptive_stop_px']:g} px, "
        f"link_strategy={engine['link_strategy']!r}), "
        "its best alpha on these frames; numba's compile time (compile_s) excluded"
    )
    reference = trackpy_reference("batch+link (DriftPredict)")
    e = entry(name, ours, reference, ref, target=TARGET, note=note, **extra)
    fast = extra["fps_2_cores"] >= TARGET_FPS
    e.met = bool(fast and e.ratio is not None and e.ratio > 1.0 and alpha_ours >= alpha_ref)
    return e


def _long_recording_fps(frames: np.ndarray) -> dict[str, Any]:
    """Frames per second of :func:`pipeline` over a longer recording: one core, 2 threads, 2 processes.

    Each is one whole call (the process pool's start-up included); the tracks are checked equal.
    """
    n = len(frames)
    with opencv_threads(1):
        one, tracks = _time_kept(lambda: pipeline(frames), n, 1, 0)
    with opencv_threads(None):
        threads, by_threads = _time_kept(lambda: pipeline(frames, TARGET_WORKERS), n, 1, 0)
        processes, by_processes = _time_kept(lambda: pipeline(frames, TARGET_WORKERS, "processes"), n, 1, 0)
    if not (by_threads.equals(tracks) and by_processes.equals(tracks)):
        raise AssertionError("the tracks differ with detection on worker threads or processes")
    return {
        "long_frames": n,
        "fps_long_1": round(1.0 / one.median_s, 1),
        "fps_long_2_threads": round(1.0 / threads.median_s, 1),
        "fps_long_2_processes": round(1.0 / processes.median_s, 1),
    }


def measure(quick: bool) -> tuple[list[Entry], pd.DataFrame]:
    """Return the entries and the detail table (quick: 5 frames, 1 repeat; else 40 frames, 7 repeats).

    Ours is timed after one warm-up call; trackpy (about 10 times slower) with 3 repeats after
    one warm-up, and in quick mode without a warm-up.
    """
    n_frames, repeats, ref_repeats, warmup = (5, 1, 1, 0) if quick else (40, 7, 3, 1)
    long_frames = 10 if quick else LONG_FRAMES
    entries, rows = [end_to_end_entry(quick), dense_entry(quick)], []
    for n_beads in DENSITIES:
        seq = _sequence(n_beads, n_frames)
        entries.append(_entry(seq, n_beads, repeats, ref_repeats, warmup, long_frames))
        rows += _details(seq, n_beads, 1 if quick else 3, warmup, quick)
    return entries, pd.DataFrame(rows)


def _write_long_recording(path: Path, n_frames: int) -> None:
    """Return a TIFF of ``n_frames`` 8-bit frames: a 50-frame sequence of 40 beads (26 dB), repeated.

    Written a frame at a time. The beads jump back every 50 frames, so tracks end there and
    new ones start: a test of memory and time, not of accuracy.
    """
    from workbench.io import write_stack_frames

    seq = _sequence(40, 50)
    frames = (seq.frames[k % seq.n_frames] for k in range(n_frames))
    write_stack_frames(path, frames, n_frames=n_frames, frame_shape=seq.shape, dtype=seq.frames.dtype)


def stream_entries(quick: bool) -> list[Entry]:
    """Peak memory and time of ``tracking_compare`` on recorded sequences of two lengths.

    ``experiment=tracking_compare dataset=tiff_sequence`` with the enhanced PCSS tracker and no
    truth (one detection pass and one linking pass over the file). ``loaded_mb`` is what the
    frames would take loaded whole, as uint8.
    """

    def overrides(path: Path) -> list[str]:
        return ["experiment=tracking_compare", "dataset=tiff_sequence", f"dataset.path={path}",
                "experiment.only=[enhanced_pcss]", "experiment.print_table=false"]  # fmt: skip

    return [
        entry(
            f"stream {n} frames: tracking_compare enhanced_pcss, 40 beads",
            t,
            frames=n,
            ms_per_frame=round(1e3 * t.median_s / n, 2),
            loaded_mb=round(n * 640 * 480 / 2**20, 1),
        )
        for n, t in time_streams(quick, "bench-track-stream-", _write_long_recording, overrides)
    ]


#: The large-frame entry's frame sides (px), and the quick run's.
LARGE_SIDES_PX = (1024, 2048, 4096)
LARGE_SIDES_QUICK_PX = (256, 512)
#: The large frame's memory target: peak memory above the process's at most this many times the
#: frame as float64; its time target: t proportional to pixels^b with b at most LARGE_TIME_EXPONENT.
LARGE_MEMORY_FACTOR = 10.0
LARGE_TIME_EXPONENT = 1.1
#: Beads per 640 x 480 px of a large frame: the default sequence's density.
LARGE_BEADS_PER_VGA = SequenceSpec().n_beads


def _large_frame(side: int) -> tuple[np.ndarray, pd.DataFrame]:
    """Return one synthetic ``side`` x ``side`` frame (8-bit, 26 dB) of the paper's beads, and its truth.

    The paper's 30-50 um beads at the default optics (12-20 px), drifting as the default
    sequence, at its density (:data:`LARGE_BEADS_PER_VGA` a 640 x 480 field); seeded by side.
    """
    n_beads = round(LARGE_BEADS_PER_VGA * side * side / (640 * 480))
    seq = synth_sequence(
        SequenceSpec(n_frames=1, n_beads=n_beads),
        rng=np.random.default_rng([0, side]),
        noise=NoiseSpec(),
        noise_rng=np.random.default_rng([1, side]),
        camera=Camera(side, side),
    )
    return seq.frames, seq.truth


def large_frame_child(path: Path) -> dict[str, Any]:
    """Track the frame saved at ``path`` (``.npy``, (1, H, W)) by ``wb.tracking.track``: time and memory.

    Run in a process of its own (:func:`large_frame_entry`): imports, the frame loaded and a
    warm-up on a 256 x 256 corner of it first; then the resident high-water mark is reset to
    the resident size (``/proc/self/clear_refs``, :func:`harness.reset_peak_rss`), and
    ``peak_above_mb`` is the high-water mark after tracking (``VmHWM``, else ``ru_maxrss``)
    less the resident size before it: every byte the call held at its peak, OpenCV's
    buffers included (they are not Python objects, which ``tracemalloc`` would miss).
    """
    import workbench as wb

    frames = np.load(path)
    wb.tracking.track(frames[:, :256, :256])  # warm-up: imports, OpenCV's first calls
    gc.collect()
    resettable = reset_peak_rss()
    base = _rss_mb() if resettable else peak_rss_mb()
    start = time.perf_counter()
    tracks = wb.tracking.track(frames)
    elapsed = time.perf_counter() - start
    return {
        "seconds": elapsed,
        "peak_above_mb": peak_rss_mb() - base,
        "baseline_mb": base,
        "rows": len(tracks),
        "detector": tracks.attrs["detector"]["kind"],
        "peak_reset": resettable,
    }


def _rss_mb() -> float:
    """Return the process's resident size now (``VmRSS``, MB)."""
    for line in Path("/proc/self/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1]) / 1024.0
    raise OSError("no VmRSS in /proc/self/status")


def large_frame_entry(quick: bool) -> Entry:
    """``one 4096 x 4096 frame tracked``: peak memory and time per megapixel at 1024^2, 2048^2, 4096^2.

    Each frame (:func:`_large_frame`, written as ``.npy`` beforehand) is tracked by
    ``wb.tracking.track`` with its defaults in a fresh interpreter (:func:`large_frame_child`,
    once a size); ``median_s`` is the largest frame's seconds, ``extra`` each size's
    ``s_per_mp_<side>`` and ``peak_above_mb_<side>``, the largest frame's float64 size
    ``frame_float64_mb``, and ``time_exponent`` (the slope of log time against log pixels,
    least squares over the sizes). ``met``: the largest frame's peak at most
    :data:`LARGE_MEMORY_FACTOR` times its float64 size and ``time_exponent`` at most
    :data:`LARGE_TIME_EXPONENT`. Quick: 256^2 and 512^2.
    """
    import json
    import subprocess
    import tempfile

    sides = LARGE_SIDES_QUICK_PX if quick else LARGE_SIDES_PX
    extra: dict[str, Any] = {"loadavg_1min": _loadavg()}
    seconds, pixels = [], []
    with tempfile.TemporaryDirectory(prefix="bench-track-large-") as tmp:
        for side in sides:
            path = Path(tmp) / f"frame_{side}.npy"
            frames, _ = _large_frame(side)
            np.save(path, frames)
            del frames
            out = subprocess.run(
                [sys.executable, str(Path(__file__).resolve()), "--large-frame-child", str(path)],
                check=True,
                capture_output=True,
                text=True,
            )
            got = json.loads(out.stdout.strip().splitlines()[-1])
            path.unlink()
            seconds.append(got["seconds"])
            pixels.append(side * side)
            extra[f"s_per_mp_{side}"] = round(got["seconds"] / (side * side / 1e6), 4)
            extra[f"peak_above_mb_{side}"] = round(got["peak_above_mb"], 1)
            extra[f"features_{side}"] = got["rows"]
    side = sides[-1]
    float64_mb = side * side * 8 / 2**20
    exponent = float(np.polyfit(np.log(pixels), np.log(seconds), 1)[0])
    extra.update(
        {
            "frame_float64_mb": round(float64_mb, 1),
            "memory_factor": round(extra[f"peak_above_mb_{side}"] / float64_mb, 2),
            "time_exponent": round(exponent, 3),
            "loadavg_1min_end": _loadavg(),
        }
    )
    e = entry(
        f"large frame: one {side} x {side} frame tracked by wb.tracking.track (whole frame)",
        Timing(seconds[-1], extra[f"peak_above_mb_{side}"]),
        target=(
            f"peak <= {LARGE_MEMORY_FACTOR:g} x the frame as float64, time ~ pixels^b with "
            f"b <= {LARGE_TIME_EXPONENT:g}"
        ),
        note=(
            f"the paper's beads (12-20 px) at {LARGE_BEADS_PER_VGA} per 640 x 480, 26 dB, one 8-bit frame "
            f"a size ({', '.join(f'{s}^2' for s in sides)}), each tracked once in a fresh interpreter "
            "after a warm-up; peak_rss_mb and peak_above_mb_*: the high-water mark above the "
            "resident size before the call (VmHWM reset by clear_refs)"
        ),
        **extra,
    )
    e.met = bool(e.extra["memory_factor"] <= LARGE_MEMORY_FACTOR and exponent <= LARGE_TIME_EXPONENT)
    return e


#: Where the circle-fit peers start, off the true centre (px).
PEER_START_OFFSET_PX = (0.6, -0.4)
#: The bright-field cases: bead radius (px) and what touches it.
BRIGHT_FIELD_CASES = tuple(
    (r, d) for r in (15.0, 20.0, 35.0, 60.0) for d in ("body", "debris", "defocused_bead")
)


def _nearest(found: list[np.ndarray], truth: pd.DataFrame) -> dict[str, float]:
    """RMSE (px) of the detection nearest the truth in each frame, the others per frame, the median radius."""
    err, radii, false = [], [], 0
    for rows, t in zip(found, truth.itertuples(), strict=True):
        rows = np.asarray(rows, dtype=np.float64).reshape(-1, 3)
        rows = rows[np.isfinite(rows).all(axis=1)]
        if rows.shape[0] == 0:
            err.append(np.nan)
            continue
        d = np.hypot(rows[:, 0] - t.x, rows[:, 1] - t.y)
        j = int(np.argmin(d))
        err.append(d[j])
        radii.append(rows[j, 2])
        false += rows.shape[0] - 1
    e = np.asarray(err)
    return {
        "rmse_px": float(np.sqrt(np.mean(e**2))) if np.isfinite(e).all() else float("nan"),
        "false_per_frame": false / len(found),
        "radius_px": float(np.median(radii)) if radii else float("nan"),
    }


def bright_field_entries(quick: bool) -> list[Entry]:
    """One entry a bright-field case: each detector's and each circle-fit peer's RMSE against the truth."""
    n_frames, repeats = (3, 1) if quick else (10, 3)
    cases = BRIGHT_FIELD_CASES[:3] if quick else BRIGHT_FIELD_CASES
    out = []
    for radius, distractor in cases:
        frames, truth = bead_with_distractor(
            BrightFieldBeadSpec(radius_px=radius, distractor=distractor, n_frames=n_frames), seed=int(radius)
        )
        auto, line = resolve(DetectorSpec(kind="auto"), frames)
        ours, found = _time_kept(
            lambda s=auto, fr=frames: [detect(f, s).to_numpy() for f in fr], n_frames, repeats, 0
        )
        given = {"radius_px": (0.8 * radius, 1.25 * radius), "min_dist_px": 1.6 * radius}
        # the peers start 0.72 px off the truth (a Hough centre's error): trackpy returns its start
        # where its ring fit fails, which would otherwise score as exact
        rows = list(truth.itertuples())
        starts = [(t.x + PEER_START_OFFSET_PX[0], t.y + PEER_START_OFFSET_PX[1]) for t in rows]
        runs = {
            "auto": found,
            "hough_edges": [detect(f, DetectorSpec(**given)).to_numpy() for f in frames],
            "hough_centroid": [
                detect(f, DetectorSpec(refine="centroid", **given)).to_numpy() for f in frames
            ],
            "edges": [
                detect(f, DetectorSpec(kind="edges", refine="none", **given)).to_numpy() for f in frames
            ],
            "ransac": [
                ransac_circle(f, start, t.r) for f, start, t in zip(frames, starts, rows, strict=True)
            ],
        }
        if _have_trackpy():
            runs["trackpy_ring"] = [
                trackpy_ring(f, start, t.r) for f, start, t in zip(frames, starts, rows, strict=True)
            ]
        extra: dict[str, Any] = {"frames": n_frames, "radius_px_true": radius}
        for name, rows in runs.items():
            for key, value in _nearest(rows, truth).items():
                extra[f"{key}_{name}"] = round(value, 4) if np.isfinite(value) else None
        e = entry(
            f"bright-field bead {radius:g} px beside a {distractor.replace('_', ' ')} (per frame)",
            ours,
            target="auto's RMSE <= ransac's, radius within 15%, no false bead",
            note=line,
            **extra,
        )
        ok_rmse = extra["rmse_px_auto"] is not None and extra["rmse_px_ransac"] is not None
        e.met = bool(
            ok_rmse
            and extra["rmse_px_auto"] <= extra["rmse_px_ransac"]
            and abs(extra["radius_px_auto"] - radius) <= 0.15 * radius
            and extra["false_per_frame_auto"] == 0
        )
        out.append(e)
    return out


def _write(table: pd.DataFrame, out: Path) -> Path:
    out.mkdir(parents=True, exist_ok=True)
    path = out / "bench_tracking.csv"
    table.to_csv(path, index=False, float_format="%.4f")
    return path


def run(quick: bool) -> list[Entry]:
    """Entries for ``bench.json``; also writes ``results/bench/bench_tracking.csv``."""
    entries, table = measure(quick)
    _write(table, ROOT / "results" / "bench")
    return [*entries, large_frame_entry(quick), *bright_field_entries(quick), *stream_entries(quick)]


def main(argv: list[str] | None = None) -> int:
    """Run the tracking benchmark from the command line; return the exit status."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="5 frames, 1 repeat, no zncc: to check it runs")
    parser.add_argument(
        "--bright-field", action="store_true", help="only the bright-field bead cases (detector RMSE)"
    )
    parser.add_argument("--out", type=Path, default=ROOT / "results" / "bench", help="folder for the CSV")
    parser.add_argument("--large-frame-child", type=Path, help=argparse.SUPPRESS)
    parser.add_argument("--large-frame", action="store_true", help="only the large-frame entry")
    args = parser.parse_args(argv)
    if args.large_frame_child is not None:  # one size of large_frame_entry, in its own process
        import json

        print(json.dumps(large_frame_child(args.large_frame_child)))
        return 0
    if args.large_frame:
        e = large_frame_entry(args.quick)
        print(f"{e.name}: {e.median_s:.2f} s, met {e.met}")
        print("  " + ", ".join(f"{k} {v}" for k, v in e.extra.items()))
        return 0
    if args.bright_field:
        for e in bright_field_entries(args.quick):
            print(f"{e.name}: {1e3 * e.median_s:.2f} ms, met {e.met}")
            print("  " + ", ".join(f"{k} {v}" for k, v in e.extra.items()))
        return 0
    entries, table = measure(args.quick)
    path = _write(table, args.out)
    for e in entries:
        ref = f"{1e3 * e.reference_median_s:.2f} ms" if e.reference_median_s is not None else "-"
        ratio = f"{e.ratio:.1f}x" if e.ratio is not None else "-"
        print(f"{e.name}: {1e3 * e.median_s:.2f} ms, trackpy {ref}, ratio {ratio}, {e.extra}")
        print(f"  target {e.target}: {'met' if e.met else 'NOT met'}")
    with pd.option_context("display.width", 160):
        print(table.to_string(index=False, float_format=lambda v: f"{v:.3f}"))
    print(f"written {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
