"""The trackers' parameters and failures: :class:`TrackerSpec`, the peers' errors, the detections table.

What every linker of :mod:`workbench.tracking.linking` takes: the tracker and its
parameters (px, deg, frames), the detections table it reads (``frame`` from 1, ``x``,
``y``, ``r``; :func:`checked_detections`), and the errors a peer (trackpy, laptrack)
raises when it is missing or fails.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from workbench.errors import ConfigError, WorkbenchError
from workbench.tracking.columns import with_plain_names
from workbench.tracking.pcss import PatternSpec

__all__ = [
    "PEER_KINDS",
    "TRACKER_KINDS",
    "TRACKPY_LINK_STRATEGIES",
    "TRACK_COLUMNS",
    "MissingPeerError",
    "TrackerFailedError",
    "TrackerSpec",
    "checked_detections",
]

TRACKER_KINDS = ("nearest", "pcss", "enhanced_pcss", "trackpy", "laptrack", "lap")
#: The trackers that are other packages (optional extras).
PEER_KINDS = ("trackpy", "laptrack")
PREDICTORS = ("none", "track")
TRACKPY_PREDICTORS = ("none", "drift", "nearest_velocity")
#: trackpy's subnetwork solvers (``link_strategy``): "recursive" is what trackpy runs without numba.
TRACKPY_LINK_STRATEGIES = ("recursive", "nonrecursive", "numba", "hybrid", "drop")
TRACK_COLUMNS = ["frame", "particle", "x", "y"]


class MissingPeerError(WorkbenchError, ImportError):
    """A peer tracker's package is not installed (trackpy or laptrack, as ``kind``).

    An :class:`ImportError` too, so ``except ImportError`` catches it.

    References
    ----------
    trackpy, the Python implementation of J. C. Crocker and D. G. Grier, J. Colloid
    Interface Sci. 179:298, 1996.

    Examples
    --------
    >>> from workbench.tracking import MissingPeerError
    >>> issubclass(MissingPeerError, ImportError)
    True
    """


class TrackerFailedError(WorkbenchError, RuntimeError):
    """A tracker could not link a sequence (trackpy's oversized subnetworks, a peer's own error).

    References
    ----------
    J. C. Crocker and D. G. Grier, J. Colloid Interface Sci. 179:298, 1996 (the
    subnetworks of the linking problem that trackpy solves exactly).

    Examples
    --------
    >>> from workbench.tracking import TrackerFailedError
    >>> issubclass(TrackerFailedError, RuntimeError)
    True
    """


@dataclass(frozen=True)
class TrackerSpec:
    """A tracker and its parameters (px, deg, frames). See the module docstring.

    Parameters
    ----------
    kind : str
        One of ``TRACKER_KINDS``.
    search_radius_px : float
        Candidate search radius around the last (or predicted) position; must
        cover the largest expected displacement per frame (24.1 px at the
        paper's drift; the default 70 px covers 1.5 mm/s = 60 px). Separate
        from the PCSS pattern radius R.
    predict : str
        ``"none"`` or ``"track"`` (search around last position + last velocity;
        Shindler et al. 2010's prediction from past frames).
    pattern : PatternSpec
        PCSS pattern options (R or k nearest, eps_r, eps_theta, normalisation).
    rho : float
        Acceptance threshold of the normalised similarity (the paper: 0.7).
    min_neighbours : int
        Fewer neighbours than this: S means nothing, go to the fallback.
    fallback_radius_px : float
        Search radius of the fallback around the predicted position (px).
    template_half_px : int
        Half-size of the particle template (px); the template is
        ``2 h + 1`` square, cut around the particle when its track starts.
    template_update : str
        ``"first"`` (keep the first template) or ``"last"`` (re-cut it at every
        detected position).
    pyramid_levels : int
        Levels of the coarse-to-fine template search.
    min_zncc : float
        Template matches scoring below this end the track.
    snap_px : float
        A free detection within this distance of a template match is taken as
        the particle's position (its refined Hough centre).
    trackpy_predictor : str
        ``"none"``, ``"drift"`` (DriftPredict) or ``"nearest_velocity"``.
    trackpy_memory : int
        Frames a particle may vanish for trackpy to keep its identity.
    trackpy_adaptive_stop : float
        The lower bound of trackpy's adaptive search (px) when a subnetwork is too large.
    laptrack_gap_frames : int
        The gap closing of laptrack: a track may miss up to this many frames (0: no gap
        closing, as trackpy's default ``memory=0``), within ``search_radius_px``.
    trackpy_link_strategy : str
        The subnetwork solver of trackpy, named so that an installed numba does not change the
        result: ``"recursive"`` (what trackpy runs without numba), ``"numba"``,
        ``"hybrid"`` (what trackpy picks itself with numba), ``"nonrecursive"``, ``"drop"``.
    lap_memory_frames : int
        The ``lap`` linker's gap closing: a track may go unseen this many frames and be
        continued, its search radius grown by ``sqrt(g + 1)`` after ``g`` missing frames.
    lap_step_history : int
        The ``lap`` linker's adaptive radius: steps of its own each track keeps, a track
        whose steps are larger than the radius assumes searched for farther (0: the
        radius is ``search_radius_px`` for every track;
        :class:`~workbench.tracking.lap.LapLinker`).
    lap_drift_px : (float, float)
        The ``lap`` linker's uniform drift per frame (x, y; px): each track end is searched
        for around its last position carried by it.

    Raises
    ------
    ConfigError
        An unknown kind, predictor or template update, or a parameter out of range.

    References
    ----------
    R.-J. Chang and Y.-C. Chien, Actuators 7(2):27, 2018, Eqs. 10-11 and Figure 10
    (rho = 0.7, eps_r = 5 px, eps_theta = 5 deg), Eqs. 12-13 (ZNCC); Y. Ruan and
    Y. Zhao, Acta Mech. Sin. 21:430, 2005; L. Shindler, M. Moroni, A. Cenedese, Meas.
    Sci. Technol. 21:115401, 2010 (prediction from past frames).

    Examples
    --------
    >>> from workbench.tracking import PatternSpec, TrackerSpec
    >>> spec = TrackerSpec()
    >>> spec.kind, spec.rho, spec.pattern.eps_r_px, spec.pattern.eps_theta_deg
    ('enhanced_pcss', 0.7, 5.0, 5.0)
    >>> TrackerSpec(kind="pcss", pattern=PatternSpec(neighbours="knn", k=6)).pattern.k
    6
    """

    kind: str = "enhanced_pcss"
    search_radius_px: float = 70.0
    predict: str = "none"
    pattern: PatternSpec = field(default_factory=PatternSpec)
    rho: float = 0.7
    min_neighbours: int = 3
    fallback_radius_px: float = 12.0
    template_half_px: int = 13
    template_update: str = "first"
    pyramid_levels: int = 2
    min_zncc: float = 0.5
    snap_px: float = 5.0
    trackpy_predictor: str = "none"
    trackpy_memory: int = 0
    trackpy_adaptive_stop: float = 2.0
    laptrack_gap_frames: int = 0
    trackpy_link_strategy: str = "recursive"
    lap_memory_frames: int = 100
    lap_step_history: int = 3
    lap_drift_px: tuple[float, float] = (0.0, 0.0)

    def __post_init__(self) -> None:
        """Refuse an unknown tracker and out-of-range options, with the key named."""
        if self.kind not in TRACKER_KINDS:
            raise ConfigError(f"unknown tracker {self.kind!r}; expected one of {TRACKER_KINDS}")
        if self.predict not in PREDICTORS:
            raise ConfigError(f"unknown predictor {self.predict!r}; expected one of {PREDICTORS}")
        if self.trackpy_predictor not in TRACKPY_PREDICTORS:
            raise ConfigError(
                f"unknown trackpy predictor {self.trackpy_predictor!r}; expected one of {TRACKPY_PREDICTORS}"
            )
        if self.template_update not in ("first", "last"):
            raise ConfigError(f"template_update {self.template_update!r}; expected 'first' or 'last'")
        if self.search_radius_px <= 0 or self.fallback_radius_px <= 0 or self.snap_px < 0:
            raise ConfigError("search_radius_px and fallback_radius_px must be positive, snap_px >= 0")
        if not 0.0 <= self.rho <= 1.0:
            raise ConfigError(f"rho {self.rho} must lie in [0, 1] (a fraction of the neighbours)")
        if self.template_half_px < 2:
            raise ConfigError(f"template_half_px {self.template_half_px} must be >= 2")
        if self.laptrack_gap_frames < 0 or self.trackpy_memory < 0:
            raise ConfigError("laptrack_gap_frames and trackpy_memory must be >= 0 (frames)")
        if self.lap_memory_frames < 0 or self.lap_step_history < 0:
            raise ConfigError("lap_memory_frames and lap_step_history must be >= 0 (frames)")
        if self.trackpy_link_strategy not in TRACKPY_LINK_STRATEGIES:
            raise ConfigError(
                f"unknown trackpy_link_strategy {self.trackpy_link_strategy!r}; "
                f"expected one of {TRACKPY_LINK_STRATEGIES}"
            )

    @property
    def gap_memory_frames(self) -> int:
        """Frames a track may go unseen and be continued: the memory of ``lap``, ``trackpy``, ``laptrack``.

        Examples
        --------
        >>> from workbench.tracking import TrackerSpec
        >>> TrackerSpec(kind="lap", lap_memory_frames=2).gap_memory_frames, TrackerSpec().gap_memory_frames
        (2, 0)
        """
        memory = {"lap": self.lap_memory_frames, "trackpy": self.trackpy_memory}
        return int(memory.get(self.kind, self.laptrack_gap_frames if self.kind == "laptrack" else 0))

    @property
    def markov_frames(self) -> int | None:
        """How many previous frames' links fix the linker's state before a frame; None if unbounded.

        ``lap``: ``(lap_memory_frames + 1) (lap_step_history + 1)``
        (:attr:`~workbench.tracking.lap.LapLinker.markov_frames`); ``nearest``: 1, or 2
        with ``predict="track"`` (the last velocity); ``pcss``: 2 (the last frame's
        detections and their last step); ``trackpy`` without a predictor: its memory + 1.
        ``enhanced_pcss`` keeps each track's template from where it began, trackpy's
        predictors learn from every frame before, laptrack links globally: None.

        Examples
        --------
        >>> from workbench.tracking import TrackerSpec
        >>> TrackerSpec(kind="lap", lap_memory_frames=3, lap_step_history=0).markov_frames
        4
        >>> TrackerSpec(kind="lap").markov_frames  # 100 frames of memory, 3 steps per track
        404
        """
        if self.kind == "lap":
            return (self.lap_memory_frames + 1) * (self.lap_step_history + 1)
        if self.kind == "nearest":
            return 2 if self.predict == "track" else 1
        if self.kind == "pcss":
            return 2
        if self.kind == "trackpy" and self.trackpy_predictor == "none":
            return self.trackpy_memory + 1
        return None


def checked_detections(detections: pd.DataFrame) -> pd.DataFrame:
    """Return a detections table as the linkers read it: ``frame`` (int, from 1), ``x``, ``y``, ``r``, sorted.

    Parameters
    ----------
    detections : DataFrame
        ``frame`` (from 1), ``x_px``, ``y_px`` (or ``x``, ``y``; px), optionally ``r``.

    Returns
    -------
    DataFrame
        A copy in trackpy's names, ``r`` NaN when absent, sorted by frame, then y, then x.

    Raises
    ------
    ConfigError
        A missing ``frame``, ``x`` or ``y`` column, or a frame numbered below 1.

    Examples
    --------
    >>> import pandas as pd
    >>> from workbench.tracking.linking import checked_detections
    >>> checked_detections(pd.DataFrame({"frame": [2, 1], "x_px": [1.0, 2.0], "y_px": [0.0, 0.0]}))
       frame    x    y   r
    0      1  2.0  0.0 NaN
    1      2  1.0  0.0 NaN
    """
    detections = with_plain_names(detections)  # x_px, y_px of the public API, or x, y
    missing = [c for c in ("frame", "x", "y") if c not in detections.columns]
    if missing:
        raise ConfigError(f"detections lack column(s) {', '.join(missing)}; expected frame, x, y")
    det = detections.copy()
    if "r" not in det.columns:
        det["r"] = np.nan
    det["frame"] = det["frame"].astype(np.int64)
    if len(det) and det["frame"].min() < 1:
        raise ConfigError("detection frames are numbered from 1")
    return det.sort_values(["frame", "y", "x"], kind="stable").reset_index(drop=True)
