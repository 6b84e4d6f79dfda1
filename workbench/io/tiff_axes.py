"""Which planes of a multi-dimensional TIFF make the frames of a stack or a sequence, and its calibration.

A Micro-Manager OME-TIFF or an ImageJ hyperstack holds more than one axis besides
the image plane (tifffile names them: ``Z`` focus, ``C`` channel, ``T`` time, ``Q``
or ``I`` for a plain multi-page file). The frames run along one axis; every other
axis must have one plane, or be fixed by ``select`` (``{"C": 1}``: the second
channel). A file with two varying axes and no ``select`` is refused rather than read
as interleaved planes.

A file with several image series (a multi-position acquisition: one series per
stage position) is read one series at a time, chosen by ``series``.

The calibration is the file's own, each value with the metadata it came from
(:class:`TiffLayout`'s ``*_source``), and none when the file records none:

* pixel size (um/px): OME ``PhysicalSizeX/Y`` (read with ``ome-types``), else ImageJ's
  resolution in its ``unit`` (``yunit`` for y when given), else Micro-Manager's
  ``PixelSize_um`` (summary, with ``PixelAspect``) or ``PixelSizeUm`` (the image's tag);
* frame interval (s), when the frames run along ``T`` (or a plain page axis): the OME
  planes' ``DeltaT`` (the median step, its spread noted when uneven), else OME
  ``TimeIncrement``, else ImageJ ``finterval`` (in ``tunit``), else Micro-Manager's
  ``Interval_ms`` or the images' ``ElapsedTime-ms``;
* Z step (um), when the frames run along ``Z`` (or a plain page axis): OME
  ``PhysicalSizeZ``, else the OME planes' ``PositionZ``, else ImageJ ``spacing``, else
  Micro-Manager's ``z-step_um``;
* Z of each frame (um), when the frames run along ``Z`` (or a plain page axis) and the
  file records where each plane was taken: the OME planes' ``PositionZ`` (in a length
  unit), else Micro-Manager's per-image ``ZPositionUm`` (or a ``position`` entry with a
  ``z``); used only when every frame has one and they rise or fall throughout. ImageJ's
  metadata records a ``spacing`` only, the step above, not the planes' own Z.

The camera's bit depth, where the file records it, is OME ``SignificantBits``
(see :mod:`workbench.io.bit_depth`). tifffile's own log lines on a damaged file are
held back while the workbench reads (:func:`quiet_tifffile`): the reader's one-line
error says what went wrong.
"""

from __future__ import annotations

import logging
import math
import threading
from collections.abc import Iterator, Mapping, Sequence
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any, cast

import numpy as np
import tifffile

from workbench.errors import ConfigError, DataReadError, InvalidStackError

#: Length units of OME (``ome-types``' ``UnitsLength`` values) and of ImageJ's ``unit``, in um.
UM_PER_UNIT = {
    "m": 1e6,
    "dm": 1e5,
    "cm": 1e4,
    "mm": 1e3,
    "µm": 1.0,
    "um": 1.0,
    "micron": 1.0,
    "microns": 1.0,
    "nm": 1e-3,
    "pm": 1e-6,
    "Å": 1e-4,
    "in": 25400.0,
    "inch": 25400.0,
}

#: Time units of OME (``UnitsTime`` values) and of ImageJ's ``tunit``, in s.
S_PER_UNIT = {
    "s": 1.0,
    "sec": 1.0,
    "ds": 0.1,
    "cs": 0.01,
    "ms": 1e-3,
    "msec": 1e-3,
    "µs": 1e-6,
    "us": 1e-6,
    "ns": 1e-9,
    "min": 60.0,
    "h": 3600.0,
    "hour": 3600.0,
    "d": 86400.0,
}

#: Frame axes along which a file's interval applies (time, or a plain run of pages) and its Z step.
TIME_AXES = ("T", "I", "Q")
Z_AXES = ("Z", "I", "Q")

#: Relative spread of the intervals (or Z steps) between frames above which they are called uneven.
UNEVEN = 0.01

_QUIET_LOCK = threading.Lock()
_quiet_depth = 0
_quiet_saved_level = logging.NOTSET


