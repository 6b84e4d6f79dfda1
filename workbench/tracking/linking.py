"""Linkers behind one interface: detections (and frames) in, a tracks table out.

Every tracker takes a detections table (``frame`` from 1, ``x``, ``y``, and
``r`` when known; px) and, if it needs pixels, the frames; it returns a tracks
table ``frame, particle, x, y`` (px), one row per located particle per frame.
A track that cannot be continued ends; a new detection starts a new track: a
lost particle is never silently joined to another bead.

Trackers
--------
``nearest``
    One-to-one nearest neighbour (``linear_sum_assignment`` on distances)
    within ``search_radius_px`` of the last position (or of the position
    predicted from the track's own last velocity, ``predict="track"``).
``pcss``
    PCSS (Eqs. 10-11, :mod:`workbench.tracking.pcss`): candidates within
    ``search_radius_px``, one-to-one assignment maximising the normalised
    similarity; a pair is accepted when its similarity exceeds ``rho`` and i
    has at least ``min_neighbours`` neighbours. The rest fall back to the
    nearest free detection within ``fallback_radius_px`` of the position
    predicted by the flow of the accepted pairs (an affine displacement field
    fitted to them: exact for drift, rotation and shear; else their median
    displacement; else the track's last velocity).
``enhanced_pcss``
    The paper's Figure 10: as ``pcss``, but the fallback locates the particle
    by ZNCC template matching (Eqs. 12-13, coarse to fine, sub-pixel) around
    the predicted position, then takes the refined Hough centre found there
    (or refines the match itself by the contrast centroid); a template scoring
    below ``min_zncc`` falls back to the nearest free detection, as ``pcss``. Departure from
    the paper: the prediction comes from the accepted PCSS matches of the same
    frame pair (the paper searched around the previous position); neither
    version is told the drift.
``trackpy``
    ``trackpy.link`` as it is, optionally with its drift predictor
    (``trackpy.predict.DriftPredict``) or its nearest-velocity predictor.
``laptrack``
    laptrack's LAP linking (Jaqaman et al. 2008) as it is: frame-to-frame
    assignment on squared distances up to ``search_radius_px``, then, with
    ``laptrack_gap_frames`` > 0, gap closing over that many missing frames
    (no splitting or merging; no predictor: its radius must cover the drift).
``lap``
    The workbench's online linear-assignment linker for diffusion
    (:class:`~workbench.tracking.lap.LapLinker`): frame by frame, one-to-one
    assignment of minimum total squared distance on each connected component of
    the candidates within ``search_radius_px``, gap closing over
    ``lap_memory_frames`` frames with the radius grown by ``sqrt(g + 1)``, bounded
    state.

A peer (trackpy, laptrack) that fails on the data raises
:class:`TrackerFailedError` with its reason; one that is not installed,
:class:`MissingPeerError`.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from workbench.errors import ConfigError
from workbench.io.sequences import SequenceFrames
from workbench.tracking.engine import as_frames, link_frame_to_frame
from workbench.tracking.lap import link_lap
from workbench.tracking.peers import link_laptrack, link_trackpy

# The names this module has always given: the spec, the checks of a tracker's reach.
from workbench.tracking.reach import PAPER_DRIFT_MM_S, measured_step_px, reach_mm_s, reach_warning
from workbench.tracking.trackers import (
    PEER_KINDS,
    PREDICTORS,
    TRACK_COLUMNS,
    TRACKER_KINDS,
    TRACKPY_PREDICTORS,
    MissingPeerError,
    TrackerFailedError,
    TrackerSpec,
    checked_detections,
)

__all__ = [
    "PAPER_DRIFT_MM_S",
    "PEER_KINDS",
    "PREDICTORS",
    "TRACKER_KINDS",
    "TRACKPY_PREDICTORS",
    "TRACK_COLUMNS",
    "MissingPeerError",
    "TrackerFailedError",
    "TrackerSpec",
    "checked_detections",
    "measured_step_px",
    "reach_mm_s",
    "reach_warning",
    "run_tracker",
]


def run_tracker(
    detections: pd.DataFrame,
    spec: TrackerSpec,
    *,
    frames: np.ndarray | SequenceFrames | None = None,
    n_frames: int | None = None,
) -> tuple[pd.DataFrame, dict[str, int]]:
    """Run the tracker ``spec`` on a detections table: its tracks and its counters.

    The engine behind :func:`workbench.tracking.link`, which chooses the tracker when
    none is given, takes ``x_px``/``y_px`` tables, keeps the features' other columns and
    puts the counters in ``attrs``; this function runs one given tracker on ``x``, ``y``
    and returns both apart, for callers that link many times with one spec.

    Parameters
    ----------
    detections : DataFrame
        ``frame`` (from 1), ``x``, ``y`` (px), optionally ``r``.
    spec : TrackerSpec
    frames : ndarray, shape (n, H, W), or SequenceFrames, optional
        The frames (needed by ``enhanced_pcss`` for template matching); the linker
        reads them in frame order, so a streamed recording is read once through.
    n_frames : int, optional
        Number of frames (default: the frames' count, else the last detection frame).

    Returns
    -------
    (tracks, stats)
        Tracks ``frame, particle, x, y`` sorted by particle then frame, and
        counters (PCSS acceptances, fallbacks tried and found, tracks ended).

    Raises
    ------
    ConfigError
        Detections without frame/x/y, or ``enhanced_pcss`` without frames.
    MissingPeerError
        ``trackpy`` or ``laptrack`` selected but not installed.
    TrackerFailedError
        A peer gave up on the data (trackpy's oversized subnetwork or its drift
        predictor's non-finite data, an error of laptrack's), with its reason.

    References
    ----------
    R.-J. Chang and Y.-C. Chien, Actuators 7(2):27, 2018, Eqs. 10-13 and Figure 10;
    D. B. Allan et al., trackpy; J. Jaqaman et al., Nat. Methods 5:695, 2008 (laptrack's LAP).

    Examples
    --------
    >>> import pandas as pd
    >>> from workbench.tracking.linking import TrackerSpec, run_tracker
    >>> det = pd.DataFrame({"frame": [1, 1, 2, 2], "x": [10.0, 50.0, 12.0, 51.0],
    ...                     "y": [10.0, 40.0, 11.0, 42.0]})
    >>> tracks, stats = run_tracker(det, TrackerSpec(kind="nearest"))
    >>> tracks["particle"].tolist(), stats["tracks_ended"]
    ([0, 0, 1, 1], 0)
    """
    det = checked_detections(detections)
    if frames is not None:
        frames = as_frames(frames)
    if n_frames is None:
        n_frames = frames.shape[0] if frames is not None else (int(det["frame"].max()) if len(det) else 0)
    if spec.kind == "trackpy":
        return link_trackpy(det, spec), {}
    if spec.kind == "laptrack":
        return link_laptrack(det, spec, n_frames), {}
    if spec.kind == "lap":
        return link_lap(det, spec), {}
    if spec.kind == "enhanced_pcss" and frames is None:
        raise ConfigError("tracker 'enhanced_pcss' needs the frames for template matching; pass frames=")
    return link_frame_to_frame(det, spec, frames, n_frames)
