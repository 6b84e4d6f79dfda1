"""Bead detection: one call, :func:`detect`, for the detector a :class:`DetectorSpec` names.

Section 4.2 of the paper finds particle centroids with the circular Hough
transform (Duda & Hart 1972) after edge detection. A Hough centre is quantised
to the accumulator grid (about 0.4 px RMS: sqrt(2 / 12) for a uniform error in
[-0.5, 0.5] px per axis), so every
centre is refined before use: :func:`refine_centres` takes the contrast-weighted
centroid of the bead (|I - background| over a disk slightly larger than the
bead, background from the surrounding annulus), iterated; the contrast of a
brightfield bead (dark rim, bright centre) is symmetric about its centre, so
the weighted centroid is unbiased.

Outputs are tables with columns ``x, y, r`` (px; x = column, y = row, origin
at the centre of pixel (0, 0)).

The detectors live in their own modules: the refined circular Hough transform
(:mod:`workbench.tracking.hough`), Canny contours (:mod:`workbench.tracking.contours`),
the contrast centroid (:mod:`workbench.tracking.centroid`), ZNCC template matching
(:mod:`workbench.tracking.zncc_detect`) and small spots (:mod:`workbench.tracking.spots`);
this module gives their names as it always has.
"""

from __future__ import annotations

import os
from collections import deque
from collections.abc import Iterable, Iterator
from concurrent.futures import Executor, Future

import numpy as np
import pandas as pd
from numpy.typing import ArrayLike

from workbench.errors import ConfigError
from workbench.tracking.centroid import refine_centres
from workbench.tracking.contours import detect_edges
from workbench.tracking.detectors import COLUMNS, DETECTORS, REFINEMENTS, DetectorSpec, radius_mismatch
from workbench.tracking.hough import detect_hough
from workbench.tracking.pools import POOLS, checked_pool, executor
from workbench.tracking.spots import POLARITIES, locate_spots, resolve
from workbench.tracking.zncc_detect import bead_template, detect_zncc

__all__ = [
    "COLUMNS",
    "DETECTORS",
    "POLARITIES",
    "POOLS",
    "REFINEMENTS",
    "DetectorSpec",
    "bead_template",
    "detect",
    "detect_edges",
    "detect_frames",
    "detect_hough",
    "detect_zncc",
    "joined_by_frame",
    "radius_mismatch",
    "refine_centres",
    "worker_count",
]

#: Frames read ahead of the oldest one not yet detected, per worker thread of :func:`detect_frames`.
FRAMES_IN_FLIGHT_PER_WORKER = 2


def detect(
    image: ArrayLike, spec: DetectorSpec | None = None, *, template: ArrayLike | None = None
) -> pd.DataFrame:
    """Detect beads in one frame with the detector ``spec.kind`` (``zncc`` needs a bead ``template``).

    ``kind="auto"`` chooses from this frame alone (:func:`~workbench.tracking.spots.resolve`);
    a recording is better served by choosing once from its first frames.
    """
    spec = spec or DetectorSpec()
    if spec.kind == "auto":
        spec = resolve(spec, image)[0]
    if spec.kind == "spots":
        return locate_spots(image, radius_px=spec.radius_px[1], polarity=spec.polarity, min_snr=spec.min_snr)[
            ["x", "y", "r"]
        ]
    if spec.kind == "hough":
        return detect_hough(image, spec)
    if spec.kind == "edges":
        return detect_edges(image, spec)
    if template is None:
        raise ConfigError("detector 'zncc' needs a bead template (workbench.tracking.detect.bead_template)")
    return detect_zncc(image, template, spec)


def worker_count(workers: int) -> int:
    """Return the threads ``workers`` asks for: itself when >= 1, one per core this process may use when -1.

    Parameters
    ----------
    workers : int
        Threads asked for: a whole number >= 1, or -1 for one per core.

    Returns
    -------
    int
        The number of threads (>= 1).

    Raises
    ------
    ConfigError
        ``workers`` neither a whole number >= 1 nor -1.

    Examples
    --------
    >>> worker_count(2)
    2
    >>> worker_count(-1) >= 1
    True
    """
    whole = isinstance(workers, int | np.integer) and not isinstance(workers, bool)
    if not whole or not (workers >= 1 or workers == -1):
        raise ConfigError(f"workers {workers!r} must be a whole number >= 1, or -1 for one per core")
    if workers == -1:
        return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1
    return int(workers)


