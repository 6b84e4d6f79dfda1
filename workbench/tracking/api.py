"""Locate, link and track: the tracking stage as calls on tables, in the style of trackpy.

:func:`locate` finds the particles of one frame, :func:`batch` those of every frame of a
sequence, :func:`link` joins the features of many frames into tracks, :func:`track`
does both for a sequence. Tables are pandas DataFrames: ``x_px``, ``y_px`` (px; x =
column, y = row, origin at the centre of pixel (0, 0)), ``r_px`` (a feature's radius,
px), ``frame`` (numbered from 1, as everywhere in the workbench) and ``particle``.
Tables in trackpy's names (``x``, ``y``) are taken too.

By default the detector is chosen from the frames and the linker from the features'
own motion, as ``experiment=track`` chooses them
(:func:`~workbench.tracking.spots.choose_detector`,
:func:`~workbench.tracking.motion.choose_linker`); the keywords ``radius_px``,
``polarity``, ``search_range_px`` and ``memory`` fix what is known, and a
:class:`~workbench.tracking.detect.DetectorSpec` or
:class:`~workbench.tracking.linking.TrackerSpec` sets every parameter. What was
chosen, and the linker's counters, are in the returned table's ``attrs``.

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
from dataclasses import replace
from typing import Any

import numpy as np
import pandas as pd
from numpy.typing import ArrayLike

from workbench.errors import ConfigError, InvalidImageError, InvalidStackError
from workbench.imaging import camera_full_scale, checked_image, checked_stack, to_camera_scale
from workbench.io.bit_depth import LOW_RANGE_LEVEL
from workbench.io.sequences import SequenceFrames
from workbench.tracking.columns import with_plain_names, with_unit_names
from workbench.tracking.detect import DetectorSpec, bead_template, detect, detect_frames, joined_by_frame
from workbench.tracking.engine import FRAME_TO_FRAME_KINDS, link_as_detected
from workbench.tracking.linking import TrackerSpec, checked_detections, run_tracker
from workbench.tracking.motion import TrackSpec, choose_linker, measure_displacements
from workbench.tracking.spots import POLARITIES, resolve

__all__ = ["batch", "link", "locate", "track"]

_KEYS = ["frame", "x", "y"]

#: What the sequence entry points take, in words, for their messages.
_SEQUENCE = "an ImageSequence, its SequenceFrames, an (n, H, W) array or a list of 2-D frames"

Frames = np.ndarray | SequenceFrames


def _levels(arr: np.ndarray, bit_depth: int | None, name: str, *, warn: bool = True) -> np.ndarray:
    """Return a frame (H, W) or stack (n, H, W) on the detectors' scale, checked (as is when it is on it).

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
    """Return the frames of any accepted sequence on the detectors' scale, and its calibration (um/px) if any.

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
    """Return a sequence's calibration (x, y) in um/px, or None when it has none."""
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


def _radius_hint(
    radius_px: float | tuple[float, float] | None,
) -> tuple[float | None, tuple[float, float] | None]:
    """Return the radius for the automatic choice (the upper value) and a range, from ``radius_px``."""
    if radius_px is None:
        return None, None
    if isinstance(radius_px, int | float | np.integer | np.floating):
        r = float(radius_px)
        if not (math.isfinite(r) and r > 0):
            raise ConfigError(f"radius_px {radius_px} must be a finite radius > 0 (px)")
        return r, None
    try:
        lo, hi = (float(v) for v in radius_px)
    except (TypeError, ValueError):
        raise ConfigError(f"radius_px {radius_px!r} must be a radius (px) or a (low, high) range") from None
    if not (math.isfinite(lo) and math.isfinite(hi) and 0 < lo <= hi):
        raise ConfigError(f"radius_px range {radius_px} must be 0 < low <= high (px)")
    return hi, (lo, hi)


