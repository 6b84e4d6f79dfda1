"""Locate, link and track: the tracking stage as three calls on tables, in the style of trackpy.

:func:`locate` finds the beads of one frame, :func:`link` joins the features of
many frames into tracks, :func:`track` does both for a sequence. Tables are pandas
DataFrames with trackpy's column names: ``x``, ``y`` (px; x = column, y = row,
origin at the centre of pixel (0, 0)), ``frame`` (numbered from 1, as everywhere in
the workbench) and ``particle``; a feature's radius is ``r`` (px).
"""

from __future__ import annotations

import numpy as np
import pandas as pd
from numpy.typing import ArrayLike

from workbench.errors import InvalidStackError
from workbench.io.sequences import SequenceFrames
from workbench.tracking import linking as _linking
from workbench.tracking.detect import DetectorSpec, bead_template, detect
from workbench.tracking.linking import TrackerSpec
from workbench.tracking.spots import resolve

__all__ = ["link", "locate", "track"]

_KEYS = ["frame", "x", "y"]


def _detector(
    detector: DetectorSpec | None, template: ArrayLike | None, frame: ArrayLike
) -> tuple[DetectorSpec, ArrayLike | None]:
    """The detector (``DetectorSpec()`` when omitted) and its template: learnt from ``frame`` for ``zncc``.

    ``kind="auto"`` is resolved here, from ``frame`` (one frame or the sequence's first frames).
    """
    spec = detector if detector is not None else DetectorSpec()
    spec = resolve(spec, frame)[0]
    if spec.kind == "zncc" and template is None:
        template = bead_template(frame[0] if np.ndim(frame) == 3 else frame, spec)
    return spec, template


def locate(
    frame: ArrayLike,
    *,
    detector: DetectorSpec | None = None,
    template: ArrayLike | None = None,
    frame_no: int | None = None,
) -> pd.DataFrame:
    """Locate the beads of one frame: refined circular Hough centres by default.

    Parameters
    ----------
    frame : array_like, shape (H, W)
        Grey frame: uint8, uint16 (scaled by their range) or float in [0, 1].
    detector : DetectorSpec, optional
        Detector and its sizes in px; ``DetectorSpec()`` (Hough circles of radius
        5-11 px, each centre refined by the bead's Canny contour or its contrast
        centroid) when omitted. ``DetectorSpec(kind="spots", polarity="dark")`` finds
        small dark spots (Crocker & Grier); ``kind="auto"`` chooses from the frame.
    template : array_like, optional
        Bead template for ``detector.kind == "zncc"``; learnt from ``frame`` by
        :func:`~workbench.tracking.detect.bead_template` when omitted.
    frame_no : int, optional
        Frame number (from 1) written into a ``frame`` column.

    Returns
    -------
    DataFrame
        One row per bead, sorted by ``y`` then ``x``: ``x``, ``y`` (sub-pixel, px),
        ``r`` (radius, px: the Hough radius, the contour's equivalent radius, or for
        ``zncc`` the middle of ``detector.radius_px``) and ``frame`` (int) when
        ``frame_no`` is given. trackpy's ``mass``, ``size`` (radius of gyration)
        and ``ecc`` are not computed: a brightfield bead's dark rim and bright
        centre make them mean little.

    Raises
    ------
    InvalidImageError
        A frame that is not 2-D, or float outside [0, 1].

    References
    ----------
    R.-J. Chang and Y.-C. Chien, Actuators 7(2):27, 2018, Section 4.2 (centroids by
    edge detection and the circular Hough transform); R. O. Duda and P. E. Hart,
    Commun. ACM 15:11, 1972 (the Hough transform for circles); J. C. Crocker and
    D. G. Grier, J. Colloid Interface Sci. 179:298, 1996 (sub-pixel feature location,
    and the table layout trackpy follows).

    Examples
    --------
    >>> import workbench as wb
    >>> scene = wb.synth.Scene(beads=(wb.synth.Bead(40.3, 30.6, 40.0, 20.0),
    ...                               wb.synth.Bead(100.0, 70.2, 40.0, 20.0)), shape=(100, 140))
    >>> camera = wb.synth.Camera(width_px=140, height_px=100)
    >>> frame = camera.quantise(wb.synth.render(scene, wb.synth.Optics(), 20.0))
    >>> features = wb.tracking.locate(frame, frame_no=1)
    >>> list(features.columns)
    ['x', 'y', 'r', 'frame']
    >>> features[["x", "y"]].round(0).values.tolist()
    [[40.0, 31.0], [100.0, 70.0]]
    """
    spec, template = _detector(detector, template, frame)
    features = detect(frame, spec, template=template).reset_index(drop=True)
    if frame_no is not None:
        features["frame"] = np.int64(frame_no)
    return features


