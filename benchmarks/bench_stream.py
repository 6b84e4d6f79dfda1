"""Benchmark: a long recording tracked in chunks of time, its memory flat with the length; throughput.

``run(quick)`` (``make bench``, through ``benchmarks/run.py``) writes a cheap synthetic
recording to a temporary folder, a frame at a time (:func:`write_recording`: 64 x 96 px
uint8 frames, 12 bright Brownian spots that blink, 6 KB a frame: 2,000 frames are 12 MB,
20,000 frames 123 MB), and tracks it with
:func:`workbench.tracking.chunks.track_in_chunks` (the spot detector, the ``lap`` linker
with memory 3, chunks of 500 frames, overlap 16) in a fresh Python process each time, so
that the peak resident memory (``VmHWM``: ``ru_maxrss`` would keep the parent's) is that run's alone:

* ``stream N frames, chunked (serial)`` for N = 2,000 and 20,000: ``median_s`` the wall
  time of the tracking (one run; the file opened, read, detected, linked and written),
  ``peak_rss_mb`` the process's peak; the 20,000-frame entry's ``target`` is a peak within
  10% of the 2,000-frame one (``met``), and its ``reference`` the same recording tracked in
  one pass held in memory (every frame detected into one table, linked, written), for
  scale; ``extra`` has ``fps``, the chunks, reruns, the tasks' frames/s and
  ``tracks_identical_to_one_pass`` (the two ``tracks.csv`` byte for byte);
* ``stream throughput, W worker(s) (process pool)`` for W = 1 and 2 on 4,000 frames:
  ``fps`` (the recording's frames over the wall time), ``fps_per_worker`` and
  ``task_fps`` (the frames a task processes, overlaps included, over its own seconds).

``--quick`` uses 200 and 2,000 frames (and 1,000 for the throughput): a check that it runs.
Every entry has the 1-minute load average at its start, ``loadavg_1min``.
"""

from __future__ import annotations

import hashlib
import json
import os
import subprocess
import sys
import tempfile
from collections.abc import Iterator
from pathlib import Path

import numpy as np
from harness import Entry, Timing, entry

from workbench.io.stacks import write_stack_frames

#: The synthetic recording: frame size (rows, columns), spots, spot sigma and Brownian step (px).
SHAPE = (64, 96)
N_SPOTS = 12
SIGMA_PX = 1.3
STEP_PX = 0.5
#: The chunks and the linker.
CHUNK_FRAMES = 500
OVERLAP_FRAMES = 16

#: Run in a fresh process: track the recording ``argv[1]`` (chunked, or ``one_pass``), print JSON.
CHILD = r"""
import json, resource, sys, time
import numpy as np, pandas as pd
from workbench.io import open_sequence
from workbench.tracking import DetectorSpec, TrackerSpec
from workbench.tracking.chunks import ChunkSpec, track_in_chunks, tracks_csv_table
from workbench.tracking.detect import detect
from workbench.tracking.linking import run_tracker

path, out, mode, backend, workers = sys.argv[1], sys.argv[2], sys.argv[3], sys.argv[4], int(sys.argv[5])
det = DetectorSpec(kind="spots", radius_px=(2.0, 2.0), polarity="bright")
tracker = TrackerSpec(kind="lap", search_radius_px=3.0, lap_memory_frames=3)
seq = open_sequence(path)
start = time.perf_counter()
record = {}
if mode == "chunked":
    spec = ChunkSpec(chunk_frames=int(sys.argv[6]), overlap_frames=int(sys.argv[7]), workers=workers,
                     backend=backend)
    record = track_in_chunks(seq.frames, det, tracker, spec, out=out).record()
else:  # one pass held in memory: every frame's detections, one table, one linking
    found = pd.concat([detect(f, det).assign(frame=k + 1) for k, f in enumerate(seq.frames)])
    tracks, _ = run_tracker(found, tracker, n_frames=seq.n_frames)
    tracks_csv_table(tracks, None).to_csv(out, index=False, lineterminator="\n")
wall = time.perf_counter() - start
# VmHWM is this program's own peak: ru_maxrss keeps the parent's from before exec (Linux)
try:
    hwm = [line for line in open("/proc/self/status") if line.startswith("VmHWM:")]
    rss = float(hwm[0].split()[1]) / 1024.0
except (OSError, IndexError):
    rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
print(json.dumps({"wall_s": wall, "peak_rss_mb": rss, **record}))
"""


