"""Locate, link and track: the tracking stage as calls on tables, in the style of trackpy.

:func:`locate` finds the beads of one frame, :func:`batch` those of every frame of a
sequence, :func:`link` joins the features of many frames into tracks, :func:`track`
does both for a sequence. Tables are pandas DataFrames with trackpy's column names:
``x``, ``y`` (px; x = column, y = row, origin at the centre of pixel (0, 0)),
``frame`` (numbered from 1, as everywhere in the workbench) and ``particle``; a
feature's radius is ``r`` (px).

A sequence is what :mod:`workbench.io` gives (an :class:`~workbench.io.ImageSequence`
read whole or opened to stream, or its ``frames``), an (n, H, W) array, or a list of
2-D frames. Pixels follow the workbench's dtype convention (integer types scaled by
their range, bool to {0, 1}, floats already in [0, 1]), with one exception for
detection: the range of an integer type wider than 16 bits (int32, int64, uint32,
uint64) is no camera's full scale, and scaled by it an 8-bit image is all but black
and nothing is found. Such frames are refused unless ``bit_depth`` names the
camera's bits per pixel (:func:`~workbench.imaging.camera_full_scale`); the levels
are then scaled by ``2**bit_depth - 1``, as :mod:`workbench.io.bit_depth` scales a
recording on reading. The full scale is not guessed from the pixels, since a guess
would scale a frame by its own content. A uint16 sequence whose first frame stays
below level 4096 is scaled by its range with a warning naming ``bit_depth``.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Iterator
from typing import Any

import numpy as np
import pandas as pd
from numpy.typing import ArrayLike

from workbench.errors import ConfigError, InvalidImageError, InvalidStackError
from workbench.imaging import camera_full_scale, checked_image, checked_stack, to_camera_scale
from workbench.io.bit_depth import LOW_RANGE_LEVEL
from workbench.io.sequences import SequenceFrames
from workbench.tracking import linking as _linking
from workbench.tracking.detect import DetectorSpec, bead_template, detect
from workbench.tracking.linking import TrackerSpec
from workbench.tracking.spots import resolve

__all__ = ["batch", "link", "locate", "track"]

_KEYS = ["frame", "x", "y"]

#: What the sequence entry points take, in words, for their messages.
_SEQUENCE = "an ImageSequence, its SequenceFrames, an (n, H, W) array or a list of 2-D frames"

Frames = np.ndarray | SequenceFrames


def _levels(arr: np.ndarray, bit_depth: int | None, name: str, *, warn: bool = True) -> np.ndarray:
    """A frame (H, W) or stack (n, H, W) on the detectors' scale, checked; an array already on it as is.

    Integer types up to 16 bits and bool pass as they are (the detectors scale them by
    their range); a wider integer type, or any integer type with ``bit_depth``, is
    scaled by the camera's full scale; floats are checked finite and in [0, 1], per frame.
    """
    if arr.dtype == np.bool_ or np.issubdtype(arr.dtype, np.integer):
        scale = camera_full_scale(arr.dtype, bit_depth, name=name)
        if scale is not None:
            return to_camera_scale(arr, scale, name=name)
        if warn and bit_depth is None and arr.dtype == np.uint16:
            _warn_low_range(int((arr[0] if arr.ndim == 3 else arr).max()), name)
        return arr
    camera_full_scale(arr.dtype, bit_depth, name=name)  # refuses a bit_depth for float frames
    if not np.issubdtype(arr.dtype, np.floating):
        raise InvalidImageError(f"{name} has dtype {arr.dtype}; expected an integer, bool or float dtype")
    stack = arr if arr.ndim == 3 else arr[None]
    flat = stack.reshape(stack.shape[0], -1)
    # a NaN makes both NaN, an inf shows in one
    lo, hi = flat.min(axis=1), flat.max(axis=1)
    for k in range(stack.shape[0]):
        which = f"{name} frame {k + 1}" if arr.ndim == 3 else name
        if not (math.isfinite(lo[k]) and math.isfinite(hi[k])):
            n_bad = int(np.count_nonzero(~np.isfinite(stack[k])))
            raise InvalidImageError(f"{which} has {n_bad} NaN or infinite pixel(s); expected finite values")
        if lo[k] < 0.0 or hi[k] > 1.0:
            raise InvalidImageError(
                f"{which} is float with values in [{lo[k]:.4g}, {hi[k]:.4g}]; expected [0, 1] "
                "(rescale it, read it with workbench.io, which rescales float data, or pass the "
                "camera's integer levels)"
            )
    return arr


def _warn_low_range(peak: int, name: str) -> None:
    if peak < LOW_RANGE_LEVEL:
        warnings.warn(
            f"{name}: uint16 levels reach only {peak} of 65535 in frame 1 and are scaled by 65535; "
            "if the camera digitises fewer bits (10, 12), give bit_depth",
            UserWarning,
            stacklevel=5,  # the caller of locate, batch, link or track
        )


def _streamed(frames: SequenceFrames, bit_depth: int | None) -> SequenceFrames:
    """Streamed frames on the detectors' scale: as they are, or scaled as each is read."""
    name = frames.source
    scale = camera_full_scale(frames.dtype, bit_depth, name=name)
    if scale is None:
        if bit_depth is None and frames.dtype == np.uint16 and len(frames):
            _warn_low_range(int(frames[0].max()), name)
        return frames

    def open_pass() -> Iterator[np.ndarray]:
        for k, frame in enumerate(frames, start=1):
            yield to_camera_scale(frame, scale, name=f"{name} frame {k}")

    dtype = {255: np.uint8, 65535: np.uint16}.get(scale, np.float32)
    return SequenceFrames(open_pass, len(frames), frames.frame_shape, np.dtype(dtype), name)