@contextmanager
def quiet_tifffile() -> Iterator[None]:
    """Hold back tifffile's log records (a damaged file's ERROR lines) while the workbench reads.

    The ``tifffile`` logger's level is raised to CRITICAL on entry and put back on the
    way out of the outermost of nested (or interleaved, as generators are) uses; the
    reader's own error then is the one line the user sees.

    Examples
    --------
    >>> import logging
    >>> from workbench.io.tiff_axes import quiet_tifffile
    >>> logger = logging.getLogger("tifffile")
    >>> before = logger.level
    >>> with quiet_tifffile():
    ...     logger.isEnabledFor(logging.ERROR)
    False
    >>> logger.level == before
    True
    """
    global _quiet_depth, _quiet_saved_level
    logger = logging.getLogger("tifffile")
    with _QUIET_LOCK:
        if _quiet_depth == 0:
            _quiet_saved_level = logger.level
            logger.setLevel(logging.CRITICAL)
        _quiet_depth += 1
    try:
        yield
    finally:
        with _QUIET_LOCK:
            _quiet_depth -= 1
            if _quiet_depth == 0:
                logger.setLevel(_quiet_saved_level)


@dataclass(frozen=True, kw_only=True)
class FileCalibration:
    """What a TIFF records of its calibration: values and where they came from (None: not recorded).

    The attributes are described with :class:`TiffLayout`, which has them all.
    """

    pixel_um: tuple[float, float] | None = None
    pixel_um_source: str | None = None
    frame_interval_s: float | None = None
    frame_interval_source: str | None = None
    z_step_um: float | None = None
    z_step_source: str | None = None
    significant_bits: int | None = None
    z_positions_um: tuple[float, ...] | None = None
    z_positions_source: str | None = None


@dataclass(frozen=True)
class TiffLayout(FileCalibration):
    """The frames of a TIFF's series, and the calibration the file records.

    Attributes
    ----------
    axes : str
        Every axis of the series, one-plane ones included (tifffile's
        ``get_axes(False)``: ``"TZCYX"`` for an OME-TIFF, ``"QYX"`` for a plain one).
    shape : tuple of int
        Its shape.
    frame_axis : str or None
        The axis the frames run along (None for a single plane).
    planes : ndarray of int
        Flat index (over the axes before the image plane) of each frame, in order.
    rgb : bool
        Frames carry 3 or 4 samples per pixel (``...YXS``).
    pages_are_planes : bool
        One TIFF page per plane, so a frame is read as one page; otherwise (a single
        page holding planar samples) the series is read whole.
    z_step_um : float or None
        Focus step (um) from the file when the frames run along ``Z`` (or a plain page axis).
    notes : tuple of str
        What was chosen, for the stack's record.
    significant_bits : int or None
        OME ``SignificantBits``: the bits per pixel the camera digitised.
    series : int
        Which of the file's image series (0 for a file with one).
    pixel_um : (float, float) or None
        Calibration (x, y) in um per px from the file; None when it records none.
    frame_interval_s : float or None
        Time between frames (s) from the file, when the frames run along ``T`` (or a
        plain page axis).
    pixel_um_source, frame_interval_source, z_step_source : str or None
        The metadata each value came from (``"OME PhysicalSizeX/Y"``, ``"ImageJ
        resolution (micron)"``, ``"OME Plane DeltaT (median of 49 intervals)"``, ...);
        None with the value.
    z_positions_um : tuple of float or None
        Z of each frame (um) as the file recorded it (OME ``PositionZ``, Micro-Manager
        ``ZPositionUm``), strictly rising or falling; None when the file records none.
    z_positions_source : str or None
        The metadata ``z_positions_um`` came from; None with the value.
    data_offset : int or None
        Where the series' pixels start in the file (bytes), when they are stored as one
        uncompressed C-ordered block of grey planes (tifffile's ``series.dataoffset``); a
        frame is then read at its own offset, without listing the file's pages. None otherwise.
    plane_dtype : str or None
        The stored pixels' type with the file's byte order (``"<u2"``), with ``data_offset``.
    """

    axes: str
    shape: tuple[int, ...]
    frame_axis: str | None
    planes: np.ndarray
    rgb: bool
    pages_are_planes: bool
    notes: tuple[str, ...]
    series: int = 0
    data_offset: int | None = None
    plane_dtype: str | None = None

    @property
    def n_frames(self) -> int:
        """Number of frames."""
        return int(self.planes.size)