def _detector(
    detector: DetectorSpec | None,
    radius_px: float | tuple[float, float] | None,
    polarity: str,
    template: ArrayLike | None,
    frames: np.ndarray | SequenceFrames,
    bit_depth: int | None,
    pixel_um: tuple[float, float] | None,
) -> tuple[DetectorSpec, ArrayLike | None, str | None]:
    """Return the detector in px, its template (learnt for ``zncc``) and the line of the automatic choice.

    Without ``detector``, the choice of ``experiment=track``: ``kind="auto"``, resolved
    from ``frames`` (one frame or the sequence's first frames) with what ``radius_px`` and
    ``polarity`` fix. ``radius_um`` is turned into px with the sequence's calibration, and
    refused without one.
    """
    if polarity not in ("auto", *POLARITIES):
        raise ConfigError(f"polarity {polarity!r}: expected 'auto', 'bright' or 'dark'")
    hint, span = _radius_hint(radius_px)
    if detector is not None and (hint is not None or polarity != "auto"):
        raise ConfigError(
            "give the detector's sizes and polarity either in detector=DetectorSpec(...) or as "
            "radius_px= and polarity=, not both"
        )
    spec = detector if detector is not None else DetectorSpec(kind="auto")
    if spec.radius_um is not None:
        if pixel_um is None:
            raise ConfigError(
                f"detector radius_um {tuple(spec.radius_um)} um needs the frames' calibration, and they "
                "carry none: give radius_px, or an ImageSequence read with pixel_um (um/px)"
            )
        spec = spec.in_px(pixel_um)
    spec, line = resolve(spec, frames, radius_px=hint, polarity=polarity)
    if span is not None and spec.kind == "hough":  # a range given: the Hough radii as given
        spec = replace(spec, radius_px=span, min_dist_px=max(1.6 * span[0], 3.0))
    if template is not None:
        tmpl = checked_image(template, name="template")
        if tmpl.dtype != np.bool_ and np.issubdtype(tmpl.dtype, np.integer):
            template = _levels(tmpl, bit_depth, "template", warn=False)
    if spec.kind == "zncc" and template is None:
        template = bead_template(frames[0] if frames.ndim == 3 else frames, spec)
    return spec, template, line


def _detector_record(spec: DetectorSpec, line: str | None) -> dict[str, Any]:
    """``attrs["detector"]``: the detector run and, when it was chosen, the line saying why."""
    polarity = spec.polarity if spec.kind == "spots" else None  # the other detectors take either
    return {"kind": spec.kind, "polarity": polarity, "radius_px": list(spec.radius_px), "choice": line}


def _batch(
    frames: Frames, spec: DetectorSpec, template: ArrayLike | None, workers: int = 1, pool: str = "threads"
) -> pd.DataFrame:
    """Return every frame's features, in frame order; ``workers`` threads or processes detect frames."""
    return joined_by_frame(detect_frames(frames, spec, template=template, workers=workers, pool=pool))