def _sequence(
    frames: Any, bit_depth: int | None, name: str = "frames"
) -> tuple[Frames, tuple[float, float] | None]:
    """The frames of any accepted sequence on the detectors' scale, and its calibration (um/px) if it has one.

    An :class:`~workbench.io.ImageSequence` (anything with ``frames``) gives its frames
    and its ``pixel_um``; None there, or a bare array, is uncalibrated.
    """
    pixel_um = None
    if not isinstance(frames, np.ndarray | SequenceFrames | list | tuple) and hasattr(frames, "frames"):
        pixel_um = _calibration(getattr(frames, "pixel_um", None))
        frames = frames.frames
    if isinstance(frames, SequenceFrames):
        if len(frames) == 0:
            raise InvalidStackError(f"{name} ({frames.source}) holds no frames; expected at least one")
        return _streamed(frames, bit_depth), pixel_um
    if isinstance(frames, list | tuple):
        arr = checked_stack(frames, min_frames=1, name=name)
    else:
        arr = np.asarray(frames)
    if arr.ndim == 2:
        raise InvalidStackError(
            f"{name} is one 2-D frame {arr.shape}; expected a sequence: locate(frame) finds the beads "
            "of one frame, and frame[np.newaxis] is a sequence of one"
        )
    if arr.ndim != 3 or arr.size == 0:
        what = _a(type(frames).__name__) if arr.ndim == 0 else f"an array of shape {arr.shape}"
        raise InvalidStackError(f"{name} is {what}; expected {_SEQUENCE}, with at least one frame")
    return _levels(arr, bit_depth, name), pixel_um


def _a(noun: str) -> str:
    return f"{'an' if noun[:1].lower() in 'aeiou' else 'a'} {noun}"


def _calibration(pixel_um: Any) -> tuple[float, float] | None:
    """A sequence's calibration (x, y) in um/px, or None when it has none."""
    if pixel_um is None:
        return None
    try:
        px = tuple(float(v) for v in pixel_um)
    except (TypeError, ValueError):
        px = ()
    if len(px) != 2 or not all(math.isfinite(v) and v > 0.0 for v in px):
        raise ConfigError(
            f"sequence calibration pixel_um {pixel_um} must be two finite um/px values > 0 (x, y)"
        )
    return px[0], px[1]


def _one_frame(frame: Any, bit_depth: int | None) -> np.ndarray:
    """One frame (H, W) on the detectors' scale, checked; a sequence is refused with what to call."""
    if isinstance(frame, SequenceFrames) or (not isinstance(frame, np.ndarray) and hasattr(frame, "frames")):
        raise InvalidImageError(
            f"locate takes one 2-D frame, and {_a(type(frame).__name__)} is a sequence: batch(...) "
            "locates the beads of every frame of a sequence, track(...) links them too"
        )
    arr = np.asarray(frame)
    if arr.ndim == 3:
        raise InvalidImageError(
            f"locate takes one 2-D frame; got a stack {arr.shape}: batch(frames) locates the beads of "
            "every frame, track(frames) links them too, locate(frames[k]) takes frame k + 1"
        )
    return _levels(checked_image(arr, name="frame"), bit_depth, "frame")