def tiff_layout(path: Path, select: Mapping[str, int] | None = None, series: int | None = None) -> TiffLayout:
    """Return the :class:`TiffLayout` of ``path``, with ``select`` fixing axes other than the frames'.

    ``series`` picks one image series of a file that has several (positions of a
    multi-position acquisition, or pages of different sizes); None accepts a file of
    one series only.

    Raises
    ------
    DataReadError
        Not a readable TIFF, or no image data.
    InvalidStackError
        Several image series without ``series``, or two varying axes without ``select``.
    ConfigError
        ``select`` names an axis the file does not have, or an index outside it; a
        ``series`` outside the file's.
    """
    chosen_select = checked_select(select)
    try:
        with quiet_tifffile(), tifffile.TiffFile(path) as tif:
            if len(tif.series) == 0:
                raise DataReadError(f"cannot read {path}: no image data")
            n_series = len(tif.series)
            k = _series_index(path, n_series, series, bool(tif.is_ome))
            chosen = tif.series[k]
            # every axis the file declares, one-plane ones too (tifffile's series.axes drops them)
            axes, shape = chosen.get_axes(False), tuple(int(s) for s in chosen.get_shape(False))
            shown, n_pages = chosen.axes, len(chosen.pages)
            samples = int(chosen.keyframe.samplesperpixel)
            if axes.endswith("S") and shape[-1] == 1:  # one sample per pixel: grey
                axes, shape = axes[:-1], shape[:-1]
            rgb = axes.endswith("YXS") and shape[-1] in (3, 4) and samples > 1
            n_plane_axes = 3 if rgb else 2
            outer_axes, outer_shape = axes[:-n_plane_axes], shape[:-n_plane_axes]
            frame_axis, index, notes = _choose(path, outer_axes, outer_shape, chosen_select, shown)
            fixed = {a: int(i[0]) for a, i in zip(outer_axes, index, strict=True) if a != frame_axis}
            planes = (
                np.ravel_multi_index(np.meshgrid(*index, indexing="ij"), outer_shape).ravel()
                if outer_axes
                else np.zeros(1, np.intp)
            )
            pages_are_planes = n_pages == int(np.prod(outer_shape, dtype=np.int64))
            block = _contiguous_block(tif, chosen) if pages_are_planes and not rgb else None
            found = _calibration(tif, k, frame_axis, fixed, outer_shape[outer_axes.index(frame_axis)]
                                 if frame_axis else 1, planes if pages_are_planes else None)  # fmt: skip
    except (DataReadError, InvalidStackError, ConfigError):
        raise
    except Exception as exc:  # tifffile raises several types for corrupt files
        raise DataReadError(f"cannot read {path}: {exc}") from exc
    notes = [f"series {k} of {n_series}", *notes] if n_series > 1 else notes
    offset, plane_dtype = block if block is not None else (None, None)
    return TiffLayout(
        axes,
        shape,
        frame_axis,
        planes,
        rgb,
        pages_are_planes,
        tuple(notes),
        k,
        offset,
        plane_dtype,
        **vars(found),
    )


def _contiguous_block(tif: tifffile.TiffFile, series: tifffile.TiffPageSeries) -> tuple[int, str] | None:
    """Return (offset, dtype) of a series stored as one uncompressed block of whole bytes, else None."""
    page = series.keyframe
    dtype = np.dtype(series.dtype)
    whole = page.bitspersample == 8 * dtype.itemsize and page.fillorder == 1
    plain = page.compression == 1 and page.predictor == 1
    if series.dataoffset is None or not (whole and plain):
        return None
    return int(series.dataoffset), dtype.newbyteorder(tif.byteorder).str


def _series_index(path: Path, n_series: int, series: int | None, ome: bool) -> int:
    """Return the series to read: ``series`` checked against the file's ``n_series``.

    An OME-TIFF of several series holds several images (stage positions); another TIFF
    has several when its pages differ in size or type.
    """
    if series is None:
        if n_series > 1:
            what = "image series (stage positions)" if ome else "series: its pages differ in size or type"
            raise InvalidStackError(
                f"{path} holds {n_series} {what}; choose one with dataset.series=0..{n_series - 1}"
            )
        return 0
    if isinstance(series, bool) or not isinstance(series, int | np.integer) or not 0 <= series < n_series:
        raise ConfigError(f"series {series!r} lies outside the {n_series} image series of {path}")
    return int(series)


