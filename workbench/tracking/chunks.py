"""Long recordings tracked in chunks of time, on one process, a process pool or a Ray cluster.

A recording is cut into chunks of ``chunk_frames`` frames. Each chunk is one task:
read its frames from the file (:meth:`~workbench.io.sequences.SequenceFrames.read_range`,
never the recording whole), detect, and link them with the linker, starting
``overlap_frames`` before the chunk's first frame. The tasks run one after the other,
on a :class:`concurrent.futures.ProcessPoolExecutor` or as Ray tasks (the ``ray``
extra), at most ``workers + 1`` at a time, and are joined in time order as they come
back, so the memory a run holds does not grow with the recording's length.

The join is exact: the chunked run writes the same ``tracks.csv`` as one pass. It rests
on the linker being deterministic and causal, with a state before frame ``f`` fixed by
the links among the detections of the ``K`` frames before it (:func:`linker_state`:
``K`` = 1 for ``nearest`` without prediction, 2 with it and for ``pcss``, memory + 1 for
trackpy without a predictor, :attr:`~workbench.tracking.trackers.TrackerSpec.markov_frames`
for ``lap``). Two runs that link the same frames the same way over
``K`` consecutive frames then link every later frame the same way. So the join looks,
in the overlap, for the first frame from which the chunk's run and the tracks joined
so far agree on every link to the chunk's start (at least ``K`` frames); from the
chunk's first frame on its links are the one pass's, and its particles take the ids of
the tracks they continue (matched through the detections they share). When the runs
never agree in the overlap, the chunk is run again with the overlap doubled, down to
the recording's first frame (one pass by definition), and a line says so.

A linker whose state has unbounded history (enhanced PCSS's first templates, trackpy's
predictors, laptrack's global gap closing) cannot be joined so: its frames are still
detected in chunks (detection is what costs), then linked in one streamed pass, with a
line saying why.

Particle ids are numbered from 0 in order of first appearance (frame, then y, then x of
the first detection), as one pass of every linker here numbers them. ``tracks.csv``
is written chunk by chunk, sorted by frame then particle (one pass of
``experiment=track`` sorts by particle then frame; the rows are the same).
"""

from __future__ import annotations

import importlib.util
import math
import os
import socket
import time
from collections import deque
from collections.abc import Callable, Iterator, Mapping
from concurrent.futures import Future, ProcessPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Protocol, TextIO

import numpy as np
import pandas as pd

from workbench.errors import ConfigError
from workbench.io.sequences import SequenceFrames
from workbench.progress import Bar
from workbench.tracking.detect import DetectorSpec, bead_template, detect
from workbench.tracking.linking import TrackerSpec, checked_detections, run_tracker
from workbench.tracking.pools import process_context

__all__ = [
    "CHUNK_BACKENDS",
    "TRACKS_CSV_COLUMNS",
    "ChunkRun",
    "ChunkSpec",
    "backend_problem",
    "canonical_ids",
    "linker_state",
    "track_in_chunks",
    "tracks_csv_table",
]

#: Where the chunks run: in this process, on a local process pool, as Ray tasks.
CHUNK_BACKENDS = ("serial", "process", "ray")
_EMPTY_DETECTIONS = pd.DataFrame({"frame": [], "x": [], "y": [], "r": []})
RAY_MISSING = "backend 'ray' needs the ray extra, not installed here (pip install -e '.[ray]')"
#: The columns of ``tracks.csv`` (px; um empty without a calibration), frames from 1.
TRACKS_CSV_COLUMNS = ("frame", "particle", "x", "y", "x_um", "y_um")


