"""Motion of tracked particles: the linker a recording needs, its drift and its ensemble MSD.

:func:`measure_displacements` reads the recording's own motion from the detections of
its first frames (no nominal speed): the uniform drift per frame as the mode of the
displacement vectors between features of consecutive frames, the spread of the steps
about it, and the spacing of the particles. :func:`choose_linker` turns that into one
linker: a drift that dominates the fluctuations is the paper's moving platform, for the
enhanced PCSS linker (which ignores a uniform translation); otherwise the motion is
Brownian (plus a slow drift), for the workbench's online LAP linker
(:class:`~workbench.tracking.lap.LapLinker`) with a search radius of the drift plus
``reach_sigmas`` standard deviations of a step and a memory for particles that blink.
:func:`motion_summary` subtracts the drift of the long tracks (trackpy's
``compute_drift``/``subtract_drift``) and fits the ensemble MSD (``emsd``) with a power
law ``MSD = A t^n``; in 2-D, ``D = A / 4`` when ``n = 1``.

Positions in px (x = column, y = row) and, with the recording's calibration, um
(``x_um``, ``y_um``); frames from 1. The motion is measured in px and frames always, and
in um and s only with the calibration and the interval: a recording without them has
its um and s columns empty, never filled with a made-up camera.
"""

from __future__ import annotations

import itertools
import math
import warnings
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from typing import cast

import numpy as np
import pandas as pd
from scipy.spatial import cKDTree

from workbench.errors import ConfigError
from workbench.tracking.columns import with_plain_names
from workbench.tracking.linking import TrackerSpec

__all__ = [
    "EMSD_COLUMNS",
    "MOTION_COLUMNS",
    "Displacements",
    "TrackSpec",
    "choose_linker",
    "measure_displacements",
    "motion_summary",
]

LINKERS = ("auto", "lap", "trackpy", "enhanced_pcss", "pcss", "nearest")

#: ``motion.csv``: DESIGN.md's columns (um and s: empty without the calibration and the
#: interval), then the same motion in px and frames.
MOTION_COLUMNS = (
    "n_tracks",
    "n_long_tracks",
    "drift_um_s_x",
    "drift_um_s_y",
    "msd_exponent",
    "msd_A_um2_s",
    "diffusion_um2_s",
    "drift_px_frame_x",
    "drift_px_frame_y",
    "msd_A_px2_frame",
    "diffusion_px2_frame",
)

#: ``emsd.csv``: lag_s (empty without the interval), msd_um2 (empty without the calibration), n,
#: then the lag in frames and the MSD in px^2.
EMSD_COLUMNS = ("lag_s", "msd_um2", "n", "lag_frames", "msd_px2")

#: ``drift.csv``: frame, the cumulative drift in um (empty without the calibration) and in px.
DRIFT_COLUMNS = ("frame", "x_um", "y_um", "x_px", "y_px")