def _batch_and_link(
    frames: Frames,
    spec: DetectorSpec,
    template: ArrayLike | None,
    workers: int,
    pool: str,
    tracker: TrackerSpec,
) -> tuple[pd.DataFrame, tuple[pd.DataFrame, dict[str, int]]]:
    """Return :func:`_batch`'s features and the engine's tracks of them, each frame linked once detected."""
    tables: list[pd.DataFrame] = []

    def kept(stream: Iterator[pd.DataFrame]) -> Iterator[np.ndarray]:
        for table in stream:
            tables.append(table)
            xy = table[["x", "y"]].to_numpy(dtype=np.float64)
            # in the order checked_detections gives run_tracker: by y, then x (stable)
            yield xy[np.lexsort((xy[:, 0], xy[:, 1]))]

    stream = detect_frames(frames, spec, template=template, workers=workers, pool=pool)
    linked = link_as_detected(kept(stream), tracker, frames)
    return joined_by_frame(tables), linked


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
    radius_px: float | tuple[float, float] | None = None,
    polarity: str = "auto",
    detector: DetectorSpec | None = None,
    template: ArrayLike | None = None,
    frame_no: int | None = None,
    bit_depth: int | None = None,
) -> pd.DataFrame:
    """Locate the particles of one frame, as trackpy's ``locate``; the detector chosen from the frame.

    Parameters
    ----------
    frame : array_like, shape (H, W)
        Grey frame: uint8, uint16 (scaled by their range, or by ``bit_depth``), float in
        [0, 1], or a wider integer type with ``bit_depth``.
    radius_px : float or (float, float), optional
        The particles' radius (px; trackpy's ``diameter / 2``), or a range of radii for the
        Hough transform. Estimated from the frame when omitted.
    polarity : {"auto", "bright", "dark"}
        Particles brighter or darker than the background (trackpy's ``invert=True`` is
        ``"dark"``); ``"auto"`` estimates it.
    detector : DetectorSpec, optional
        Every parameter of the detector (px), instead of the automatic choice:
        ``DetectorSpec()`` is the refined circular Hough transform of the paper,
        ``DetectorSpec(kind="spots", polarity="dark")`` small dark spots (Crocker & Grier).
        Not with ``radius_px`` or ``polarity``. Sizes in um (``radius_um``) need a
        calibration, which a bare frame lacks: :func:`batch` or :func:`track` on an
        ImageSequence convert them.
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
        One row per particle, sorted by ``y_px`` then ``x_px``: ``x_px``, ``y_px``
        (sub-pixel, px), ``r_px`` (radius, px: the Hough radius, the contour's equivalent
        radius, the spot locator's disk, or for ``zncc`` the middle of
        ``detector.radius_px``) and ``frame`` (int) when ``frame_no`` is given.
        ``attrs["detector"]``: the detector's kind, polarity and radii (px), and
        ``choice``, the line saying what the automatic choice saw (None when
        ``detector`` was given). trackpy's ``mass``, ``size`` and ``ecc`` are not
        computed: a bright-field bead's dark rim and bright centre make them mean little.

    Raises
    ------
    InvalidImageError
        A frame that is not 2-D (a sequence: the message names :func:`batch`), float
        outside [0, 1] or with NaN pixels, an integer type wider than 16 bits without
        ``bit_depth``, a level outside ``bit_depth``'s range, or (automatic choice) no
        particle standing out of the noise.
    ConfigError
        A ``bit_depth`` that does not fit the frame's type, a detector in um, an unknown
        polarity, a radius that is not > 0, or ``detector`` together with ``radius_px``
        or ``polarity``.

    References
    ----------
    R.-J. Chang and Y.-C. Chien, Actuators 7(2):27, 2018, Section 4.2 (centroids by
    edge detection and the circular Hough transform); R. O. Duda and P. E. Hart,
    Commun. ACM 15:11, 1972 (the Hough transform for circles); J. C. Crocker and
    D. G. Grier, J. Colloid Interface Sci. 179:298, 1996 (sub-pixel feature location,
    and the table layout trackpy follows).

    Examples
    --------
    Two dark spots of 2 px (sigma) on a grey frame:

    >>> import numpy as np
    >>> import workbench as wb
    >>> yy, xx = np.mgrid[0:60, 0:80]
    >>> frame = np.full((60, 80), 0.6)
    >>> for x0, y0 in ((20.3, 15.6), (55.0, 40.2)):
    ...     frame -= 0.3 * np.exp(-((xx - x0) ** 2 + (yy - y0) ** 2) / (2 * 2.0**2))
    >>> features = wb.tracking.locate(frame, frame_no=1)
    >>> list(features.columns)
    ['x_px', 'y_px', 'r_px', 'frame']
    >>> features[["x_px", "y_px"]].round(1).values.tolist()
    [[20.3, 15.6], [55.0, 40.2]]
    >>> features.attrs["detector"]["kind"], features.attrs["detector"]["polarity"]
    ('spots', 'dark')

    The paper's beads with the paper's detector (the refined Hough transform):

    >>> scene = wb.synth.Scene(beads=(wb.synth.Bead(40.3, 30.6, 40.0, 20.0),
    ...                               wb.synth.Bead(100.0, 70.2, 40.0, 20.0)), shape=(100, 140))
    >>> camera = wb.synth.Camera(width_px=140, height_px=100)
    >>> beads = camera.quantise(wb.synth.render(scene, wb.synth.Optics(), 20.0))
    >>> hough = wb.tracking.locate(beads, detector=wb.tracking.DetectorSpec())
    >>> hough[["x_px", "y_px"]].round(0).values.tolist()
    [[40.0, 31.0], [100.0, 70.0]]

    The same 8-bit levels held as int32 (numpy arithmetic gives them) need their bit depth:

    >>> wide = beads.astype(np.int32)
    >>> wb.tracking.locate(wide, bit_depth=8).equals(wb.tracking.locate(beads))
    True
    """
    arr = _one_frame(frame, bit_depth)
    spec, template, line = _detector(detector, radius_px, polarity, template, arr, bit_depth, None)
    features = with_unit_names(_locate(arr, spec, template, frame_no))
    features.attrs["detector"] = _detector_record(spec, line)
    return features