def link(
    features: pd.DataFrame,
    *,
    tracker: TrackerSpec | None = None,
    frames: ArrayLike | SequenceFrames | None = None,
    n_frames: int | None = None,
) -> pd.DataFrame:
    """Link features of many frames into tracks: a ``particle`` column, as trackpy's ``link``.

    A track that cannot be continued ends and a new feature starts a new track: a
    lost bead is never silently joined to another. Every tracker but
    ``enhanced_pcss`` reads only the table; ``enhanced_pcss`` also matches each
    particle's template in the frames when PCSS cannot place it (Figure 10).

    Parameters
    ----------
    features : DataFrame
        Columns ``frame`` (numbered from 1), ``x``, ``y`` (px) and optionally ``r``
        and others (kept); e.g. :func:`locate` of every frame, concatenated.
    tracker : TrackerSpec, optional
        Linker and its parameters (px, deg, frames). When omitted, the paper's
        enhanced PCSS (``TrackerSpec()``) if ``frames`` are given, else plain PCSS
        (``TrackerSpec(kind="pcss")``), which needs no pixels.
    frames : array_like, shape (n, H, W), or SequenceFrames, optional
        The frames the features came from (uint8, uint16 or float in [0, 1]),
        frame ``k`` at index ``k - 1``; required by ``enhanced_pcss``.
    n_frames : int, optional
        Frames to link over (default: the frames' count, else the last feature frame).

    Returns
    -------
    DataFrame
        Columns ``frame, particle, x, y`` (px) and the features' other columns,
        sorted by particle then frame; particles are numbered from 0 by first
        appearance. A position that enhanced PCSS found by template matching, where
        no feature was, has NaN in the features' other columns. The linker's
        counters (PCSS acceptances, fallbacks tried and found, tracks ended) are in
        ``attrs["link_stats"]``.

    Raises
    ------
    ConfigError
        Features without ``frame``, ``x`` or ``y``, frames numbered below 1, or
        ``enhanced_pcss`` without ``frames``.
    MissingPeerError
        ``kind="trackpy"`` without trackpy installed.
    TrackerFailedError
        trackpy gave up (oversized subnetwork).

    References
    ----------
    R.-J. Chang and Y.-C. Chien, Actuators 7(2):27, 2018, Eqs. 10-11 (PCSS),
    Eqs. 12-13 (ZNCC) and Figure 10 (enhanced PCSS); Y. Ruan and Y. Zhao, Acta Mech.
    Sin. 21:430, 2005 (PCSS); L. Shindler, M. Moroni, A. Cenedese, Meas. Sci.
    Technol. 21:115401, 2010 (k-nearest patterns, prediction from past frames).

    Examples
    --------
    >>> import pandas as pd
    >>> import workbench as wb
    >>> features = pd.DataFrame({"frame": [1, 1, 2, 2], "x": [10.0, 50.0, 12.0, 51.0],
    ...                          "y": [10.0, 40.0, 11.0, 42.0], "r": [8.0, 9.0, 8.0, 9.0]})
    >>> tracks = wb.tracking.link(features, tracker=wb.tracking.TrackerSpec(kind="nearest"))
    >>> list(tracks.columns)
    ['frame', 'particle', 'x', 'y', 'r']
    >>> tracks["particle"].tolist(), tracks["x"].tolist(), tracks["r"].tolist()
    ([0, 0, 1, 1], [10.0, 12.0, 50.0, 51.0], [8.0, 8.0, 9.0, 9.0])
    >>> tracks.attrs["link_stats"]["tracks_ended"]
    0
    """
    if tracker is None:
        tracker = TrackerSpec() if frames is not None else TrackerSpec(kind="pcss")
    tracks, stats = _linking.link(features, tracker, frames=frames, n_frames=n_frames)
    tracks = tracks.astype({"frame": np.int64, "particle": np.int64, "x": np.float64, "y": np.float64})
    extra = [c for c in features.columns if c not in (*_KEYS, "particle")]
    if extra:
        # The linkers copy a feature's position exactly, so (frame, x, y) finds its row.
        keys = features[[*_KEYS, *extra]].astype({"frame": np.int64, "x": np.float64, "y": np.float64})
        keys = keys.drop_duplicates(_KEYS)
        tracks = tracks.merge(keys, on=_KEYS, how="left", validate="many_to_one")
    tracks.attrs["link_stats"] = dict(stats)
    return tracks