def refuse_select(select: Mapping[str, int] | None, path: Path, series: int | None = None) -> None:
    """ConfigError when a ``select`` or a ``series`` is given for ``path``, not a TIFF (a folder, a video)."""
    if select:
        raise ConfigError(f"select {dict(select)} applies to a multi-dimensional TIFF; {path} is not one")
    if series is not None:
        raise ConfigError(f"series {series} applies to a TIFF of several image series; {path} is not one")


def checked_select(select: Mapping[str, int] | None) -> dict[str, int]:
    """``select`` as a dict of axis letter to plane index; ConfigError for anything else."""
    if select is None:
        return {}
    if not isinstance(select, Mapping):
        raise ConfigError(f"select {select!r} must map axis letters to plane indices, e.g. {{C: 1}}")
    out = {}
    for key, value in select.items():
        if not (isinstance(key, str) and len(key) == 1 and key.isalpha()):
            raise ConfigError(f"select key {key!r} must be one axis letter (Z, C, T...)")
        if isinstance(value, bool) or not isinstance(value, int | np.integer):
            raise ConfigError(f"select {key}={value!r} must be a whole plane index")
        out[key.upper()] = int(value)
    return out


def _choose(
    path: Path, axes: str, shape: tuple[int, ...], select: dict[str, int], shown: str
) -> tuple[str | None, list[np.ndarray], list[str]]:
    """Return the frame axis, the index taken along each outer axis, and the notes to record.

    ``axes`` and ``shape`` are every outer axis, one-plane ones included; ``shown`` is
    tifffile's axes of the series without them, for messages.
    """
    sizes = " x ".join(f"{a}={s}" for a, s in zip(axes, shape, strict=True) if s > 1)
    for key, value in select.items():
        if key not in axes:
            raise ConfigError(f"select names axis {key!r}; {path} has axes {axes or 'none'} besides YX")
        size = shape[axes.index(key)]
        if not 0 <= int(value) < size:
            raise ConfigError(f"select {key}={value} lies outside axis {key} of {path} (0..{size - 1})")
    varying = [a for a, s in zip(axes, shape, strict=True) if s > 1 and a not in select]
    if len(varying) > 1:
        fix = ",".join(f"{a}:0" for a in varying[1:])
        raise InvalidStackError(
            f"{path} has {len(varying)} varying axes ({sizes}); choose one plane of all but the "
            f"frames' axis with select, e.g. dataset.select={{{fix}}}"
        )
    free = [a for a in axes if a not in select]
    frame_axis = varying[0] if varying else (free[0] if free else None)
    index = [_along(a, s, select, frame_axis) for a, s in zip(axes, shape, strict=True)]
    notes = []
    if select or sum(s > 1 for s in shape) > 1:
        chosen = "".join(f", {a}={v}" for a, v in select.items())
        notes.append(f"axes {shown} ({sizes}): frames along {frame_axis}{chosen}")
    return frame_axis, index, notes


def _along(axis: str, size: int, select: dict[str, int], frame_axis: str | None) -> np.ndarray:
    """Return the indices taken along one outer axis: the selected plane, all of the frames' axis, or 0."""
    if axis in select:
        return np.array([int(select[axis])])
    return np.arange(size) if axis == frame_axis else np.zeros(1, np.intp)