def batch(
    frames: Any,
    *,
    radius_px: float | tuple[float, float] | None = None,
    polarity: str = "auto",
    detector: DetectorSpec | None = None,
    template: ArrayLike | None = None,
    bit_depth: int | None = None,
    workers: int = 1,
    pool: str = "threads",
) -> pd.DataFrame:
    """Locate the particles of every frame of a sequence, as trackpy's ``batch``: one table.

    The detector is chosen once, from the first frames (as ``experiment=track`` chooses
    it), and runs on every frame.

    Parameters
    ----------
    frames : ImageSequence, SequenceFrames, array_like of shape (n, H, W), or list of 2-D frames
        Grey frames in time order, frame 1 first (dtypes as :func:`locate` takes them); an
        ImageSequence from :mod:`workbench.io` read whole or opened to stream, or its frames.
    radius_px : float or (float, float), optional
        The particles' radius or range of radii (px), as for :func:`locate`.
    polarity : {"auto", "bright", "dark"}
        The particles' polarity, as for :func:`locate`.
    detector : DetectorSpec, optional
        Every parameter of the detector (px), instead of the automatic choice. Sizes in
        um (``radius_um``) are converted with an ImageSequence's ``pixel_um``, and
        refused when there is none.
    template : array_like, optional
        Bead template for a ``zncc`` detector; learnt from the first frame when omitted.
    bit_depth : int, optional
        The camera's bits per pixel, for integer frames: their levels ``0 .. 2**bit_depth - 1``
        are scaled by ``2**bit_depth - 1``, and a level outside is refused. Required for
        integer types wider than 16 bits (int32, int64, uint32, uint64), whose range no
        camera fills; without it, uint8 and uint16 are scaled by their range (the
        workbench's dtype convention). Not for float frames, already on [0, 1].
    workers : int
        Threads detecting frames at once (default 1: one frame after the other; -1: one per
        core this process may use). Each frame is detected on its own and the tables are
        joined in frame order, so the features are the same, value for value, whatever
        ``workers``; a streamed recording is read a few frames ahead only
        (:func:`~workbench.tracking.detect.detect_frames`). The default keeps a call on one
        core, as when several recordings are tracked side by side; OpenCV's own threads
        (``cv2.setNumThreads``) are left as they are.
    pool : {"threads", "processes"}
        Where ``workers`` > 1 detect: threads of this process (default; no start-up) or
        worker processes (no shared GIL, so more cores do more; a start-up of the pool and
        each frame sent to a worker, for recordings of hundreds of frames or more).

    Returns
    -------
    DataFrame
        The features of every frame, in frame order: ``x_px``, ``y_px``, ``r_px`` (px)
        and ``frame`` (from 1), as :func:`locate` gives them; ``attrs["detector"]`` as
        there.

    Raises
    ------
    InvalidStackError
        Frames that are not a non-empty sequence of equally sized 2-D frames (one 2-D
        frame: the message names :func:`locate`).
    InvalidImageError
        As :func:`locate`, naming the frame.
    ConfigError
        A ``bit_depth`` that does not fit the frames' type, a detector in um for frames
        without a calibration, ``workers`` neither >= 1 nor -1, an unknown ``pool``, or
        options as :func:`locate` refuses them.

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
    (['x_px', 'y_px', 'r_px', 'frame'], [1, 2, 3])
    >>> features.attrs["detector"]["kind"]
    'hough'
    """
    stack, pixel_um = _sequence(frames, bit_depth)
    spec, template, line = _detector(detector, radius_px, polarity, template, stack, bit_depth, pixel_um)
    features = with_unit_names(_batch(stack, spec, template, workers, pool))
    features.attrs["detector"] = _detector_record(spec, line)
    return features