def _spots(rng: np.random.Generator, n_frames: int) -> Iterator[np.ndarray]:
    rows, cols = SHAPE
    xy = np.column_stack([rng.uniform(4, cols - 4, N_SPOTS), rng.uniform(4, rows - 4, N_SPOTS)])
    yy, xx = np.mgrid[0:rows, 0:cols]
    for _ in range(n_frames):
        xy = np.clip(xy + rng.normal(0.0, STEP_PX, xy.shape), 3.0, [cols - 4.0, rows - 4.0])
        on = rng.random(N_SPOTS) > 0.05  # each spot blinks off 1 frame in 20
        img = 20.0 + rng.normal(0.0, 2.0, SHAPE)
        for x, y in xy[on]:
            lo_x, lo_y = int(x) - 5, int(y) - 5
            win = np.s_[max(lo_y, 0) : lo_y + 11, max(lo_x, 0) : lo_x + 11]
            img[win] += 180.0 * np.exp(-((xx[win] - x) ** 2 + (yy[win] - y) ** 2) / (2 * SIGMA_PX**2))
        yield np.clip(img, 0, 255).astype(np.uint8)


def write_recording(path: Path, n_frames: int, seed: int = 0) -> Path:
    """Write the synthetic recording of ``n_frames`` frames to ``path``, a frame at a time."""
    frames = _spots(np.random.default_rng(seed), n_frames)
    return write_stack_frames(path, frames, n_frames=n_frames, frame_shape=SHAPE, dtype=np.dtype(np.uint8))


def _child(path: Path, mode: str, backend: str = "serial", workers: int = 1) -> dict:
    out = path.with_suffix(f".{mode}.{backend}{workers}.csv")
    args = [str(path), str(out), mode, backend, str(workers), str(CHUNK_FRAMES), str(OVERLAP_FRAMES)]
    env = {**os.environ, "PYTHONHASHSEED": "0"}
    done = subprocess.run(
        [sys.executable, "-c", CHILD, *args], check=True, capture_output=True, text=True, env=env
    )
    result = json.loads(done.stdout.strip().splitlines()[-1])
    result["tracks_sha256"] = hashlib.sha256(out.read_bytes()).hexdigest()
    out.unlink()
    return result


def _load() -> float:
    return os.getloadavg()[0]


def _timing(result: dict) -> Timing:
    return Timing(result["wall_s"], result["peak_rss_mb"], [result["wall_s"]])


def run(quick: bool) -> list[Entry]:
    """Entries for ``bench.json``: memory at two lengths, throughput with 1 and 2 workers."""
    short, long, through = (200, 2000, 1000) if quick else (2000, 20000, 4000)
    entries = []
    with tempfile.TemporaryDirectory(prefix="bench-stream-") as tmp:
        runs = {}
        for n in (short, long):
            path = write_recording(Path(tmp) / f"rec_{n}.tif", n)
            load = _load()
            runs[n] = (_child(path, "chunked"), load, path.stat().st_size)
            if n == long:
                one = _child(path, "one_pass")
            path.unlink()
        base = runs[short][0]["peak_rss_mb"]
        for n in (short, long):
            result, load, size = runs[n]
            extra = {
                "frames": n,
                "fps": round(result["frames_per_s"], 1),
                "chunks": result["chunks"],
                "reruns": result["reruns"],
                "task_fps": result["task_frames_per_s"],
                "file_mb": round(size / 2**20, 1),
                "loadavg_1min": round(load, 2),
            }
            if n == short:
                entries.append(entry(f"stream {n} frames, chunked (serial)", _timing(result), **extra))
                continue
            made = entry(
                f"stream {n} frames, chunked (serial)",
                _timing(result),
                "one pass in memory (every detection held, linked once)",
                _timing(one),
                target=f"peak memory within 10% of {short} frames' ({base:.0f} MB)",
                peak_rss_mb_reference=round(one["peak_rss_mb"], 1),
                peak_ratio_to_short=round(result["peak_rss_mb"] / base, 3),
                tracks_identical_to_one_pass=result["tracks_sha256"] == one["tracks_sha256"],
                **extra,
            )
            made.met = result["peak_rss_mb"] <= 1.10 * base
            entries.append(made)
        path = write_recording(Path(tmp) / f"rec_{through}.tif", through, seed=1)
        for workers in (1, 2):
            load = _load()
            result = _child(path, "chunked", "process", workers)
            entries.append(
                entry(
                    f"stream throughput, {workers} worker(s) (process pool)",
                    _timing(result),
                    frames=through,
                    workers=workers,
                    fps=round(result["frames_per_s"], 1),
                    fps_per_worker=round(result["frames_per_s_per_worker"], 1),
                    task_fps=result["task_frames_per_s"],
                    worker_processes=result["worker_processes"],
                    loadavg_1min=round(load, 2),
                )
            )
    return entries


if __name__ == "__main__":
    for e in run("--quick" in sys.argv):
        print(json.dumps(e.as_dict()))