def _calibration(
    tif: tifffile.TiffFile,
    series: int,
    frame_axis: str | None,
    fixed: dict[str, int],
    n_frames: int,
    pages: np.ndarray | None = None,
) -> FileCalibration:
    """Pixel size, frame interval, Z step and Z positions of the series, each from the first format with it.

    ``fixed`` holds the plane taken of every axis other than the frames' (to find the
    frames' OME planes); ``n_frames`` is the frames' count along ``frame_axis``;
    ``pages`` the series' page of each frame, when each frame is one page (for the
    Micro-Manager per-image metadata).
    """
    ome = _ome_pixels(tif, series)
    imagej = tif.imagej_metadata if tif.is_imagej else None
    mm = _micromanager(tif)
    along_t = frame_axis in TIME_AXES
    along_z = frame_axis in Z_AXES
    pixel = _first(
        (_ome_xy(ome), "OME PhysicalSizeX/Y"),
        _imagej_xy(tif, imagej),
        _mm_xy(tif, mm),
    )
    interval = (
        _first(
            _ome_plane_steps(
                _ome_plane_values(ome, "T", fixed, n_frames, "delta_t", S_PER_UNIT, "s"), "s", "DeltaT"
            ),
            (_ome_time_increment(ome), "OME TimeIncrement"),
            _imagej_interval(imagej),
            _mm_interval(tif, mm, n_frames),
        )
        if along_t
        else (None, None)
    )
    z_planes = (
        _ome_plane_values(ome, "Z", fixed, n_frames, "position_z", UM_PER_UNIT, "µm") if along_z else None
    )
    z_step = (
        _first(
            (_ome_value(ome, "physical_size_z"), "OME PhysicalSizeZ"),
            _ome_plane_steps(z_planes, "um", "PositionZ"),
            _imagej_spacing(imagej),
            (_positive(mm.get("z-step_um")) if mm else None, "Micro-Manager z-step_um"),
        )
        if along_z
        else (None, None)
    )
    positions = (
        _first(
            (z_planes, "OME Plane PositionZ"),
            _mm_z_positions(tif, series, mm, pages, n_frames),
        )
        if along_z
        else (None, None)
    )
    bits = getattr(ome, "significant_bits", None) if ome is not None else None
    return FileCalibration(
        pixel_um=pixel[0],
        pixel_um_source=pixel[1],
        frame_interval_s=interval[0],
        frame_interval_source=interval[1],
        z_step_um=z_step[0],
        z_step_source=z_step[1],
        significant_bits=int(bits) if isinstance(bits, int) and bits > 0 else None,
        z_positions_um=positions[0],
        z_positions_source=positions[1],
    )


def _first(*candidates: tuple[Any, str | None]) -> tuple[Any, str | None]:
    """Return the first (value, source) whose value is known; (None, None) when none is."""
    for value, source in candidates:
        if value is not None:
            return value, source
    return None, None


def _positive(value: object, scale: float | None = 1.0) -> float | None:
    """``value`` times ``scale`` as a finite number > 0, else None (absent, 0, text, unknown unit)."""
    if scale is None or isinstance(value, bool):
        return None
    try:
        out = float(value) * scale  # type: ignore[arg-type]
    except (TypeError, ValueError):
        return None
    return out if math.isfinite(out) and out > 0 else None


def _unit(value: object) -> str:
    """Return a unit as text: an OME enum's value, ImageJ's escaped micro sign read as the sign."""
    text = str(getattr(value, "value", value) if value is not None else "").strip()
    return text.replace("\\u00B5", "µ").replace("\u03bc", "µ")


# --- OME (ome-types) ---------------------------------------------------------------------


def _ome_pixels(tif: tifffile.TiffFile, series: int) -> Any | None:
    """Return the ``Pixels`` of the ``series``-th OME ``Image`` (tifffile's order), parsed by ome-types."""
    if not (tif.is_ome and tif.ome_metadata):
        return None
    from ome_types import from_xml  # imported here: it is slow to import, and only OME files need it

    try:
        images = from_xml(tif.ome_metadata).images
    except Exception:  # ome-types raises several types (pydantic, xsdata) for XML it cannot take
        return None
    return images[series].pixels if series < len(images) else None


def _ome_value(pixels: Any | None, name: str) -> float | None:
    """``PhysicalSize{X,Y,Z}`` of ``pixels`` in um; None when absent or in a unit that is no length."""
    if pixels is None:
        return None
    return _positive(getattr(pixels, name), UM_PER_UNIT.get(_unit(getattr(pixels, f"{name}_unit"))))


def _ome_xy(pixels: Any | None) -> tuple[float, float] | None:
    x, y = _ome_value(pixels, "physical_size_x"), _ome_value(pixels, "physical_size_y")
    return (x, y) if x is not None and y is not None else None