@dataclass(frozen=True)
class ChunkSpec:
    """How a long recording is cut in time and where its chunks run.

    Parameters
    ----------
    chunk_frames : int
        Frames per chunk (each chunk is one task: its frames read, detected and linked).
    overlap_frames : int, optional
        Frames before a chunk that its task detects and links too, for the join; at
        least the linker's ``K`` (:func:`linker_state`). A chunk whose run does not agree
        with the tracks before it within the overlap runs again with the overlap doubled.
        Default ``2 K``: a run started afresh needs about ``K`` frames to reach the one
        pass's state (the tracks lost before its start closed, its tracks' step history
        filled), then ``K`` frames of agreeing links. The overlap is detected by both
        chunks: with the ``lap`` linker's defaults (``K`` = 404) a chunk of 2000 frames
        detects 40% more frames than it keeps; a shorter ``lap_memory_frames`` costs less.
    workers : int
        Tasks run at once (``process`` and ``ray``); ``serial`` runs one.
    backend : str
        ``"serial"`` (this process), ``"process"`` (a local process pool of ``workers``)
        or ``"ray"`` (Ray tasks: the ``ray`` extra; a cluster when ``RAY_ADDRESS`` is set
        or ``ray start`` runs here, else a local Ray).

    Raises
    ------
    ConfigError
        A value out of range or an unknown backend, the key named.

    Examples
    --------
    >>> from workbench.tracking.chunks import ChunkSpec
    >>> spec = ChunkSpec(chunk_frames=1000, workers=2, backend="process")
    >>> spec.chunk_frames, spec.overlap_frames, spec.workers
    (1000, None, 2)
    >>> ChunkSpec(backend="spark")
    Traceback (most recent call last):
    ...
    workbench.errors.ConfigError: backend 'spark' unknown; expected one of ('serial', 'process', 'ray')
    """

    chunk_frames: int = 2000
    overlap_frames: int | None = None
    workers: int = 1
    backend: str = "serial"

    def __post_init__(self) -> None:
        """Refuse values out of range, with the key named."""
        if self.backend not in CHUNK_BACKENDS:
            raise ConfigError(f"backend {self.backend!r} unknown; expected one of {CHUNK_BACKENDS}")
        if self.chunk_frames < 1:
            raise ConfigError(f"chunk_frames {self.chunk_frames} must be >= 1")
        if self.overlap_frames is not None and self.overlap_frames < 1:
            raise ConfigError(f"overlap_frames {self.overlap_frames} must be >= 1 (the join needs one)")
        if self.workers < 1:
            raise ConfigError(f"workers {self.workers} must be >= 1")
        if self.backend == "serial" and self.workers != 1:
            raise ConfigError(f"workers {self.workers} needs backend 'process' or 'ray' ('serial' runs one)")


def backend_problem(spec: ChunkSpec) -> str | None:
    """Return why the chunks cannot run where ``spec`` says (Ray not installed), or None.

    Parameters
    ----------
    spec : ChunkSpec
        The chunks' backend.

    Returns
    -------
    str or None
        One line naming the missing extra, or None when the backend can run here.

    Examples
    --------
    >>> from workbench.tracking.chunks import ChunkSpec, backend_problem
    >>> backend_problem(ChunkSpec(backend="process", workers=2)) is None
    True
    """
    if spec.backend == "ray" and importlib.util.find_spec("ray") is None:
        return RAY_MISSING
    return None


def linker_state(spec: TrackerSpec) -> tuple[int | None, str]:
    """Return the frames whose links fix the linker's state (``K``), or None when unbounded; and why.

    Parameters
    ----------
    spec : TrackerSpec
        The linker.

    Returns
    -------
    (int or None, str)
        ``K``: the state before frame ``f`` (the tracks a detection of ``f`` may join and
        what the linker knows of them) is fixed by the links among the detections of
        frames ``f - K`` to ``f - 1``; None when it depends on frames further back. And
        a line saying which.

    Examples
    --------
    >>> from workbench.tracking import TrackerSpec
    >>> from workbench.tracking.chunks import linker_state
    >>> linker_state(TrackerSpec(kind="nearest"))[0]
    1
    >>> linker_state(TrackerSpec(kind="trackpy", trackpy_memory=3))
    (4, 'trackpy, memory 3: its state is the last 4 frames of links')
    >>> linker_state(TrackerSpec(kind="enhanced_pcss"))[0] is None
    True
    """
    kind, k = spec.kind, spec.markov_frames
    if kind == "lap":
        return k, (
            f"lap, memory {spec.lap_memory_frames}, {spec.lap_step_history} steps kept: "
            f"its state is the last {k} frames of links"
        )
    if k == 1:
        return k, f"{kind}: its state is the last frame's detections"
    if kind in ("nearest", "pcss"):
        return k, f"{kind}: its state is the last frame's detections and their last step"
    if k is not None:
        return k, f"trackpy, memory {spec.trackpy_memory}: its state is the last {k} frames of links"
    if kind == "trackpy":
        return None, f"trackpy's {spec.trackpy_predictor} predictor learns from every frame before"
    if kind == "enhanced_pcss":
        return None, "enhanced_pcss keeps each track's template from where the track began"
    return None, f"{kind} links the frames globally, not frame by frame"