@dataclass(frozen=True)
class TrackSpec:
    """How ``experiment=track`` links a recording and measures its motion.

    Parameters
    ----------
    linker : str
        ``"auto"`` (chosen from the recording's measured displacements by
        :func:`choose_linker`), or one of ``"lap"``, ``"trackpy"``, ``"enhanced_pcss"``,
        ``"pcss"``, ``"nearest"`` (with the search radius still measured).
    memory_frames : int
        Frames a particle may vanish for (blinking, out of focus) and keep its track
        with ``trackpy``.
    lap_memory_frames : int
        The same for the ``lap`` linker, whose search radius grows as ``sqrt(g + 1)``
        over a gap of ``g`` frames and which closes gaps only with the detections the
        tracks seen in the previous frame left: out-of-focus particles of a dense
        recording come back after tens of frames.
    reach_sigmas : float
        Search radius = measured drift per frame + this many standard deviations of a
        step about the drift (px).
    subtract_drift : bool
        Subtract the ensemble drift of the long tracks before the MSD.
    min_track_frames : int
        Tracks at least this long count as long: ``n_long_tracks``, and only they enter
        the drift and the MSD (as in trackpy's walkthrough, ``filter_stubs``).
    max_lag_frames : int
        Longest lag of the ensemble MSD (frames).
    drift_smoothing_frames : int
        The smoothing of trackpy's ``compute_drift`` (frames; 0: none).

    Raises
    ------
    ConfigError
        An unknown linker or a parameter out of range.

    References
    ----------
    D. B. Allan et al., trackpy (``link``, ``compute_drift``, ``emsd``); J. C. Crocker and
    D. G. Grier, J. Colloid Interface Sci. 179:298, 1996; R.-J. Chang and Y.-C. Chien,
    Actuators 7(2):27, 2018, Figure 10 (enhanced PCSS for the drifting platform).

    Examples
    --------
    >>> from workbench.tracking import TrackSpec
    >>> spec = TrackSpec()
    >>> spec.linker, spec.memory_frames, spec.min_track_frames
    ('auto', 3, 25)
    """

    linker: str = "auto"
    memory_frames: int = 3
    lap_memory_frames: int = 100
    reach_sigmas: float = 5.0
    subtract_drift: bool = True
    min_track_frames: int = 25
    max_lag_frames: int = 100
    drift_smoothing_frames: int = 0

    def __post_init__(self) -> None:
        """Refuse an unknown linker and out-of-range options, with the key named."""
        problem = (
            None if self.linker in LINKERS else f"unknown linker {self.linker!r}; expected one of {LINKERS}"
        )
        if problem:
            raise ConfigError(problem)
        if self.memory_frames < 0 or self.lap_memory_frames < 0 or self.drift_smoothing_frames < 0:
            raise ConfigError("memory_frames, lap_memory_frames and drift_smoothing_frames must be >= 0")
        if self.min_track_frames < 2 or self.max_lag_frames < 1:
            raise ConfigError("min_track_frames must be >= 2 and max_lag_frames >= 1")
        if not self.reach_sigmas > 0:
            raise ConfigError(f"reach_sigmas {self.reach_sigmas} must be > 0")


@dataclass(frozen=True)
class Displacements:
    """The motion a recording shows between consecutive frames (px per frame).

    Attributes
    ----------
    drift_px : (float, float)
        Uniform drift per frame (x, y), the mode of the displacement vectors.
    step_sigma_px : float
        Standard deviation per axis of a step about the drift (from the median step length).
    spacing_px : float
        Median distance from a particle to its nearest neighbour in the same frame.
    n_steps : int
        Steps measured.

    References
    ----------
    J. C. Crocker and D. G. Grier, J. Colloid Interface Sci. 179:298, 1996 (linking by
    displacements small against the spacing).

    Examples
    --------
    >>> from workbench.tracking.motion import Displacements
    >>> Displacements((3.0, 4.0), 0.5, 20.0, 100).drift_per_frame_px
    5.0
    """

    drift_px: tuple[float, float]
    step_sigma_px: float
    spacing_px: float
    n_steps: int

    @property
    def drift_per_frame_px(self) -> float:
        """Length of the drift per frame (px)."""
        return math.hypot(*self.drift_px)