def _given_tracker(tracker: TrackerSpec, search_range_px: float | None, memory: int | None) -> TrackerSpec:
    """Return the linker given whole, refusing a search range or memory given beside it."""
    if search_range_px is not None or memory is not None:
        raise ConfigError(
            "give the linker's search range and memory either in tracker=TrackerSpec(...) or as "
            "search_range_px= and memory=, not both"
        )
    return tracker


def _tracker(
    features: pd.DataFrame,
    tracker: TrackerSpec | None,
    search_range_px: float | None,
    memory: int | None,
    has_frames: bool,
) -> tuple[TrackerSpec, str | None]:
    """Return the linker and the line of its automatic choice (None when ``tracker`` was given)."""
    if tracker is not None:
        return _given_tracker(tracker, search_range_px, memory), None
    if search_range_px is not None and not (math.isfinite(search_range_px) and search_range_px > 0):
        raise ConfigError(f"search_range_px {search_range_px} must be a finite distance > 0 (px)")
    if memory is not None and (int(memory) != memory or memory < 0):
        raise ConfigError(f"memory {memory} must be a whole number of frames >= 0")
    spec = (
        TrackSpec() if memory is None else TrackSpec(memory_frames=int(memory), lap_memory_frames=int(memory))
    )
    chosen, line = choose_linker(measure_displacements(features), spec)
    if search_range_px is not None:
        chosen = replace(chosen, search_radius_px=float(search_range_px))
        line += f"; search radius given: {float(search_range_px):g} px"
    if chosen.kind == "enhanced_pcss" and not has_frames:
        chosen = replace(chosen, kind="pcss")  # the same matching without the templates
        line += "; without the frames, plain PCSS (no template matching)"
    return chosen, line