# ------------------------------------------------------------------------------------- the tasks


@dataclass(frozen=True)
class _Task:
    """One chunk's work: detect frames ``first:stop`` (from 0) and link them (unless ``link`` is False)."""

    index: int
    first: int
    start: int
    stop: int
    frames: np.ndarray | SequenceFrames  # an ndarray holds frames first:stop only
    detector: DetectorSpec | Callable[[np.ndarray], Mapping[str, Any]]
    template: np.ndarray | None
    tracker: TrackerSpec
    link: bool


@dataclass
class _Result:
    """What a chunk's task returns: detections and tracks (frames from 1, the recording's), times."""

    task: _Task
    detections: pd.DataFrame
    tracks: pd.DataFrame | None
    detect_s: float
    link_s: float
    worker: str


def _frames_of(task: _Task) -> Iterator[np.ndarray]:
    if isinstance(task.frames, SequenceFrames):
        return task.frames.read_range(task.first, task.stop)
    return iter(task.frames)


def canonical_ids(tracks: pd.DataFrame) -> pd.DataFrame:
    """Return tracks with particles numbered from 0 by first appearance: frame, then y, then x.

    Parameters
    ----------
    tracks : DataFrame
        ``frame``, ``particle``, ``x``, ``y``.

    Returns
    -------
    DataFrame
        The same rows, ``particle`` renumbered (int64).

    Examples
    --------
    >>> import pandas as pd
    >>> from workbench.tracking.chunks import canonical_ids
    >>> t = pd.DataFrame({"frame": [1, 1, 2], "particle": [7, 3, 7], "x": [5.0, 1.0, 5.0],
    ...                   "y": [9.0, 2.0, 9.0]})
    >>> canonical_ids(t)["particle"].tolist()
    [1, 0, 1]
    """
    if tracks.empty:
        return tracks.astype({"particle": np.int64})
    first = tracks.sort_values(["frame", "y", "x"], kind="stable").drop_duplicates("particle")
    relabel = pd.Series(np.arange(len(first), dtype=np.int64), index=first["particle"].to_numpy())
    return tracks.assign(particle=relabel.loc[tracks["particle"].to_numpy()].to_numpy())