def _detector(
    detector: DetectorSpec | None,
    template: ArrayLike | None,
    frames: np.ndarray | SequenceFrames,
    bit_depth: int | None,
    pixel_um: tuple[float, float] | None,
) -> tuple[DetectorSpec, ArrayLike | None]:
    """The detector (``DetectorSpec()`` when omitted) in px, and its template (learnt for ``zncc``).

    ``radius_um`` is turned into px with the sequence's calibration, and refused without
    one; ``kind="auto"`` is resolved here, from ``frames`` (one frame or the sequence's
    first frames).
    """
    spec = detector if detector is not None else DetectorSpec()
    if spec.radius_um is not None:
        if pixel_um is None:
            raise ConfigError(
                f"detector radius_um {tuple(spec.radius_um)} um needs the frames' calibration, and they "
                "carry none: give radius_px, or an ImageSequence read with pixel_um (um/px)"
            )
        spec = spec.in_px(pixel_um)
    spec = resolve(spec, frames)[0]
    if template is not None:
        tmpl = checked_image(template, name="template")
        if tmpl.dtype != np.bool_ and np.issubdtype(tmpl.dtype, np.integer):
            template = _levels(tmpl, bit_depth, "template", warn=False)
    if spec.kind == "zncc" and template is None:
        template = bead_template(frames[0] if frames.ndim == 3 else frames, spec)
    return spec, template


def _batch(frames: Frames, spec: DetectorSpec, template: ArrayLike | None) -> pd.DataFrame:
    parts = [_locate(f, spec, template, k + 1) for k, f in enumerate(frames)]
    return pd.concat(parts, ignore_index=True)


def _locate(
    frame: np.ndarray, spec: DetectorSpec, template: ArrayLike | None, frame_no: int | None
) -> pd.DataFrame:
    features = detect(frame, spec, template=template).reset_index(drop=True)
    if frame_no is not None:
        features["frame"] = np.int64(frame_no)
    return features


def locate(
    frame: ArrayLike,
    *,
    detector: DetectorSpec | None = None,
    template: ArrayLike | None = None,
    frame_no: int | None = None,
    bit_depth: int | None = None,
) -> pd.DataFrame:
    """Locate the beads of one frame: refined circular Hough centres by default.

    Parameters
    ----------
    frame : array_like, shape (H, W)
        Grey frame: uint8, uint16 (scaled by their range, or by ``bit_depth``), float in
        [0, 1], or a wider integer type with ``bit_depth``.
    detector : DetectorSpec, optional
        Detector and its sizes in px; ``DetectorSpec()`` (Hough circles of radius
        5-11 px, each centre refined by the bead's Canny contour or its contrast
        centroid) when omitted. ``DetectorSpec(kind="spots", polarity="dark")`` finds
        small dark spots (Crocker & Grier); ``kind="auto"`` chooses from the frame.
        Sizes in um (``radius_um``) need a calibration, which a bare frame lacks:
        :func:`batch` or :func:`track` on an ImageSequence convert them.
    template : array_like, optional
        Bead template for ``detector.kind == "zncc"``; learnt from ``frame`` by
        :func:`~workbench.tracking.detect.bead_template` when omitted.
    frame_no : int, optional
        Frame number (from 1) written into a ``frame`` column.
    bit_depth : int, optional
        The camera's bits per pixel, for integer frames: their levels ``0 .. 2**bit_depth - 1``
        are scaled by ``2**bit_depth - 1``, and a level outside is refused. Required for
        integer types wider than 16 bits (int32, int64, uint32, uint64), whose range no
        camera fills; without it, uint8 and uint16 are scaled by their range (the
        workbench's dtype convention). Not for float frames, already on [0, 1].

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
        A frame that is not 2-D (a sequence: the message names :func:`batch`), float
        outside [0, 1] or with NaN pixels, an integer type wider than 16 bits without
        ``bit_depth``, or a level outside ``bit_depth``'s range.
    ConfigError
        A ``bit_depth`` that does not fit the frame's type, or a detector in um.

    References
    ----------
    R.-J. Chang and Y.-C. Chien, Actuators 7(2):27, 2018, Section 4.2 (centroids by
    edge detection and the circular Hough transform); R. O. Duda and P. E. Hart,
    Commun. ACM 15:11, 1972 (the Hough transform for circles); J. C. Crocker and
    D. G. Grier, J. Colloid Interface Sci. 179:298, 1996 (sub-pixel feature location,
    and the table layout trackpy follows).

    Examples
    --------
    >>> import numpy as np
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

    The same 8-bit levels held as int32 (numpy arithmetic gives them) need their bit depth:

    >>> wide = frame.astype(np.int32)
    >>> wb.tracking.locate(wide, bit_depth=8).equals(wb.tracking.locate(frame))
    True
    """
    arr = _one_frame(frame, bit_depth)
    spec, template = _detector(detector, template, arr, bit_depth, None)
    return _locate(arr, spec, template, frame_no)