def link(
    features: pd.DataFrame,
    *,
    search_range_px: float | None = None,
    memory: int | None = None,
    tracker: TrackerSpec | None = None,
    frames: Any = None,
    n_frames: int | None = None,
    bit_depth: int | None = None,
) -> pd.DataFrame:
    """Link features of many frames into tracks: a ``particle`` column, as trackpy's ``link``.

    The linker is chosen from the features' own motion, as ``experiment=track`` chooses
    it (:func:`~workbench.tracking.motion.choose_linker`): a drift that dominates the
    steps is a moving platform, for the paper's enhanced PCSS (plain PCSS without
    ``frames``); otherwise the particles diffuse, for the online LAP linker
    (:class:`~workbench.tracking.lap.LapLinker`) with a search radius of the measured
    drift plus 5 standard deviations of a step and a memory of 100 frames. A
    track that cannot be continued ends and a new feature starts a new track: a lost
    particle is never silently joined to another.

    Parameters
    ----------
    features : DataFrame
        Columns ``frame`` (numbered from 1), ``x_px``, ``y_px`` (px; or trackpy's ``x``,
        ``y``) and others (kept); e.g. :func:`batch`'s table.
    search_range_px : float, optional
        Farthest a particle moves between two frames (px; trackpy's ``search_range``);
        measured when omitted.
    memory : int, optional
        Frames a particle may vanish for and keep its track (trackpy's ``memory``;
        default 100, the LAP linker's gap closing). The PCSS linkers, chosen for a
        drifting platform, end a track at a missed frame.
    tracker : TrackerSpec, optional
        Every parameter of the linker (px, deg, frames), instead of the automatic
        choice: ``TrackerSpec()`` is the paper's enhanced PCSS. Not with
        ``search_range_px`` or ``memory``.
    frames : ImageSequence, SequenceFrames, array_like of shape (n, H, W), or list of 2-D frames, optional
        The frames the features came from (dtypes as :func:`locate` takes them),
        frame ``k`` at index ``k - 1``; enhanced PCSS matches templates in them.
    n_frames : int, optional
        Frames to link over (default: the frames' count, else the last feature frame).
    bit_depth : int, optional
        The camera's bits per pixel for integer ``frames``, as for :func:`locate`;
        required for integer types wider than 16 bits, on whose range the templates
        would be flat.

    Returns
    -------
    DataFrame
        Columns ``frame, particle, x_px, y_px`` (px) and the features' other columns,
        sorted by particle then frame; particles are numbered from 0 by first
        appearance. A position that enhanced PCSS found by template matching, where
        no feature was, has NaN in the features' other columns. ``attrs``:
        ``"linker"`` (kind, search range in px, memory in frames, and ``choice``, the
        line saying what the automatic choice measured; None when ``tracker`` was
        given), ``"link_stats"`` (PCSS acceptances, fallbacks tried and found, tracks
        ended) and the features' ``"detector"`` when they carry one.

    Raises
    ------
    ConfigError
        Features without ``frame``, ``x_px`` or ``y_px``, frames numbered below 1,
        ``enhanced_pcss`` without ``frames``, a ``bit_depth`` that does not fit them, a
        search range or memory out of range, or ``tracker`` with them.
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
    Sin. 21:430, 2005 (PCSS); D. B. Allan et al., trackpy (``link``: ``search_range``,
    ``memory``); J. C. Crocker and D. G. Grier, J. Colloid Interface Sci. 179:298, 1996.

    Examples
    --------
    >>> import pandas as pd
    >>> import workbench as wb
    >>> features = pd.DataFrame({"frame": [1, 1, 2, 2], "x_px": [10.0, 50.0, 12.0, 51.0],
    ...                          "y_px": [10.0, 40.0, 11.0, 42.0], "r_px": [8.0, 9.0, 8.0, 9.0]})
    >>> tracks = wb.tracking.link(features, tracker=wb.tracking.TrackerSpec(kind="nearest"))
    >>> list(tracks.columns)
    ['frame', 'particle', 'x_px', 'y_px', 'r_px']
    >>> tracks["particle"].tolist(), tracks["x_px"].tolist(), tracks["r_px"].tolist()
    ([0, 0, 1, 1], [10.0, 12.0, 50.0, 51.0], [8.0, 8.0, 9.0, 9.0])
    >>> tracks.attrs["link_stats"]["tracks_ended"]
    0

    Without a tracker, the linker is chosen from the motion: here both features move by
    about (1.5, 1.5) px, a drift that dominates the steps, so PCSS (enhanced with frames):

    >>> tracks = wb.tracking.link(features, search_range_px=5.0)
    >>> tracks.attrs["linker"]["kind"], tracks.attrs["linker"]["search_range_px"]
    ('pcss', 5.0)
    """
    plain = with_plain_names(features)
    checked_detections(plain)  # the columns and frame numbers, refused before anything is chosen
    stack = _sequence(frames, bit_depth)[0] if frames is not None else None
    spec, line = _tracker(plain, tracker, search_range_px, memory, stack is not None)
    tracks = _link(plain, spec, stack, n_frames)
    tracks.attrs["linker"] = _linker_record(spec, line)
    if "detector" in features.attrs:
        tracks.attrs["detector"] = features.attrs["detector"]
    return tracks