def _run_task(task: _Task) -> _Result:
    """Detect and link one chunk (a module function: it runs in worker processes and Ray tasks)."""
    t0 = time.perf_counter()
    found, numbers = [], []
    for k, frame in enumerate(_frames_of(task)):
        one: Any = (  # a table, or a mapping of arrays
            detect(frame, task.detector, template=task.template)
            if isinstance(task.detector, DetectorSpec)
            else task.detector(frame)
        )
        x, y = np.asarray(one["x"], np.float64), np.asarray(one["y"], np.float64)
        r = np.asarray(one["r"], np.float64) if "r" in one else np.full(x.size, np.nan)
        found.append(np.column_stack([x, y, r]))
        numbers.append(np.full(x.size, task.first + 1 + k, np.int64))
    xyr = np.concatenate(found) if found else np.zeros((0, 3))
    table = {"frame": np.concatenate(numbers) if numbers else np.zeros(0, np.int64)}
    det = checked_detections(pd.DataFrame({**table, "x": xyr[:, 0], "y": xyr[:, 1], "r": xyr[:, 2]}))
    t1 = time.perf_counter()
    tracks = None
    if task.link:
        local = det.assign(frame=det["frame"] - task.first)  # the linkers number frames from 1
        n = task.stop - task.first
        if len(local):
            linked, _ = run_tracker(local, task.tracker, n_frames=n)
        else:
            linked = pd.DataFrame({"frame": [], "particle": [], "x": [], "y": []})
        linked = linked[["frame", "particle", "x", "y"]].astype(
            {"frame": np.int64, "particle": np.int64, "x": np.float64, "y": np.float64}
        )
        tracks = canonical_ids(linked.assign(frame=linked["frame"] + task.first))
    worker = f"{socket.gethostname()}:{os.getpid()}"
    return _Result(task, det, tracks, t1 - t0, time.perf_counter() - t1, worker)


class _Serial:
    """Runs each task when its result is asked for: one chunk in memory at a time."""

    def submit(self, task: _Task) -> _Task:
        return task

    def result(self, handle: Any) -> _Result:
        return _run_task(handle)

    def close(self) -> None:
        return None


class _Pool:
    """A local process pool (:func:`~workbench.tracking.pools.process_context`: fork or a fork server)."""

    def __init__(self, workers: int) -> None:
        ctx = process_context("workbench.tracking.chunks")
        self.pool = ProcessPoolExecutor(max_workers=workers, mp_context=ctx)

    def submit(self, task: _Task) -> Future:
        return self.pool.submit(_run_task, task)

    def result(self, handle: Any) -> _Result:
        return handle.result()

    def close(self) -> None:
        self.pool.shutdown(wait=True, cancel_futures=True)


class _Ray:
    """Ray tasks, one CPU each, on the cluster ``ray.init`` finds (``RAY_ADDRESS``), else a local Ray."""

    def __init__(self, workers: int) -> None:
        try:
            ray = importlib.import_module("ray")
        except ImportError as exc:
            raise ConfigError(RAY_MISSING) from exc
        self.ray = ray
        if not ray.is_initialized():
            ray.init(include_dashboard=False, log_to_driver=False)
        self.remote = ray.remote(num_cpus=1)(_run_task)

    def submit(self, task: _Task) -> Any:
        return self.remote.remote(task)

    def result(self, handle: Any) -> _Result:
        return self.ray.get(handle)

    def close(self) -> None:
        return None


class _Runner(Protocol):
    """Where the tasks run: submit one, get its result (in submission order), close."""

    def submit(self, task: _Task) -> Any: ...

    def result(self, handle: Any) -> _Result: ...

    def close(self) -> None: ...


def _runner(spec: ChunkSpec) -> _Runner:
    if spec.backend == "process":
        return _Pool(spec.workers)
    if spec.backend == "ray":
        return _Ray(spec.workers)
    return _Serial()


# --------------------------------------------------------------------------------------- the run