def _ome_time_increment(pixels: Any | None) -> float | None:
    if pixels is None:
        return None
    return _positive(pixels.time_increment, S_PER_UNIT.get(_unit(pixels.time_increment_unit)))


def _ome_plane_steps(
    values: tuple[float, ...] | None, unit: str, label: str
) -> tuple[float | None, str | None]:
    """Return the median step of the frames' OME planes' ``DeltaT`` (s) or ``PositionZ`` (um), named.

    ``values`` are the planes' values in frame order (:func:`_ome_plane_values`); none
    gives no step. Uneven steps are named in the source with their range, in ``unit``.
    """
    if values is None:
        return None, None
    steps = np.diff(values)
    step = float(np.median(steps))
    source = f"OME Plane {label} (median of {steps.size} steps)"
    lo, hi = float(np.min(np.abs(steps))), float(np.max(np.abs(steps)))
    if hi - lo > UNEVEN * abs(step):
        source = f"OME Plane {label} (median of {steps.size} uneven steps, {lo:.4g}-{hi:.4g} {unit})"
    return step, source


def _ome_plane_values(
    pixels: Any | None,
    axis: str,
    fixed: dict[str, int],
    n_frames: int,
    field: str,
    scale: dict[str, float],
    default_unit: str,
) -> tuple[float, ...] | None:
    """Return the frames' OME planes' ``field`` (``delta_t`` in s, ``position_z`` in um), in frame order.

    The planes are those of the frames (every index along ``axis``, the ``fixed`` planes
    of the other axes), one each. None with fewer than two, a missing value, a unit that
    is no time or length (OME's default ``PositionZUnit`` is the stage's ``reference
    frame``), or values that do not rise or fall throughout (finite steps of one sign).
    """
    if pixels is None or n_frames < 2 or not pixels.planes:
        return None
    theirs = {"T": "the_t", "Z": "the_z", "C": "the_c"}
    wanted = {theirs[a]: v for a, v in fixed.items() if a in theirs}
    values: dict[int, float] = {}
    for plane in pixels.planes:
        if any(getattr(plane, k) != v for k, v in wanted.items()):
            continue
        value = getattr(plane, field)
        factor = scale.get(_unit(getattr(plane, f"{field}_unit")) or default_unit)
        if value is None or factor is None:
            return None
        values[int(getattr(plane, theirs[axis]))] = float(value) * factor
    if sorted(values) != list(range(n_frames)):
        return None
    ordered = tuple(values[k] for k in range(n_frames))
    return ordered if _monotonic(ordered) else None


def _monotonic(values: Sequence[float]) -> bool:
    """Return True when ``values`` are finite and rise, or fall, from each to the next."""
    steps = np.diff(np.asarray(values, dtype=np.float64))
    return bool(np.all(np.isfinite(values)) and (np.all(steps > 0) or np.all(steps < 0)))


# --- ImageJ --------------------------------------------------------------------------------


def _imagej_xy(tif: tifffile.TiffFile, meta: dict | None) -> tuple[tuple[float, float] | None, str | None]:
    """(x, y) um per px from ImageJ's resolution tags and its ``unit`` (``yunit`` for y)."""
    if not meta:
        return None, None
    unit = _unit(meta.get("unit", ""))
    y_unit = _unit(meta.get("yunit", "")) or unit
    tags = tif.pages.first.tags
    per_unit = []
    for name in ("XResolution", "YResolution"):
        tag = tags.get(name)
        value = tag.value if tag is not None else None
        per_unit.append(
            value[0] / value[1] if isinstance(value, tuple) and len(value) == 2 and value[1] else 0
        )
    x = _positive(1.0 / per_unit[0], UM_PER_UNIT.get(unit)) if per_unit[0] > 0 else None
    y = _positive(1.0 / per_unit[1], UM_PER_UNIT.get(y_unit)) if per_unit[1] > 0 else None
    if x is None or y is None:
        return None, None
    return (
        x,
        y,
    ), f"ImageJ resolution ({unit})" if y_unit == unit else f"ImageJ resolution ({unit}, {y_unit})"