def measure_displacements(features: pd.DataFrame, *, n_pairs: int = 10) -> Displacements:
    """Drift, step spread and spacing from the features of the first ``n_pairs + 1`` frames.

    For each pair of consecutive frames, every displacement vector from a feature of the
    first to a feature of the second within a quarter of the frames' extent (at most
    150 px) goes into a 1 px histogram; the true matches pile up at the drift, the wrong
    ones spread, so the peak (refined by the mean of the vectors within 2 px of it) is
    the drift. The steps are then the nearest-neighbour matches about the drift within
    half the particles' spacing, and ``sigma = median step / 1.1774`` (a 2-D Gaussian
    step's median length is ``sigma sqrt(2 ln 2)``).

    Parameters
    ----------
    features : DataFrame
        Columns ``frame`` (from 1), ``x``, ``y`` (px).
    n_pairs : int
        Frame pairs to measure.

    Returns
    -------
    Displacements
        NaN fields when fewer than two frames hold features.

    References
    ----------
    J. C. Crocker and D. G. Grier, J. Colloid Interface Sci. 179:298, 1996; R.-J. Chang
    and Y.-C. Chien, Actuators 7(2):27, 2018, Section 4 (the platform's drift).

    Examples
    --------
    >>> import numpy as np, pandas as pd
    >>> from workbench.tracking.motion import measure_displacements
    >>> rng = np.random.default_rng(0)
    >>> xy = rng.uniform(0, 400, (80, 2))
    >>> frames = [pd.DataFrame({"frame": k + 1, "x": xy[:, 0] + 6.0 * k, "y": xy[:, 1]}) for k in range(4)]
    >>> m = measure_displacements(pd.concat(frames))
    >>> [round(v, 1) for v in m.drift_px], round(m.step_sigma_px, 2)
    ([6.0, 0.0], 0.0)
    """
    features = with_plain_names(features)  # x_px, y_px of the public API, or x, y
    by = {int(cast("int", k)): g[["x", "y"]].to_numpy(np.float64) for k, g in features.groupby("frame")}
    frames = sorted(by)
    pairs = [(a, b) for a, b in itertools.pairwise(frames) if b == a + 1][:n_pairs]
    nan = Displacements((math.nan, math.nan), math.nan, math.nan, 0)
    spacing = [
        cast("np.ndarray", cKDTree(by[k]).query(by[k], k=2)[0])[:, 1]
        for k in frames[:n_pairs]
        if len(by[k]) > 1
    ]
    spacing_px = float(np.median(np.concatenate(spacing))) if spacing else math.nan
    if not pairs:
        return nan
    allxy = np.concatenate([by[k] for k in frames[: n_pairs + 1]])
    extent = float(np.ptp(allxy, axis=0).min()) if len(allxy) > 1 else 0.0
    reach = max(min(0.25 * extent, 150.0), 5.0)
    vectors = []
    for a, b in pairs:
        ta = cKDTree(by[a])
        for i, near in enumerate(ta.query_ball_point(by[b], reach)):
            if near:
                vectors.append(by[b][i] - by[a][near])
    if not vectors:
        return nan
    v = np.concatenate(vectors)
    edges = np.arange(-math.ceil(reach), math.ceil(reach) + 2) - 0.5
    hist, _, _ = np.histogram2d(v[:, 0], v[:, 1], bins=(edges, edges))
    row, col = np.unravel_index(int(np.argmax(hist)), hist.shape)
    peak = np.array([edges[row] + 0.5, edges[col] + 0.5])
    near = np.hypot(*(v - peak).T) <= 2.0
    drift = v[near].mean(axis=0) if near.any() else peak
    steps = []
    gate = 0.5 * spacing_px if math.isfinite(spacing_px) else reach
    for a, b in pairs:
        d, _ = cast(
            "tuple[np.ndarray, np.ndarray]", cKDTree(by[b]).query(by[a] + drift, distance_upper_bound=gate)
        )
        steps.append(d[np.isfinite(d)])
    s = np.concatenate(steps) if steps else np.zeros(0)
    sigma = float(np.median(s)) / math.sqrt(2.0 * math.log(2.0)) if s.size else math.nan
    return Displacements((float(drift[0]), float(drift[1])), sigma, spacing_px, int(s.size))