@dataclass
class ChunkRun:
    """What :func:`track_in_chunks` did: the counts, the chunks and joins, the times.

    Parameters
    ----------
    n_frames, n_rows, n_tracks : int
        Frames of the recording, rows of ``tracks.csv``, particles.
    features_per_frame : ndarray of int
        Detections in each frame (frame 1 first).
    linking : str
        ``"chunked"`` (each chunk linked and joined) or ``"one pass"`` (detected in chunks,
        linked in one pass: a linker with unbounded state).
    markov_frames : int or None
        The linker's ``K`` (:func:`linker_state`).
    chunks : int
        Chunks of the recording.
    reruns : int
        Chunks run again with a longer overlap.
    frames_processed : int
        Frames the tasks detected (the overlaps and reruns included).
    wall_s, detect_s, link_s, join_s : float
        The run's wall time, the tasks' seconds detecting and linking (summed over the
        tasks), and the joining and writing here (s).
    workers : int
        Tasks run at once.
    backend : str
        Where they ran.
    worker_ids : list of str
        The processes that ran tasks (``host:pid``).
    notes : list of str
        The lines printed: the linking mode, every rerun.

    Examples
    --------
    >>> from workbench.tracking.chunks import ChunkRun
    >>> run = ChunkRun(n_frames=2000, chunks=4, frames_processed=2048, wall_s=10.0, detect_s=9.0,
    ...                link_s=1.0, workers=2, backend="process")
    >>> record = run.record()
    >>> record["frames_per_s"], record["frames_per_s_per_worker"], record["task_frames_per_s"]
    (200.0, 100.0, 204.8)
    """

    n_frames: int
    n_rows: int = 0
    n_tracks: int = 0
    features_per_frame: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int64))
    linking: str = "chunked"
    markov_frames: int | None = None
    chunks: int = 0
    reruns: int = 0
    frames_processed: int = 0
    wall_s: float = 0.0
    detect_s: float = 0.0
    link_s: float = 0.0
    join_s: float = 0.0
    workers: int = 1
    backend: str = "serial"
    worker_ids: list[str] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)

    def record(self) -> dict[str, Any]:
        """Return the run for ``run.json``: chunks, reruns, times and throughput (frames/s, per worker).

        ``frames_per_s`` is the recording's frames over the wall time; ``..._per_worker``
        that over the workers; ``task_frames_per_s`` the frames the tasks processed
        (overlaps included) over their summed seconds: one worker's own speed.

        Returns
        -------
        dict
            ``linking``, ``markov_frames``, ``chunks``, ``reruns``, ``backend``, ``workers``,
            ``worker_processes``, ``frames``, ``frames_processed``, the times (s) and the
            throughputs (frames/s).

        Examples
        --------
        >>> from workbench.tracking.chunks import ChunkRun
        >>> ChunkRun(n_frames=100, wall_s=2.0).record()["frames_per_s"]
        50.0
        """
        fps = self.n_frames / self.wall_s if self.wall_s > 0 else math.nan
        busy = self.detect_s + self.link_s
        return {
            "linking": self.linking,
            "markov_frames": self.markov_frames,
            "chunks": self.chunks,
            "reruns": self.reruns,
            "backend": self.backend,
            "workers": self.workers,
            "worker_processes": len(set(self.worker_ids)),
            "frames": self.n_frames,
            "frames_processed": self.frames_processed,
            "wall_s": round(self.wall_s, 4),
            "detect_s": round(self.detect_s, 4),
            "link_s": round(self.link_s, 4),
            "join_s": round(self.join_s, 4),
            "frames_per_s": round(fps, 3),
            "frames_per_s_per_worker": round(fps / self.workers, 3),
            "task_frames_per_s": round(self.frames_processed / busy, 3) if busy > 0 else None,
        }


def tracks_csv_table(tracks: pd.DataFrame, pixel_um: tuple[float, float] | None) -> pd.DataFrame:
    """Return tracks as ``tracks.csv`` holds them: frame, particle, x, y (px), x_um, y_um, by frame.

    Parameters
    ----------
    tracks : DataFrame
        ``frame`` (from 1), ``particle``, ``x``, ``y`` (px).
    pixel_um : (float, float) or None
        Pixel size, um per px (x, y); None leaves ``x_um`` and ``y_um`` empty (NaN).

    Returns
    -------
    DataFrame
        Columns :data:`TRACKS_CSV_COLUMNS`, sorted by frame then particle.

    Examples
    --------
    >>> import pandas as pd
    >>> from workbench.tracking.chunks import tracks_csv_table
    >>> t = pd.DataFrame({"frame": [2, 1], "particle": [0, 0], "x": [4.0, 3.0], "y": [1.0, 1.0]})
    >>> tracks_csv_table(t, (0.5, 0.5)).to_numpy().tolist()
    [[1.0, 0.0, 3.0, 1.0, 1.5, 0.5], [2.0, 0.0, 4.0, 1.0, 2.0, 0.5]]
    """
    px_x, px_y = pixel_um if pixel_um is not None else (math.nan, math.nan)
    out = tracks[["frame", "particle", "x", "y"]].astype(
        {"frame": np.int64, "particle": np.int64, "x": np.float64, "y": np.float64}
    )
    out = out.sort_values(["frame", "particle"], kind="stable").reset_index(drop=True)
    return out.assign(x_um=out["x"] * px_x, y_um=out["y"] * px_y)