def _imagej_interval(meta: dict | None) -> tuple[float | None, str | None]:
    if not meta or "finterval" not in meta:
        return None, None
    unit = _unit(meta.get("tunit", "sec")) or "sec"
    return _positive(meta["finterval"], S_PER_UNIT.get(unit)), f"ImageJ finterval ({unit})"


def _imagej_spacing(meta: dict | None) -> tuple[float | None, str | None]:
    if not meta or "spacing" not in meta:
        return None, None
    unit = _unit(meta.get("zunit", "")) or _unit(meta.get("unit", ""))
    return _positive(meta["spacing"], UM_PER_UNIT.get(unit)), f"ImageJ spacing ({unit})"


# --- Micro-Manager (tifffile's micromanager_metadata) ----------------------------------------


def _micromanager(tif: tifffile.TiffFile) -> dict | None:
    """Micro-Manager's summary metadata (the file's header, through tifffile), or None."""
    if not tif.is_micromanager:
        return None
    meta = tif.micromanager_metadata or {}
    summary = meta.get("Summary")
    if isinstance(summary, dict) and isinstance(summary.get("Summary"), dict):  # 2.0 nests it
        summary = summary["Summary"]
    return summary if isinstance(summary, dict) else {}


def _mm_image_tag(tif: tifffile.TiffFile, page: int) -> dict:
    """Return the ``MicroManagerMetadata`` tag of page ``page`` (its per-image metadata), or {}."""
    try:
        tag = cast("tifffile.TiffPage", tif.pages[page]).tags.get("MicroManagerMetadata")
    except (IndexError, AttributeError):
        return {}
    value = tag.value if tag is not None else None
    return value if isinstance(value, dict) else {}


def _mm_z_positions(
    tif: tifffile.TiffFile, series: int, summary: dict | None, pages: np.ndarray | None, n_frames: int
) -> tuple[tuple[float, ...] | None, str | None]:
    """Micro-Manager's per-image ``ZPositionUm`` (or ``position`` ``z``) of each frame's page (um).

    (None, None) unless the file is Micro-Manager's with one series (its pages are the
    file's), each frame is one page, and every frame records a Z, rising or falling throughout.
    """
    if summary is None or pages is None or n_frames < 2 or series != 0 or len(tif.series) > 1:
        return None, None
    values = []
    for k in pages:
        meta = _mm_image_tag(tif, int(k))
        position = meta.get("position")
        z = _finite(meta.get("ZPositionUm", position.get("z") if isinstance(position, dict) else None))
        if z is None:
            return None, None
        values.append(z)
    return (tuple(values), "Micro-Manager ZPositionUm") if _monotonic(values) else (None, None)


def _finite(value: object) -> float | None:
    """``value`` as a finite number (of either sign), else None (absent, text, a flag)."""
    if isinstance(value, bool) or not isinstance(value, int | float | str):
        return None
    try:
        out = float(value)
    except ValueError:
        return None
    return out if math.isfinite(out) else None


def _mm_xy(tif: tifffile.TiffFile, summary: dict | None) -> tuple[tuple[float, float] | None, str | None]:
    """Micro-Manager's ``PixelSize_um`` (y times ``PixelAspect``), else the image's ``PixelSizeUm``."""
    if summary is None:
        return None, None
    x = _positive(summary.get("PixelSize_um"))
    if x is not None:
        aspect = _positive(summary.get("PixelAspect", 1.0)) or 1.0
        return (x, x * aspect), "Micro-Manager PixelSize_um"
    x = _positive(_mm_image_tag(tif, 0).get("PixelSizeUm"))
    return ((x, x), "Micro-Manager PixelSizeUm") if x is not None else (None, None)


def _mm_interval(
    tif: tifffile.TiffFile, summary: dict | None, n_frames: int
) -> tuple[float | None, str | None]:
    """Micro-Manager's ``Interval_ms`` (0: as fast as it could), else the images' ``ElapsedTime-ms``.

    The elapsed times are those of the first pages (up to 200), one per frame, when
    each frame is one page.
    """
    if summary is None:
        return None, None
    dt = _positive(summary.get("Interval_ms"), 1e-3)
    if dt is not None:
        return dt, "Micro-Manager Interval_ms"
    n = min(n_frames, 200, len(tif.pages))
    try:  # the first frame's elapsed time is 0
        times = np.array([float(_mm_image_tag(tif, k)["ElapsedTime-ms"]) for k in range(n)]) * 1e-3
    except (KeyError, TypeError, ValueError):
        return None, None
    if n < 2 or not np.all(np.isfinite(times)):
        return None, None
    steps = np.diff(times)
    if not np.all(steps > 0):
        return None, None
    return float(np.median(steps)), f"Micro-Manager ElapsedTime-ms (median of {steps.size} steps)"