def detect_frames(
    frames: Iterable[ArrayLike],
    spec: DetectorSpec | None = None,
    *,
    template: ArrayLike | None = None,
    workers: int = 1,
    pool: str = "threads",
) -> Iterator[pd.DataFrame]:
    """Return :func:`detect`'s tables of the frames, in frame order, ``workers`` frames detected at a time.

    Each frame is detected on its own, so the tables are those of one :func:`detect` call
    per frame whatever ``workers`` and ``pool``. With more than one worker the frames go to
    a pool of threads (OpenCV and numpy's array work release the GIL, but not the Python
    between them, so two threads detect well under twice as fast as one) or of worker
    processes (no shared GIL; each frame is sent to its worker, and the pool takes a
    moment to start: worth it for a recording of hundreds of frames or more). ``frames``
    is read in this thread, in order, at most :data:`FRAMES_IN_FLIGHT_PER_WORKER` frames a
    worker ahead of the oldest table not yet yielded, so a recording streamed from disk
    stays streamed. OpenCV's own thread count (``cv2.setNumThreads``) is left as the
    caller set it in threads, and forked worker processes inherit it; a fork server's
    workers (:func:`workbench.tracking.pools.process_context`) start with OpenCV's default.

    Parameters
    ----------
    frames : iterable of array_like, each (H, W)
        The frames, frame 1 first: an (n, H, W) array, a list, or frames streamed from a file.
    spec : DetectorSpec, optional
        The detector (default :class:`DetectorSpec`).
    template : array_like, optional
        The bead template of a ``zncc`` detector.
    workers : int
        Frames detected at once (1: one frame after the other in this thread; -1: one per
        core, :func:`worker_count`).
    pool : {"threads", "processes"}
        Where more than one worker detects: threads of this process (default) or worker
        processes (:func:`workbench.tracking.pools.executor`).

    Returns
    -------
    iterator of DataFrame
        Columns ``x, y, r`` (px) of each frame's beads, frame 1 first.

    Raises
    ------
    ConfigError
        ``workers`` out of range, an unknown ``pool``, or what :func:`detect` refuses (the
        first failing frame's).

    Examples
    --------
    >>> import numpy as np
    >>> frames = np.zeros((3, 64, 64))
    >>> [len(t) for t in detect_frames(frames, workers=2)]
    [0, 0, 0]
    """
    n = worker_count(workers)  # refused here, before a frame is read
    checked_pool(pool)
    if n == 1:
        return (detect(frame, spec, template=template) for frame in frames)
    return _detected_on_pool(frames, spec, template, n, pool)


def _detected_on_pool(
    frames: Iterable[ArrayLike], spec: DetectorSpec | None, template: ArrayLike | None, n: int, pool: str
) -> Iterator[pd.DataFrame]:
    """:func:`detect_frames` on ``n`` threads or processes, a bounded number of frames in flight."""
    workers: Executor = executor(pool, n, __name__)
    pending: deque[Future[pd.DataFrame]] = deque()
    try:
        for frame in frames:
            pending.append(workers.submit(detect, np.asarray(frame), spec, template=template))
            if len(pending) >= FRAMES_IN_FLIGHT_PER_WORKER * n:
                yield pending.popleft().result()
        while pending:
            yield pending.popleft().result()
    finally:
        for future in pending:  # a failed frame or a caller that stopped early: no more work
            future.cancel()
        workers.shutdown(wait=True)


def joined_by_frame(tables: Iterable[pd.DataFrame]) -> pd.DataFrame:
    """Return the tables of frames 1, 2, ... as one, indexed from 0, with an int64 ``frame`` column last.

    The value of ``pd.concat([t.assign(frame=k) for k, t in enumerate(tables, 1)], ignore_index=True)``
    with one column added once instead of a copy of every table.

    Parameters
    ----------
    tables : iterable of DataFrame
        One table a frame, frame 1 first, with the same columns (e.g. :func:`detect_frames`'s).

    Returns
    -------
    DataFrame
        The rows of every table in frame order, then ``frame`` (numbered from 1).

    Examples
    --------
    >>> import pandas as pd
    >>> t = pd.DataFrame({"x": [1.0, 2.0]})
    >>> joined_by_frame([t, t.iloc[:0], t.iloc[:1]])["frame"].tolist()
    [1, 1, 3]
    """
    parts = list(tables)
    out = pd.concat(parts, ignore_index=True)
    out["frame"] = np.repeat(np.arange(1, len(parts) + 1, dtype=np.int64), [len(t) for t in parts])
    return out