class _Join:
    """The tracks joined so far: the last ``keep`` frames of them, the next id, the file written."""

    def __init__(self, fh: TextIO, pixel_um: tuple[float, float] | None, keep: int) -> None:
        self.fh = fh
        self.pixel_um = pixel_um
        self.keep = keep
        self.tail = pd.DataFrame({"frame": [], "particle": [], "x": [], "y": []})
        self.next_id = 0
        self.rows = 0
        tracks_csv_table(self.tail, pixel_um).to_csv(fh, index=False, lineterminator="\n")

    def write(self, rows: pd.DataFrame, last_frame: int) -> None:
        table = tracks_csv_table(rows, self.pixel_um)
        table.to_csv(self.fh, index=False, header=False, lineterminator="\n")
        self.rows += len(table)
        if len(table):
            self.next_id = max(self.next_id, int(table["particle"].max()) + 1)
        tail = pd.concat([self.tail, rows[["frame", "particle", "x", "y"]]], ignore_index=True)
        self.tail = tail[tail["frame"] > last_frame - self.keep]

    def ids_from(self, run: pd.DataFrame, first: int, start: int, k: int) -> dict[int, int] | None:
        """Map a chunk's particles onto the joined ids; None when the two never agree ``k`` frames.

        ``run`` holds the chunk's tracks, linked from frame ``first`` (from 1). From the
        first frame ``g`` (in the tail and in the run, ``start - g >= k``) after which both
        link the detections alike up to the chunk's ``start``, each particle of the run seen
        there is the joined track it shares a detection with.
        """
        keys = ["frame", "x", "y"]
        lo = max(first, start - self.keep, 1)
        window = run[(run["frame"] >= lo) & (run["frame"] < start)]
        tail = self.tail[self.tail["frame"] >= lo]
        both = tail.merge(window, on=keys, how="outer", suffixes=("_a", "_b"), indicator=True)
        frame = both["frame"].to_numpy()
        for g in range(lo, start - k + 1):
            sub = both[frame >= g]
            if (sub["_merge"] != "both").any():
                continue
            pairs = sub[["particle_a", "particle_b"]].drop_duplicates()
            if pairs["particle_a"].is_unique and pairs["particle_b"].is_unique:
                b, a = pairs["particle_b"].to_numpy(np.int64), pairs["particle_a"].to_numpy(np.int64)
                return dict(zip(b.tolist(), a.tolist(), strict=True))
        return None