def _page_array(pages: Sequence[tifffile.TiffPage | tifffile.TiffFrame | None], k: int) -> np.ndarray:
    """Page ``k`` of a series as an array; a page the series lists but the file lacks is an error."""
    page = pages[k]
    if page is None:
        raise DataReadError(f"page {k} of the series is missing from the file")
    return page.asarray()


def read_planes(path: Path, layout: TiffLayout) -> np.ndarray:
    """Every frame of ``layout`` at once, shape (n, Y, X[, S])."""
    n_plane_axes = 3 if layout.rgb else 2
    every = layout.planes.size == int(np.prod(layout.shape[: len(layout.shape) - n_plane_axes]))
    try:
        with quiet_tifffile(), tifffile.TiffFile(path) as tif:
            series = tif.series[layout.series]
            if layout.pages_are_planes and not every:  # a few pages, each read into its place
                pages = series.pages
                first = _page_array(pages, int(layout.planes[0]))
                out = np.empty((layout.planes.size, *first.shape), first.dtype)
                out[0] = first
                for i, k in enumerate(layout.planes[1:], start=1):
                    out[i] = _page_array(pages, int(k))
                return out
            data = series.asarray()  # every plane: tifffile's one read
    except Exception as exc:  # tifffile raises several types for corrupt files
        raise DataReadError(f"cannot read {path}: {exc}") from exc
    planes = data.reshape(-1, *data.shape[data.ndim - n_plane_axes :])
    return planes if every else planes[layout.planes]


def _block_planes(path: Path, layout: TiffLayout, start: int, stop: int | None) -> Iterator[np.ndarray]:
    """Return the frames ``start:stop`` of a one-block series, each read at its own offset.

    tifffile lists every page of a file to build its series (seconds for 20,000 pages);
    a chunk of a long recording that starts late would pay that at each opening.
    """
    assert layout.data_offset is not None and layout.plane_dtype is not None
    dtype = np.dtype(layout.plane_dtype)
    rows, cols = layout.shape[-2:]
    nbytes = rows * cols * dtype.itemsize
    try:
        fh = open(path, "rb")
    except OSError as exc:
        raise DataReadError(f"cannot read {path}: {exc}") from exc
    with fh:
        for k in layout.planes[start:stop]:
            fh.seek(layout.data_offset + int(k) * nbytes)
            raw = fh.read(nbytes)
            if len(raw) != nbytes:
                raise DataReadError(f"cannot read {path}: plane {int(k) + 1} is cut short")
            yield np.frombuffer(raw, dtype).reshape(rows, cols).astype(dtype.newbyteorder("="))


def iter_planes(
    path: Path, layout: TiffLayout, start: int = 0, stop: int | None = None
) -> Iterator[np.ndarray]:
    """Return the frames ``start:stop`` (from 0) of ``layout`` one at a time, no page before start read."""
    if not layout.pages_are_planes:
        yield from read_planes(path, layout)[start:stop]
        return
    if layout.data_offset is not None and layout.plane_dtype is not None:
        yield from _block_planes(path, layout, start, stop)
        return
    # tifffile is quiet while it reads, not while the frame is out: a pass left open (a streamed
    # recording's) must not hold back its log lines for everyone else
    try:
        with quiet_tifffile():
            tif = tifffile.TiffFile(path)
    except Exception as exc:  # tifffile raises several types for corrupt files
        raise DataReadError(f"cannot read {path}: {exc}") from exc
    with tif:
        for k in layout.planes[start:stop]:
            try:
                with quiet_tifffile():
                    frame = _page_array(tif.series[layout.series].pages, int(k))
            except Exception as exc:
                raise DataReadError(f"cannot read {path}: {exc}") from exc
            yield frame