def track(
    frames: ArrayLike | SequenceFrames,
    *,
    detector: DetectorSpec | None = None,
    tracker: TrackerSpec | None = None,
    template: ArrayLike | None = None,
) -> pd.DataFrame:
    """Track the beads of a sequence: :func:`locate` in every frame, then :func:`link`.

    Parameters
    ----------
    frames : array_like, shape (n, H, W), or SequenceFrames
        Grey frames in time order (uint8, uint16 or float in [0, 1]); frame 1 first.
    detector : DetectorSpec, optional
        Detector (px); ``DetectorSpec()`` when omitted.
    tracker : TrackerSpec, optional
        Linker (px, deg); the paper's enhanced PCSS (``TrackerSpec()``) when omitted.
    template : array_like, optional
        Bead template for a ``zncc`` detector; learnt from the first frame when omitted.

    Returns
    -------
    DataFrame
        Tracks ``frame`` (from 1), ``particle``, ``x``, ``y`` (px) and ``r`` (px),
        as :func:`link` returns them.

    Raises
    ------
    InvalidStackError
        Frames that are not a non-empty (n, H, W) stack.

    References
    ----------
    R.-J. Chang and Y.-C. Chien, Actuators 7(2):27, 2018, Section 4 and Figure 10
    (enhanced PCSS); N. Chenouard et al., Nat. Methods 11:281, 2014 (the scores of
    :func:`~workbench.tracking.scores.score_tracks`).

    Examples
    --------
    >>> import workbench as wb
    >>> seq = wb.synth.sequence(seed=1, n_frames=6, noise=wb.synth.NoiseSpec())
    >>> tracks = wb.tracking.track(seq.frames)
    >>> sorted(tracks["frame"].unique().tolist())
    [1, 2, 3, 4, 5, 6]
    >>> scores = wb.tracking.score_tracks(seq.truth, tracks)
    >>> bool(scores.alpha > 0.9), scores.id_switches
    (True, 0)
    """
    stack = frames if isinstance(frames, SequenceFrames) else np.asarray(frames)
    if stack.ndim != 3 or len(stack) == 0:
        raise InvalidStackError(
            f"frames have shape {tuple(stack.shape)}; expected a non-empty (n, H, W) stack of grey frames"
        )
    spec, template = _detector(detector, template, stack)
    parts = [locate(f, detector=spec, template=template, frame_no=k + 1) for k, f in enumerate(stack)]
    features = pd.concat(parts, ignore_index=True)
    return link(
        features,
        tracker=tracker if tracker is not None else TrackerSpec(),
        frames=stack,
        n_frames=len(stack),
    )