def track_in_chunks(
    frames: np.ndarray | SequenceFrames,
    detector: DetectorSpec | Callable[[np.ndarray], Mapping[str, Any]],
    tracker: TrackerSpec,
    spec: ChunkSpec | None = None,
    *,
    out: str | Path,
    pixel_um: tuple[float, float] | None = None,
    bar: Bar | None = None,
    echo: Callable[[str], None] | None = None,
) -> ChunkRun:
    """Detect and link a recording chunk by chunk, writing ``tracks.csv`` as the chunks are joined.

    Parameters
    ----------
    frames : ndarray, shape (n, H, W), or SequenceFrames
        The recording; a :class:`~workbench.io.sequences.SequenceFrames` is read a chunk
        at a time (:meth:`~workbench.io.sequences.SequenceFrames.read_range`), in the
        workers when they run elsewhere.
    detector : DetectorSpec or callable
        The detector, resolved (not ``"auto"``; ``zncc`` learns its template from frame 1),
        or a function of one frame returning its detections (a table or a mapping of
        arrays ``x``, ``y``, optionally ``r``; px): a module-level one, for the process and
        Ray backends.
    tracker : TrackerSpec
        The linker.
    spec : ChunkSpec, optional
        Chunk length, overlap, workers, backend (the defaults by default).
    out : str or Path
        The ``tracks.csv`` to write (frame, particle, x, y, x_um, y_um; by frame, then particle).
    pixel_um : (float, float), optional
        Pixel size, um per px (x, y), for ``x_um`` and ``y_um`` (empty without).
    bar : Bar, optional
        A progress bar of the recording's frames, moved as each chunk is joined.
    echo : callable, optional
        Called with each line of :attr:`ChunkRun.notes` as it happens (e.g. ``print``).

    Returns
    -------
    ChunkRun
        The counts, chunks, reruns, times and notes.

    Raises
    ------
    ConfigError
        A ``"auto"`` detector, an overlap shorter than the linker's ``K``, or backend
        ``"ray"`` without Ray.
    TrackerFailedError, MissingPeerError
        As :func:`~workbench.tracking.linking.run_tracker`.

    References
    ----------
    D. B. Allan et al., trackpy (``link`` with ``memory``); J. C. Crocker and D. G. Grier,
    J. Colloid Interface Sci. 179:298, 1996.

    Examples
    --------
    >>> import tempfile
    >>> from pathlib import Path
    >>> import numpy as np
    >>> from workbench.tracking import DetectorSpec, TrackerSpec
    >>> from workbench.tracking.chunks import ChunkSpec, track_in_chunks
    >>> yy, xx = np.mgrid[0:40, 0:40]
    >>> frames = np.stack([np.exp(-((xx - 10 - k) ** 2 + (yy - 20) ** 2) / 4.0) for k in range(12)])
    >>> out = Path(tempfile.mkdtemp()) / "tracks.csv"
    >>> run = track_in_chunks(frames, DetectorSpec(kind="spots", radius_px=(3.0, 3.0)),
    ...                       TrackerSpec(kind="nearest", search_radius_px=3.0),
    ...                       ChunkSpec(chunk_frames=5, overlap_frames=2), out=out)
    >>> run.chunks, run.n_tracks, run.n_rows
    (3, 1, 12)
    >>> out.read_text().splitlines()[:2]
    ['frame,particle,x,y,x_um,y_um', '1,0,10.0,20.0,,']
    """
    spec = spec or ChunkSpec()
    if isinstance(detector, DetectorSpec) and detector.kind == "auto":
        raise ConfigError(
            "the detector must be resolved before the chunks run (workbench.tracking.spots.resolve)"
        )
    start_clock = time.perf_counter()
    n = len(frames)
    k, why = linker_state(tracker)
    run = ChunkRun(n_frames=n, markov_frames=k, workers=spec.workers, backend=spec.backend)
    run.features_per_frame = np.zeros(n, np.int64)
    chunked = k is not None
    markov = k if k is not None else 0
    first_overlap = spec.overlap_frames if spec.overlap_frames is not None else max(2 * markov, 1)
    if k is not None and first_overlap < k:
        raise ConfigError(
            f"overlap_frames {first_overlap} is shorter than the {k} frames the join needs ({why})"
        )
    if not chunked:
        run.linking = "one pass"
        note = f"linking in one pass after the chunked detection: {why}"
        run.notes.append(note)
        if echo is not None:
            echo(note)
    template = None
    if isinstance(detector, DetectorSpec) and detector.kind == "zncc" and n:
        template = bead_template(frames[0], detector)
    bounds = [(s, min(s + spec.chunk_frames, n)) for s in range(0, n, spec.chunk_frames)]
    run.chunks = len(bounds)

    def task(index: int, overlap: int) -> _Task:
        start, stop = bounds[index]
        first = max(0, start - overlap) if chunked else start
        held = frames if isinstance(frames, SequenceFrames) else np.asarray(frames[first:stop])
        return _Task(index, first, start, stop, held, detector, template, tracker, chunked)

    runner: _Runner = _runner(spec)
    detections: list[pd.DataFrame] = []
    try:
        with open(out, "w", encoding="utf-8", newline="") as fh:
            join = _Join(fh, pixel_um, first_overlap)
            pending: deque[Any] = deque()
            submitted = 0
            for index in range(len(bounds)):
                while submitted < len(bounds) and len(pending) < spec.workers + 1:
                    pending.append(runner.submit(task(submitted, first_overlap)))
                    submitted += 1
                result = runner.result(pending.popleft())
                overlap, mapped = first_overlap, None
                while True:
                    _account(run, result)
                    if not chunked:
                        break
                    assert result.tracks is not None
                    mapped = _joined(join, result, markov)
                    if mapped is not None:
                        break
                    overlap *= 2
                    start, stop = bounds[index]
                    note = (
                        f"chunk {index + 1} (frames {start + 1}-{stop}): its run and the tracks before it "
                        f"do not agree within its overlap; run again from frame {max(0, start - overlap) + 1}"
                    )
                    run.notes.append(note)
                    run.reruns += 1
                    if echo is not None:
                        echo(note)
                    result = runner.result(runner.submit(task(index, overlap)))
                t0 = time.perf_counter()
                start, stop = result.task.start, result.task.stop
                det = result.detections
                counts = det["frame"].to_numpy()
                counts = counts[(counts > start) & (counts <= stop)]
                run.features_per_frame += np.bincount(counts - 1, minlength=n)[:n]
                if mapped is not None:
                    join.write(mapped, stop)
                else:
                    detections.append(det)
                run.join_s += time.perf_counter() - t0
                if bar is not None:
                    bar.advance(stop - start)
            if not chunked:
                t0 = time.perf_counter()
                run.n_tracks, run.n_rows = _one_pass(join, detections, frames, tracker, n)
                run.link_s += time.perf_counter() - t0
            else:
                run.n_tracks, run.n_rows = join.next_id, join.rows
    finally:
        runner.close()
    run.wall_s = time.perf_counter() - start_clock
    return run