def choose_linker(moves: Displacements, spec: TrackSpec | None = None) -> tuple[TrackerSpec, str]:
    """Return the linker for a recording with these displacements, and a line saying why.

    A drift per frame above 1 px and above 3 step standard deviations is a moving
    platform (the paper's): enhanced PCSS, search radius ``1.3 drift + reach`` (px). Else
    the motion is diffusion plus a slow drift: the online LAP linker (``lap``, gap closing
    over ``lap_memory_frames``), which carries each track by the measured drift, with
    search radius ``reach_sigmas * sigma`` (at least 1.5 px). ``spec.linker`` other than
    ``"auto"`` forces the kind: ``trackpy`` with search radius ``drift + reach_sigmas *
    sigma`` (at least 1.5 px) and ``memory_frames`` as its memory, the others as the
    platform's.

    Parameters
    ----------
    moves : Displacements
        The motion the recording shows between consecutive frames (px per frame).
    spec : TrackSpec, optional
        The tracking options (linker, ``reach_sigmas``, ``memory_frames``,
        ``lap_memory_frames``); the defaults by default.

    Returns
    -------
    tracker : TrackerSpec
        The linker and its search radius (px) and memory (frames).
    why : str
        One line saying what the motion is and why that linker.

    References
    ----------
    R.-J. Chang and Y.-C. Chien, Actuators 7(2):27, 2018, Figure 10 (enhanced PCSS);
    K. Jaqaman et al., Nat. Methods 5:695, 2008 (linking by linear assignment, gap closing);
    D. B. Allan et al., trackpy (``link``: ``search_range``, ``memory``).

    Examples
    --------
    >>> from workbench.tracking.motion import Displacements, choose_linker
    >>> tracker, why = choose_linker(Displacements((0.05, 0.0), 0.55, 18.0, 5000))
    >>> tracker.kind, tracker.search_radius_px, tracker.lap_memory_frames, tracker.lap_drift_px
    ('lap', 2.8, 100, (0.05, 0.0))
    >>> choose_linker(Displacements((24.1, 0.0), 0.5, 110.0, 200))[0].kind
    'enhanced_pcss'
    """
    spec = spec or TrackSpec()
    drift = moves.drift_per_frame_px
    sigma = moves.step_sigma_px
    if not (math.isfinite(drift) and math.isfinite(sigma)):
        drift, sigma = 0.0, 1.0
        measured = "too few features to measure the motion: assumed no drift, steps of 1 px"
    else:
        measured = (
            f"measured drift {drift:.2f} px/frame, steps {sigma:.2f} px (sd per axis), "
            f"spacing {moves.spacing_px:.1f} px"
        )
    reach = spec.reach_sigmas * sigma
    platform = drift > 1.0 and drift > 3.0 * sigma
    kind = spec.linker if spec.linker != "auto" else ("enhanced_pcss" if platform else "lap")
    if kind == "lap":  # the drift predicted: the radius is that of the steps about it
        radius = round(max(reach, 1.5), 1)
        shift = (0.0, 0.0) if not math.isfinite(moves.drift_per_frame_px) else moves.drift_px
        tracker = TrackerSpec(
            kind="lap", search_radius_px=radius, lap_memory_frames=spec.lap_memory_frames,
            lap_drift_px=(round(shift[0], 3), round(shift[1], 3)),
        )  # fmt: skip
        extra = f", memory {spec.lap_memory_frames} frames, drift ({shift[0]:.2f}, {shift[1]:.2f}) px/frame"
    elif kind == "trackpy":
        radius = round(max(drift + reach, 1.5), 1)
        tracker = TrackerSpec(kind="trackpy", search_radius_px=radius, trackpy_memory=spec.memory_frames)
        extra = f", memory {spec.memory_frames} frames"
    else:
        radius = round(max(1.3 * drift + reach, 3.0), 1)
        tracker = TrackerSpec(kind=kind, search_radius_px=radius)
        extra = ""
    why = "drift dominates: a moving platform" if platform else "diffusion with at most a slow drift"
    chosen = "chose" if spec.linker == "auto" else "uses (experiment.linker)"
    return tracker, f"linker: {measured}; {why}; {chosen} {kind}, search radius {radius:g} px{extra}"


@contextmanager
def _trackpy_quiet() -> Iterator[None]:
    """Trackpy's own deprecation noise under pandas 3 is not the user's concern (its code, not ours)."""
    import trackpy

    trackpy.quiet()
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", category=FutureWarning, module=r"trackpy\.")
        warnings.filterwarnings("ignore", category=DeprecationWarning, module=r"trackpy\.")
        yield