def batch(
    frames: Any,
    *,
    detector: DetectorSpec | None = None,
    template: ArrayLike | None = None,
    bit_depth: int | None = None,
) -> pd.DataFrame:
    """Locate the beads of every frame of a sequence, as trackpy's ``batch``: one table.

    The detector (``kind="auto"``, a ``zncc`` template) is chosen once, from the first
    frames, and :func:`locate` runs on each frame with it.

    Parameters
    ----------
    frames : ImageSequence, SequenceFrames, array_like of shape (n, H, W), or list of 2-D frames
        Grey frames in time order, frame 1 first (dtypes as :func:`locate` takes them); an
        ImageSequence from :mod:`workbench.io` read whole or opened to stream, or its frames.
    detector : DetectorSpec, optional
        Detector (px); ``DetectorSpec()`` when omitted. Sizes in um (``radius_um``) are
        converted with an ImageSequence's ``pixel_um``, and refused when there is none.
    template : array_like, optional
        Bead template for a ``zncc`` detector; learnt from the first frame when omitted.
    bit_depth : int, optional
        The camera's bits per pixel, for integer frames: their levels ``0 .. 2**bit_depth - 1``
        are scaled by ``2**bit_depth - 1``, and a level outside is refused. Required for
        integer types wider than 16 bits (int32, int64, uint32, uint64), whose range no
        camera fills; without it, uint8 and uint16 are scaled by their range (the
        workbench's dtype convention). Not for float frames, already on [0, 1].

    Returns
    -------
    DataFrame
        The features of every frame, in frame order: ``x``, ``y``, ``r`` (px) and
        ``frame`` (from 1), as :func:`locate` gives them.

    Raises
    ------
    InvalidStackError
        Frames that are not a non-empty sequence of equally sized 2-D frames (one 2-D
        frame: the message names :func:`locate`).
    InvalidImageError
        As :func:`locate`, naming the frame.
    ConfigError
        A ``bit_depth`` that does not fit the frames' type, or a detector in um for
        frames without a calibration.

    References
    ----------
    J. C. Crocker and D. G. Grier, J. Colloid Interface Sci. 179:298, 1996; D. B. Allan
    et al., trackpy (doi 10.5281/zenodo.1226458), whose ``batch`` this follows.

    Examples
    --------
    >>> import workbench as wb
    >>> seq = wb.synth.sequence(seed=1, n_frames=3, noise=wb.synth.NoiseSpec())
    >>> features = wb.tracking.batch(seq)
    >>> list(features.columns), sorted(features["frame"].unique().tolist())
    (['x', 'y', 'r', 'frame'], [1, 2, 3])
    """
    stack, pixel_um = _sequence(frames, bit_depth)
    spec, template = _detector(detector, template, stack, bit_depth, pixel_um)
    return _batch(stack, spec, template)


