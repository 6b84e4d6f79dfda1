"""Benchmark: linking a walkthrough-like recording's detections, the workbench's linker against trackpy's.

``run(quick)`` (``make bench``, through ``benchmarks/run.py``) returns one entry of
``bench.json``, ``linking: walkthrough-like recording's detections (per frame)``: the dense
case of :mod:`bench_tracking` (:func:`bench_tracking.dense_sequence`, 480 frames of 600 dark
1 um colloids diffusing on 640 x 424 px, 40 frames when quick), detected once by the
workbench's ``detector=auto`` (:func:`bench_tracking.detect_all`), then linked twice on the
SAME detections:

* ours: the linker :func:`~workbench.tracking.motion.choose_linker` picks from the measured
  motion (the online LAP linker, :class:`~workbench.tracking.lap.LapLinker`, with its
  measured search radius and its memory), run by
  :func:`~workbench.tracking.linking.run_tracker`;
* the reference: ``trackpy.link`` within the same radius, with the walkthrough's memory
  (:data:`TRACKPY_MEMORY` frames) and the link strategy of
  :func:`bench_tracking.trackpy_engine` (``"numba"`` when numba is installed); numba's
  compile time (a first call on the first frames) is left out and given as ``compile_s``.

``median_s`` and ``reference_median_s`` are seconds per frame (the median of the repeats),
also given as ``ms_per_frame_ours`` and ``ms_per_frame_reference``. ``extra`` has, for
``ours``, ``reference`` and the ``true`` tracks, ``long_tracks_*`` (tracks of at least
:data:`LONG_FRAMES` frames) and ``tracks_*``, and ``alpha_ours``, ``alpha_reference``
(Chenouard alpha against the truth, :func:`bench_tracking.windowed_alpha` over windows of
:data:`bench_tracking.ALPHA_WINDOW` frames). ``met``: ours has its long-track count within
10% of the truth's and an alpha at least trackpy's. Timings are of this machine (the
1-minute load average is ``loadavg_1min``); nothing is asserted.

``python benchmarks/bench_linking.py [--quick] [--frames F.npy --truth T.csv]`` prints the
entry; ``--frames``/``--truth`` reuse a recording already synthesised (and save it there
when the files do not exist yet).
"""

from __future__ import annotations

import argparse
import importlib.util
import sys
import time
import warnings
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from workbench.tracking.detect import DetectorSpec
from workbench.tracking.linking import run_tracker
from workbench.tracking.motion import TrackSpec, choose_linker, measure_displacements
from workbench.tracking.spots import resolve

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_tracking import (
    ALPHA_WINDOW,
    WALKTHROUGH_FRAMES,
    dense_sequence,
    detect_all,
    loadavg,
    per_frame,
    trackpy_engine,
    trackpy_reference,
    windowed_alpha,
)
from harness import Entry, entry, time_call

#: The walkthrough's memory for trackpy (frames).
TRACKPY_MEMORY = 3
#: A long track has at least this many frames.
LONG_FRAMES = 25
#: Ours: the long-track count within this fraction of the truth's.
LONG_TOLERANCE = 0.10
NAME = "linking: walkthrough-like recording's detections (per frame)"
TARGET = "long tracks within 10% of the truth's, alpha >= trackpy's"


def recording(n_frames: int, frames_path: Path | None = None, truth_path: Path | None = None):
    """Return the dense recording's frames and truth (``frame`` from 1), synthesised or read back."""
    if frames_path is not None and truth_path is not None and frames_path.is_file() and truth_path.is_file():
        frames = np.load(frames_path)[:n_frames]
        truth = pd.read_csv(truth_path)
        return frames, truth[truth["frame"] <= len(frames)].reset_index(drop=True)
    seq = dense_sequence(n_frames)
    if frames_path is not None and truth_path is not None:
        np.save(frames_path, seq.frames)
        seq.truth.to_csv(truth_path, index=False)
    return seq.frames, seq.truth


def trackpy_link(det: pd.DataFrame, search_range_px: float, memory: int) -> pd.DataFrame:
    """``trackpy.link`` of ``det`` (frame, x, y) with the link strategy of :func:`trackpy_engine`."""
    import trackpy

    trackpy.quiet()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # trackpy 0.7 on pandas 3 (deprecations in trackpy's code)
        return trackpy.link(
            det[["frame", "x", "y"]].copy(),
            search_range_px,
            memory=memory,
            link_strategy=trackpy_engine()["link_strategy"],
        )