def motion_summary(
    tracks: pd.DataFrame,
    pixel_um: tuple[float, float] | None,
    dt_s: float | None,
    spec: TrackSpec | None = None,
) -> tuple[dict[str, float], pd.DataFrame, pd.DataFrame]:
    """Track counts, drift and the power-law fit of the ensemble MSD of a recording's tracks.

    Parameters
    ----------
    tracks : DataFrame
        Columns ``frame`` (from 1), ``particle``, ``x``, ``y`` (px).
    pixel_um : (float, float) or None
        Calibration (um/px, x and y); None when the recording has none.
    dt_s : float or None
        Frame interval (s); None when the recording has none.
    spec : TrackSpec, optional
        ``min_track_frames``, ``max_lag_frames``, ``subtract_drift``, ``drift_smoothing_frames``.

    Returns
    -------
    motion : dict
        :data:`MOTION_COLUMNS`: ``n_tracks``, ``n_long_tracks``; with the calibration and
        the interval ``drift_um_s_x``, ``drift_um_s_y`` (slope of the long tracks'
        cumulative drift, um/s), ``msd_A_um2_s`` (A of ``MSD = A t^n``, um^2 at t = 1 s)
        and ``diffusion_um2_s`` (A / 4), NaN without them; always ``drift_px_frame_x/_y``
        (px per frame), ``msd_A_px2_frame`` (A with t in frames, px^2 at a lag of one
        frame) and ``diffusion_px2_frame`` (its A / 4, px^2 per frame); ``msd_exponent``
        (n: of the um fit when calibrated, else of the px fit; the same for square pixels).
        NaN where there are no long tracks.
    emsd : DataFrame
        :data:`EMSD_COLUMNS`: ``lag_s`` (NaN without the interval), ``msd_um2`` (NaN
        without the calibration), ``n`` (displacements averaged at that lag),
        ``lag_frames``, ``msd_px2``.
    drift : DataFrame
        ``frame``, ``x_um``, ``y_um`` (NaN without the calibration), ``x_px``, ``y_px``:
        the cumulative drift subtracted.

    References
    ----------
    D. B. Allan et al., trackpy (``filter_stubs``, ``compute_drift``, ``subtract_drift``,
    ``emsd``; the fit is a straight line in log-log, as ``utils.fit_powerlaw``);
    A. Einstein, Ann. Phys. 17:549, 1905 (MSD = 4 D t in 2-D).

    Examples
    --------
    >>> import numpy as np, pandas as pd
    >>> from workbench.tracking.motion import TrackSpec, motion_summary
    >>> rng = np.random.default_rng(0)
    >>> steps = rng.normal(0.0, 1.0, (200, 100, 2)).cumsum(axis=0)  # 1 px per axis per frame
    >>> k, i = np.meshgrid(np.arange(200), np.arange(100), indexing="ij")
    >>> tracks = pd.DataFrame({"frame": k.ravel() + 1, "particle": i.ravel(),
    ...                        "x": 300 + steps[..., 0].ravel(), "y": 300 + steps[..., 1].ravel()})
    >>> motion, emsd, _ = motion_summary(tracks, (0.5, 0.5), 0.1, TrackSpec(max_lag_frames=20))
    >>> round(motion["msd_exponent"], 1), round(motion["diffusion_um2_s"], 2)  # D = 0.25 / (2 0.1)
    (1.0, 1.25)
    >>> round(motion["diffusion_px2_frame"], 3)  # the same motion in px and frames: ~0.5 px^2/frame
    0.493
    >>> bare, emsd, _ = motion_summary(tracks, None, None, TrackSpec(max_lag_frames=20))
    >>> bool(np.isnan(bare["diffusion_um2_s"])), round(bare["diffusion_px2_frame"], 3)
    (True, 0.493)
    >>> bool(emsd["lag_s"].isna().all()), emsd["lag_frames"].tolist()[:3]
    (True, [1, 2, 3])
    """
    tracks = with_plain_names(tracks)  # x_px, y_px of the public API, or x, y
    spec = spec or TrackSpec()
    length = tracks.groupby("particle")["frame"].transform("size") if len(tracks) else tracks["frame"]
    long = tracks[length >= spec.min_track_frames].copy()
    n_long = int(long["particle"].nunique())
    motion: dict[str, float] = dict.fromkeys(MOTION_COLUMNS, math.nan)
    motion.update(n_tracks=int(tracks["particle"].nunique()), n_long_tracks=n_long)
    empty_emsd = pd.DataFrame(
        {c: np.zeros(0, np.int64) if c in ("n", "lag_frames") else np.zeros(0) for c in EMSD_COLUMNS},
        columns=list(EMSD_COLUMNS),
    )
    empty_drift = pd.DataFrame(
        {c: np.zeros(0, np.int64) if c == "frame" else np.zeros(0) for c in DRIFT_COLUMNS},
        columns=list(DRIFT_COLUMNS),
    )
    if n_long == 0:
        return motion, empty_emsd, empty_drift
    long = long[["frame", "particle", "x", "y"]].reset_index(drop=True)
    px = _drift_and_msd(long, spec, 1.0)  # px and frames, whatever the recording says
    frames = px["drift"].index.to_numpy(np.int64)
    drift_table = pd.DataFrame(
        {
            "frame": frames,
            "x_um": np.full(frames.size, math.nan),
            "y_um": np.full(frames.size, math.nan),
            "x_px": px["drift"]["x"].to_numpy(),
            "y_px": px["drift"]["y"].to_numpy(),
        }
    )
    if len(px["drift"]) >= 2:
        t = px["drift"].index.to_numpy(np.float64)
        motion["drift_px_frame_x"] = float(np.polyfit(t, px["drift"]["x"].to_numpy(), 1)[0])
        motion["drift_px_frame_y"] = float(np.polyfit(t, px["drift"]["y"].to_numpy(), 1)[0])
    em = px["emsd"]
    emsd = pd.DataFrame(
        {
            "lag_s": np.full(len(em), math.nan),
            "msd_um2": np.full(len(em), math.nan),
            "n": em["N"].to_numpy(),
            "lag_frames": np.rint(em["lagt"].to_numpy(np.float64)).astype(np.int64),
            "msd_px2": em["msd"].to_numpy(),
        }
    )
    n_px, a_px = _power_law(emsd["lag_frames"], emsd["msd_px2"])
    motion["msd_exponent"], motion["msd_A_px2_frame"] = n_px, a_px
    motion["diffusion_px2_frame"] = a_px / 4.0
    if pixel_um is not None:
        # um, so that x and y may differ in calibration: the drift and the MSD measured again
        um = long.assign(x=long["x"] * float(pixel_um[0]), y=long["y"] * float(pixel_um[1]))
        fps = 1.0 if dt_s is None else 1.0 / dt_s
        on_um = _drift_and_msd(um, spec, fps)
        drift_table["x_um"] = on_um["drift"]["x"].to_numpy()
        drift_table["y_um"] = on_um["drift"]["y"].to_numpy()
        by_lag = dict(zip(np.rint(on_um["emsd"]["lagt"].to_numpy() * fps).astype(np.int64),
                          on_um["emsd"]["msd"].to_numpy(), strict=True))  # fmt: skip
        emsd["msd_um2"] = [by_lag.get(int(k), math.nan) for k in emsd["lag_frames"]]
        if dt_s is not None:
            if len(on_um["drift"]) >= 2:
                t = on_um["drift"].index.to_numpy(np.float64) * dt_s
                motion["drift_um_s_x"] = float(np.polyfit(t, on_um["drift"]["x"].to_numpy(), 1)[0])
                motion["drift_um_s_y"] = float(np.polyfit(t, on_um["drift"]["y"].to_numpy(), 1)[0])
            lag_s = dict(zip(np.rint(on_um["emsd"]["lagt"].to_numpy() * fps).astype(np.int64),
                             on_um["emsd"]["lagt"].to_numpy(np.float64), strict=True))  # fmt: skip
            emsd["lag_s"] = [lag_s.get(int(k), math.nan) for k in emsd["lag_frames"]]
            n_um, a_um = _power_law(emsd["lag_s"], emsd["msd_um2"])
            motion["msd_exponent"], motion["msd_A_um2_s"] = n_um, a_um
            motion["diffusion_um2_s"] = a_um / 4.0
    elif dt_s is not None:
        emsd["lag_s"] = emsd["lag_frames"] / (1.0 / dt_s)
    return motion, emsd[list(EMSD_COLUMNS)], drift_table