def link(
    features: pd.DataFrame,
    *,
    tracker: TrackerSpec | None = None,
    frames: Any = None,
    n_frames: int | None = None,
    bit_depth: int | None = None,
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
    frames : ImageSequence, SequenceFrames, array_like of shape (n, H, W), or list of 2-D frames, optional
        The frames the features came from (dtypes as :func:`locate` takes them),
        frame ``k`` at index ``k - 1``; required by ``enhanced_pcss``.
    n_frames : int, optional
        Frames to link over (default: the frames' count, else the last feature frame).
    bit_depth : int, optional
        The camera's bits per pixel for integer ``frames``, as for :func:`locate`;
        required for integer types wider than 16 bits, on whose range the templates
        would be flat.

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
        Features without ``frame``, ``x`` or ``y``, frames numbered below 1,
        ``enhanced_pcss`` without ``frames``, or a ``bit_depth`` that does not fit them.
    InvalidStackError, InvalidImageError
        ``frames`` as :func:`batch` refuses them.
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
    stack = _sequence(frames, bit_depth)[0] if frames is not None else None
    return _link(features, tracker, stack, n_frames)


def _link(
    features: pd.DataFrame, tracker: TrackerSpec, frames: Frames | None, n_frames: int | None
) -> pd.DataFrame:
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
    frames: Any,
    *,
    detector: DetectorSpec | None = None,
    tracker: TrackerSpec | None = None,
    template: ArrayLike | None = None,
    bit_depth: int | None = None,
) -> pd.DataFrame:
    """Track the beads of a sequence: :func:`batch` (locate in every frame), then :func:`link`.

    Parameters
    ----------
    frames : ImageSequence, SequenceFrames, array_like of shape (n, H, W), or list of 2-D frames
        Grey frames in time order, frame 1 first (dtypes as :func:`locate` takes them); an
        ImageSequence from :mod:`workbench.io` read whole or opened to stream (its frames
        are then read one at a time), or its frames. One 2-D frame is refused: pass
        ``frame[np.newaxis]`` for a sequence of one, or call :func:`locate`.
    detector : DetectorSpec, optional
        Detector (px); ``DetectorSpec()`` when omitted. Sizes in um (``radius_um``) are
        converted with an ImageSequence's ``pixel_um``, and refused when there is none.
    tracker : TrackerSpec, optional
        Linker (px, deg); the paper's enhanced PCSS (``TrackerSpec()``) when omitted.
    template : array_like, optional
        Bead template for a ``zncc`` detector; learnt from the first frame when omitted.
    bit_depth : int, optional
        The camera's bits per pixel, for integer frames: their levels ``0 .. 2**bit_depth - 1``
        are scaled by ``2**bit_depth - 1``, and a level outside is refused. Required for
        integer types wider than 16 bits (int32, int64, uint32, uint64), whose range no
        camera fills; without it, uint8 and uint16 are scaled by their range (the
        workbench's dtype convention). Not for float frames, already on [0, 1].

    Returns
    -------
    DataFrame
        Tracks ``frame`` (from 1), ``particle``, ``x``, ``y`` (px) and ``r`` (px),
        as :func:`link` returns them.

    Raises
    ------
    InvalidStackError
        Frames that are not a non-empty sequence of equally sized 2-D frames (one 2-D
        frame: the message says what to pass).
    InvalidImageError
        Float frames outside [0, 1] or with NaN pixels, an integer type wider than 16
        bits without ``bit_depth``, or a level outside ``bit_depth``'s range (naming
        the frame where the frames are in memory; a streamed recording's are checked
        as :mod:`workbench.io` reads them).
    ConfigError
        A ``bit_depth`` that does not fit the frames' type, or a detector in um for
        frames without a calibration.

    References
    ----------
    R.-J. Chang and Y.-C. Chien, Actuators 7(2):27, 2018, Section 4 and Figure 10
    (enhanced PCSS); N. Chenouard et al., Nat. Methods 11:281, 2014 (the scores of
    :func:`~workbench.tracking.scores.score_tracks`).

    Examples
    --------
    >>> import workbench as wb
    >>> seq = wb.synth.sequence(seed=1, n_frames=6, noise=wb.synth.NoiseSpec())
    >>> tracks = wb.tracking.track(seq)
    >>> sorted(tracks["frame"].unique().tolist())
    [1, 2, 3, 4, 5, 6]
    >>> scores = wb.tracking.score_tracks(seq.truth, tracks)
    >>> bool(scores.alpha > 0.9), scores.id_switches
    (True, 0)
    """
    stack, pixel_um = _sequence(frames, bit_depth)
    spec, template = _detector(detector, template, stack, bit_depth, pixel_um)
    features = _batch(stack, spec, template)
    return _link(features, tracker if tracker is not None else TrackerSpec(), stack, len(stack))