def _counts(truth: pd.DataFrame, tracks: pd.DataFrame, suffix: str) -> dict[str, Any]:
    """Tracks, long tracks and windowed alpha against the truth, named with ``suffix``."""
    lengths = tracks.groupby("particle").size()
    return {
        f"tracks_{suffix}": len(lengths),
        f"long_tracks_{suffix}": int((lengths >= LONG_FRAMES).sum()),
        f"alpha_{suffix}": round(windowed_alpha(truth, tracks, ALPHA_WINDOW), 4),
    }


def linking_entry(quick: bool, frames_path: Path | None = None, truth_path: Path | None = None) -> Entry:
    """Return the entry: ours and trackpy linking the same detections of the dense recording."""
    n_frames, repeats, ref_repeats = (40, 1, 1) if quick else (WALKTHROUGH_FRAMES, 3, 2)
    frames, truth = recording(n_frames, frames_path, truth_path)
    n = len(frames)
    spec, _ = resolve(DetectorSpec(kind="auto"), frames)
    det = detect_all(frames, spec)[["frame", "x", "y", "r"]]
    tracker, why = choose_linker(measure_displacements(det), TrackSpec())
    true_len = truth.groupby("particle").size()
    extra: dict[str, Any] = {
        "frames": n,
        "detections_per_frame": round(len(det) / n, 1),
        "per_frame_true": round(len(truth) / n, 1),
        "search_radius_px": tracker.search_radius_px,
        "memory_frames_ours": tracker.gap_memory_frames,
        "memory_frames_reference": TRACKPY_MEMORY,
        "tracks_true": len(true_len),
        "long_tracks_true": int((true_len >= LONG_FRAMES).sum()),
        "alpha_window_frames": ALPHA_WINDOW,
        "loadavg_1min": loadavg(),
    }
    kept: list[pd.DataFrame] = []
    ours = time_call(lambda: kept.append(run_tracker(det, tracker)[0]), warmup=1, repeats=repeats)
    extra.update(_counts(truth, kept[-1], "ours"))
    extra["ms_per_frame_ours"] = round(1e3 * ours.median_s / n, 3)
    note = f"{spec.kind} ({spec.polarity}) detections, then {why}"
    ours_per_frame = per_frame(ours, n)
    if importlib.util.find_spec("trackpy") is None:
        return entry(NAME, ours_per_frame, target=TARGET, note=f"{note}; trackpy not installed", **extra)
    first = det[det["frame"] <= 3]
    start = time.perf_counter()
    trackpy_link(first, tracker.search_radius_px, TRACKPY_MEMORY)  # numba compiles here
    cold = time.perf_counter() - start
    start = time.perf_counter()
    trackpy_link(first, tracker.search_radius_px, TRACKPY_MEMORY)
    extra["compile_s"] = round(max(cold - (time.perf_counter() - start), 0.0), 3)
    ref_kept: list[pd.DataFrame] = []
    ref = time_call(
        lambda: ref_kept.append(trackpy_link(det, tracker.search_radius_px, TRACKPY_MEMORY)),
        warmup=0,
        repeats=ref_repeats,
    )
    extra.update(_counts(truth, ref_kept[-1], "reference"))
    extra["ms_per_frame_reference"] = round(1e3 * ref.median_s / n, 3)
    extra["loadavg_1min_end"] = loadavg()
    ref_per_frame = per_frame(ref, n)
    note += (
        f"; trackpy.link({tracker.search_radius_px:g} px, memory={TRACKPY_MEMORY}, "
        f"link_strategy={trackpy_engine()['link_strategy']!r}) on the same detections"
    )
    reference = trackpy_reference("link")
    e = entry(NAME, ours_per_frame, reference, ref_per_frame, target=TARGET, note=note, **extra)
    long_true = extra["long_tracks_true"]
    e.met = bool(
        abs(extra["long_tracks_ours"] - long_true) <= LONG_TOLERANCE * long_true
        and extra["alpha_ours"] >= extra["alpha_reference"]
    )
    return e


def run(quick: bool) -> list[Entry]:
    """Entries for ``bench.json``."""
    return [linking_entry(quick)]


def main(argv: list[str] | None = None) -> int:
    """Run the linking benchmark from the command line and print its entry; return the exit status."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="40 frames, 1 repeat: to check it runs")
    parser.add_argument("--frames", type=Path, help="the recording's frames (.npy), read or written")
    parser.add_argument("--truth", type=Path, help="the recording's truth (.csv), read or written")
    args = parser.parse_args(argv)
    e = linking_entry(args.quick, args.frames, args.truth)
    ref = f"{1e3 * e.reference_median_s:.2f} ms" if e.reference_median_s is not None else "-"
    print(f"{e.name}: {1e3 * e.median_s:.2f} ms, {e.reference} {ref}; met {e.met}")
    print("  " + ", ".join(f"{k} {v}" for k, v in e.extra.items()))
    print(f"  {e.note}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