def _linker_record(spec: TrackerSpec, line: str | None) -> dict[str, Any]:
    """``attrs["linker"]``: the linker run and, when it was chosen, the line saying why."""
    memory = spec.gap_memory_frames
    return {"kind": spec.kind, "search_range_px": spec.search_radius_px, "memory": memory, "choice": line}


def _link(
    features: pd.DataFrame,
    tracker: TrackerSpec,
    frames: Frames | None,
    n_frames: int | None,
    linked: tuple[pd.DataFrame, dict[str, int]] | None = None,
) -> pd.DataFrame:
    """Return the engine's tracks of plain-named ``features``, with their other columns, in the API names.

    ``linked``: the tracks and counters already linked (:func:`_batch_and_link`), else linked here.
    """
    tracks, stats = linked or run_tracker(features, tracker, frames=frames, n_frames=n_frames)
    tracks = tracks.astype({"frame": np.int64, "particle": np.int64, "x": np.float64, "y": np.float64})
    extra = [c for c in features.columns if c not in (*_KEYS, "particle")]
    if extra:
        # The linkers copy a feature's position exactly, so (frame, x, y) finds its row.
        keys = features[[*_KEYS, *extra]].astype({"frame": np.int64, "x": np.float64, "y": np.float64})
        keys = keys.drop_duplicates(_KEYS)
        tracks = tracks.merge(keys, on=_KEYS, how="left", validate="many_to_one")
    tracks = with_unit_names(tracks)
    tracks.attrs["link_stats"] = dict(stats)
    return tracks