def _drift_and_msd(long: pd.DataFrame, spec: TrackSpec, fps: float) -> dict[str, pd.DataFrame]:
    """Trackpy's drift of the long tracks and their ensemble MSD (lags ``lagt`` in frames / ``fps``).

    Positions in whatever unit ``long`` holds; only finite, positive MSDs are kept.
    """
    import trackpy

    with _trackpy_quiet():
        drift = trackpy.compute_drift(long, smoothing=int(spec.drift_smoothing_frames))
        if spec.subtract_drift and len(drift):
            long = trackpy.subtract_drift(long, drift).reset_index(drop=True)
        em = trackpy.emsd(long, 1.0, fps, max_lagtime=int(spec.max_lag_frames), detail=True)
    em = em[np.isfinite(em["msd"]) & (em["msd"] > 0)]
    return {"drift": drift, "emsd": em}


def _power_law(t: pd.Series, msd: pd.Series) -> tuple[float, float]:
    """(n, A) of ``msd = A t^n`` fitted as a line in log-log over the finite points; NaN with fewer than 2."""
    ok = np.isfinite(t.to_numpy(np.float64)) & np.isfinite(msd.to_numpy(np.float64))
    if int(ok.sum()) < 2:
        return math.nan, math.nan
    n, log_a = np.polyfit(np.log(t[ok]), np.log(msd[ok]), 1)
    return float(n), float(np.exp(log_a))