def _account(run: ChunkRun, result: _Result) -> None:
    run.frames_processed += result.task.stop - result.task.first
    run.detect_s += result.detect_s
    run.link_s += result.link_s
    run.worker_ids.append(result.worker)


def _joined(join: _Join, result: _Result, k: int) -> pd.DataFrame | None:
    """Return the chunk's rows from its first frame on, with the joined ids; None if the runs disagree."""
    tracks = result.tracks
    assert tracks is not None
    start = result.task.start + 1  # the chunk's first frame, from 1
    if result.task.first == 0:  # linked from the recording's first frame: one pass, its ids are final
        return tracks[tracks["frame"] >= start]
    ids = join.ids_from(tracks, result.task.first + 1, start, k)
    if ids is None:
        return None
    rows = tracks[tracks["frame"] >= start]
    known = rows["particle"].isin(list(ids))
    new = rows.loc[~known].sort_values(["frame", "y", "x"], kind="stable").drop_duplicates("particle")
    fresh = dict(zip(new["particle"], range(join.next_id, join.next_id + len(new)), strict=True))
    mapping = {**ids, **fresh}
    return rows.assign(particle=rows["particle"].map(mapping).astype(np.int64))


def _one_pass(
    join: _Join,
    detections: list[pd.DataFrame],
    frames: np.ndarray | SequenceFrames,
    tracker: TrackerSpec,
    n: int,
) -> tuple[int, int]:
    """Link every chunk's detections in one pass (a linker with unbounded state); write them."""
    det = (
        pd.concat(detections, ignore_index=True) if detections else pd.DataFrame(columns=["frame", "x", "y"])
    )
    if len(det):
        tracks, _ = run_tracker(det, tracker, frames=frames, n_frames=n)
    else:
        tracks = pd.DataFrame({"frame": [], "particle": [], "x": [], "y": []})
    join.write(tracks, n)
    return int(tracks["particle"].nunique()) if len(tracks) else 0, join.rows