def track(
    frames: Any,
    *,
    radius_px: float | tuple[float, float] | None = None,
    polarity: str = "auto",
    search_range_px: float | None = None,
    memory: int | None = None,
    detector: DetectorSpec | None = None,
    tracker: TrackerSpec | None = None,
    template: ArrayLike | None = None,
    bit_depth: int | None = None,
    workers: int = 1,
    pool: str = "threads",
) -> pd.DataFrame:
    """Track the particles of a sequence: :func:`batch`, then :func:`link`, as ``experiment=track`` does.

    With no options, the detector is chosen from the first frames and the linker from
    the features' own motion, as ``experiment=track`` chooses them: the same tracks.

    Parameters
    ----------
    frames : ImageSequence, SequenceFrames, array_like of shape (n, H, W), or list of 2-D frames
        Grey frames in time order, frame 1 first (dtypes as :func:`locate` takes them); an
        ImageSequence from :mod:`workbench.io` read whole or opened to stream (its frames
        are then read one at a time), or its frames. One 2-D frame is refused: pass
        ``frame[np.newaxis]`` for a sequence of one, or call :func:`locate`.
    radius_px : float or (float, float), optional
        The particles' radius or range of radii (px), as for :func:`locate`.
    polarity : {"auto", "bright", "dark"}
        The particles' polarity, as for :func:`locate`.
    search_range_px : float, optional
        Farthest a particle moves between two frames (px), as for :func:`link`.
    memory : int, optional
        Frames a particle may vanish for, as for :func:`link`.
    detector : DetectorSpec, optional
        Every parameter of the detector (px), instead of the automatic choice. Sizes in
        um (``radius_um``) are converted with an ImageSequence's ``pixel_um``, and
        refused when there is none.
    tracker : TrackerSpec, optional
        Every parameter of the linker (px, deg), instead of the automatic choice.
    template : array_like, optional
        Bead template for a ``zncc`` detector; learnt from the first frame when omitted.
    bit_depth : int, optional
        The camera's bits per pixel, for integer frames: their levels ``0 .. 2**bit_depth - 1``
        are scaled by ``2**bit_depth - 1``, and a level outside is refused. Required for
        integer types wider than 16 bits (int32, int64, uint32, uint64), whose range no
        camera fills; without it, uint8 and uint16 are scaled by their range (the
        workbench's dtype convention). Not for float frames, already on [0, 1].
    workers : int
        Frames detected at once, as for :func:`batch` (default 1; -1: one per core); the
        tracks are the same whatever it is (the linking runs in this thread). With a
        ``tracker`` of kind ``nearest``, ``pcss`` or ``enhanced_pcss``, each frame is
        linked as soon as it is detected, while the workers detect the next ones.
    pool : {"threads", "processes"}
        Where the workers detect, as for :func:`batch`.

    Returns
    -------
    DataFrame
        Tracks ``frame`` (from 1), ``particle``, ``x_px``, ``y_px`` and ``r_px`` (px), as
        :func:`link` returns them; ``attrs``: ``"detector"`` (as :func:`locate`),
        ``"linker"`` and ``"link_stats"`` (as :func:`link`).

    Raises
    ------
    InvalidStackError
        Frames that are not a non-empty sequence of equally sized 2-D frames (one 2-D
        frame: the message says what to pass).
    InvalidImageError
        Float frames outside [0, 1] or with NaN pixels, an integer type wider than 16
        bits without ``bit_depth``, a level outside ``bit_depth``'s range (naming the
        frame where the frames are in memory; a streamed recording's are checked as
        :mod:`workbench.io` reads them), or no particle standing out of the noise.
    ConfigError
        A ``bit_depth`` that does not fit the frames' type, a detector in um for frames
        without a calibration, ``workers`` neither >= 1 nor -1, an unknown ``pool``, or
        options as :func:`locate` and :func:`link` refuse them.

    References
    ----------
    R.-J. Chang and Y.-C. Chien, Actuators 7(2):27, 2018, Section 4 and Figure 10
    (enhanced PCSS); J. C. Crocker and D. G. Grier, J. Colloid Interface Sci.
    179:298, 1996; N. Chenouard et al., Nat. Methods 11:281, 2014 (the scores of
    :func:`~workbench.tracking.scores.score_tracks`).

    Examples
    --------
    >>> import workbench as wb
    >>> seq = wb.synth.sequence(seed=1, n_frames=6, noise=wb.synth.NoiseSpec())
    >>> tracks = wb.tracking.track(seq)
    >>> sorted(tracks["frame"].unique().tolist())
    [1, 2, 3, 4, 5, 6]
    >>> tracks.attrs["detector"]["kind"], tracks.attrs["linker"]["kind"]
    ('hough', 'enhanced_pcss')
    >>> scores = wb.tracking.score_tracks(seq.truth, tracks)
    >>> bool(scores.alpha > 0.9), scores.id_switches
    (True, 0)
    """
    stack, pixel_um = _sequence(frames, bit_depth)
    spec, template, line = _detector(detector, radius_px, polarity, template, stack, bit_depth, pixel_um)
    if tracker is not None and tracker.kind in FRAME_TO_FRAME_KINDS:
        chosen, why = _given_tracker(tracker, search_range_px, memory), None
        features, linked = _batch_and_link(stack, spec, template, workers, pool, chosen)
    else:
        features = _batch(stack, spec, template, workers, pool)
        chosen, why = _tracker(features, tracker, search_range_px, memory, True)
        linked = None
    tracks = _link(features, chosen, stack, len(stack), linked)
    tracks.attrs["detector"] = _detector_record(spec, line)
    tracks.attrs["linker"] = _linker_record(chosen, why)
    return tracks
