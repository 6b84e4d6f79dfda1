"""Which planes of a multi-dimensional TIFF make the frames of a stack or a sequence.

A Micro-Manager OME-TIFF or an ImageJ hyperstack holds more than one axis besides
the image plane (tifffile names them: ``Z`` focus, ``C`` channel, ``T`` time, ``Q``
or ``I`` for a plain multi-page file). The frames run along one axis; every other
axis must have one plane, or be fixed by ``select`` (``{"C": 1}``: the second
channel). A file with two varying axes and no ``select`` is refused rather than read
as interleaved planes.

A file with several image series (a multi-position acquisition: one series per
stage position) is read one series at a time, chosen by ``series``.

The focus-drive step is taken from the file's own calibration when the frames run
along ``Z``: OME ``PhysicalSizeZ`` (with its unit) or ImageJ ``spacing`` in microns.
The camera's bit depth, where the file records it, is OME ``SignificantBits``
(see :mod:`workbench.io.bit_depth`).
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from collections.abc import Iterator, Mapping
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import tifffile

from workbench.errors import ConfigError, DataReadError, InvalidStackError

#: Length units of OME ``PhysicalSizeZUnit`` and ImageJ ``unit``, in um.
UM_PER_UNIT = {"µm": 1.0, "um": 1.0, "micron": 1.0, "microns": 1.0, "nm": 1e-3, "mm": 1e3, "m": 1e6}

#: Time units of OME ``TimeIncrementUnit``, in s.
S_PER_UNIT = {"s": 1.0, "ms": 1e-3, "µs": 1e-6, "us": 1e-6, "min": 60.0, "h": 3600.0}


@dataclass(frozen=True)
class TiffLayout:
    """The frames of a TIFF's first series.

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
        Focus step from the file's calibration when the frames run along ``Z``.
    notes : tuple of str
        What was chosen, for the stack's record.
    significant_bits : int or None
        OME ``SignificantBits``: the bits per pixel the camera digitised.
    series : int
        Which of the file's image series (0 for a file with one).
    pixel_um : (float, float) or None
        Calibration (x, y) in um per px from OME ``PhysicalSizeX``/``PhysicalSizeY`` or
        ImageJ's resolution and ``unit``.
    frame_interval_s : float or None
        Time between frames (s) from OME ``TimeIncrement`` or ImageJ ``finterval``, when
        the frames run along ``T``.
    """

    axes: str
    shape: tuple[int, ...]
    frame_axis: str | None
    planes: np.ndarray
    rgb: bool
    pages_are_planes: bool
    z_step_um: float | None
    notes: tuple[str, ...]
    significant_bits: int | None = None
    series: int = 0
    pixel_um: tuple[float, float] | None = None
    frame_interval_s: float | None = None

    @property
    def n_frames(self) -> int:
        """Number of frames."""
        return int(self.planes.size)


def tiff_layout(path: Path, select: Mapping[str, int] | None = None, series: int | None = None) -> TiffLayout:
    """The :class:`TiffLayout` of ``path``, with ``select`` fixing axes other than the frames'.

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
    try:
        with tifffile.TiffFile(path) as tif:
            if len(tif.series) == 0:
                raise DataReadError(f"cannot read {path}: no image data")
            n_series = len(tif.series)
            k = _series_index(path, n_series, series, bool(tif.is_ome))
            chosen = tif.series[k]
            # every axis the file declares, one-plane ones too (tifffile's series.axes drops them)
            axes, shape = chosen.get_axes(False), tuple(int(s) for s in chosen.get_shape(False))
            shown, n_pages = chosen.axes, len(chosen.pages)
            samples = int(chosen.keyframe.samplesperpixel)
            pixels = _ome_pixels(tif, k)  # the OME XML parsed once, for the step and the bits
            calibration = _z_calibration(tif, pixels)
            significant_bits = _significant_bits(pixels)
            pixel_um, interval_s = _xy_calibration(tif, pixels), _time_increment(tif, pixels)
    except (DataReadError, InvalidStackError, ConfigError):
        raise
    except Exception as exc:  # tifffile raises several types for corrupt files
        raise DataReadError(f"cannot read {path}: {exc}") from exc
    if axes.endswith("S") and shape[-1] == 1:  # one sample per pixel: grey
        axes, shape = axes[:-1], shape[:-1]
    rgb = axes.endswith("YXS") and shape[-1] in (3, 4) and samples > 1
    n_plane_axes = 3 if rgb else 2
    outer_axes, outer_shape = axes[:-n_plane_axes], shape[:-n_plane_axes]
    frame_axis, index, notes = _choose(path, outer_axes, outer_shape, checked_select(select), shown)
    planes = (
        np.ravel_multi_index(np.meshgrid(*index, indexing="ij"), outer_shape).ravel()
        if outer_axes
        else np.zeros(1, np.intp)
    )
    return TiffLayout(
        axes=axes,
        shape=shape,
        frame_axis=frame_axis,
        planes=planes,
        rgb=rgb,
        pages_are_planes=n_pages == int(np.prod(outer_shape, dtype=np.int64)),
        z_step_um=calibration if frame_axis == "Z" else None,
        notes=tuple([f"series {k} of {n_series}", *notes] if n_series > 1 else notes),
        significant_bits=significant_bits,
        series=k,
        pixel_um=pixel_um,
        frame_interval_s=interval_s if frame_axis == "T" else None,
    )


def _series_index(path: Path, n_series: int, series: int | None, ome: bool) -> int:
    """The series to read: ``series`` checked against the file's ``n_series``.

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
    """The frame axis, the index taken along each outer axis, and the notes to record.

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
    """Indices taken along one outer axis: the selected plane, every plane of the frames' axis, or 0."""
    if axis in select:
        return np.array([int(select[axis])])
    return np.arange(size) if axis == frame_axis else np.zeros(1, np.intp)


def _z_calibration(tif: tifffile.TiffFile, pixels: ET.Element | None) -> float | None:
    """Z spacing in um from OME ``PhysicalSizeZ`` (of the series' ``pixels``) or ImageJ ``spacing``.

    None when absent or in an unknown unit.
    """
    if tif.is_ome and tif.ome_metadata:
        if pixels is None or "PhysicalSizeZ" not in pixels.attrib:
            return None
        return _in_um(pixels.attrib["PhysicalSizeZ"], pixels.attrib.get("PhysicalSizeZUnit", "µm"))
    meta = tif.imagej_metadata if tif.is_imagej else None
    if meta and "spacing" in meta:
        return _in_um(meta["spacing"], str(meta.get("unit", "")).replace("\\u00B5", "µ"))
    return None


def _xy_calibration(tif: tifffile.TiffFile, pixels: ET.Element | None) -> tuple[float, float] | None:
    """(x, y) um per px from OME ``PhysicalSizeX/Y`` or ImageJ's resolution and ``unit``; None if absent."""
    if tif.is_ome and tif.ome_metadata:
        if pixels is None:
            return None
        x, y = (
            _in_um(pixels.attrib.get(f"PhysicalSize{a}", ""), pixels.attrib.get(f"PhysicalSize{a}Unit", "µm"))
            for a in "XY"
        )
        return (x, y) if x is not None and y is not None else None
    meta = tif.imagej_metadata if tif.is_imagej else None
    unit = str(meta.get("unit", "")).replace("\\u00B5", "µ") if meta else ""
    if unit.strip() not in UM_PER_UNIT:
        return None
    tags = tif.pages[0].tags
    per_unit = []
    for name in ("XResolution", "YResolution"):
        tag = tags.get(name)
        value = tag.value if tag is not None else None
        per_unit.append(
            value[0] / value[1] if isinstance(value, tuple) and len(value) == 2 and value[1] else None
        )
    if not all(v is not None and v > 0 for v in per_unit):
        return None
    x, y = (_in_um(1.0 / v, unit) for v in per_unit if v is not None)
    return (x, y) if x is not None and y is not None else None


def _time_increment(tif: tifffile.TiffFile, pixels: ET.Element | None) -> float | None:
    """Seconds between time points from OME ``TimeIncrement`` or ImageJ ``finterval``; None if absent."""
    if tif.is_ome and tif.ome_metadata:
        if pixels is None or "TimeIncrement" not in pixels.attrib:
            return None
        scale = S_PER_UNIT.get(pixels.attrib.get("TimeIncrementUnit", "s").strip())
        value = pixels.attrib["TimeIncrement"]
    else:
        meta = tif.imagej_metadata if tif.is_imagej else None
        if not meta or "finterval" not in meta:
            return None
        scale, value = 1.0, meta["finterval"]
    try:
        dt = float(value) * scale if scale is not None else None
    except (TypeError, ValueError):
        return None
    return dt if dt is not None and np.isfinite(dt) and dt > 0 else None


def _significant_bits(pixels: ET.Element | None) -> int | None:
    """OME ``SignificantBits`` of a series' ``Pixels`` element; None when absent or not a count."""
    value = pixels.attrib.get("SignificantBits", "") if pixels is not None else ""
    return int(value) if value.isdigit() and int(value) > 0 else None


def _ome_pixels(tif: tifffile.TiffFile, series: int) -> ET.Element | None:
    """The ``Pixels`` element of the ``series``-th OME ``Image`` (tifffile's series order), if any."""
    if not (tif.is_ome and tif.ome_metadata):
        return None
    try:
        root = ET.fromstring(tif.ome_metadata)
    except ET.ParseError:
        return None
    pixels = [e for e in root.iter() if e.tag.endswith("}Pixels") or e.tag == "Pixels"]
    return pixels[series] if series < len(pixels) else None


def _in_um(value: object, unit: str) -> float | None:
    scale = UM_PER_UNIT.get(unit.strip())
    try:
        step = float(value) * scale if scale is not None else None  # type: ignore[arg-type]
    except (TypeError, ValueError):
        return None
    return step if step is not None and np.isfinite(step) and step > 0 else None


def read_planes(path: Path, layout: TiffLayout) -> np.ndarray:
    """Every frame of ``layout`` at once, shape (n, Y, X[, S])."""
    n_plane_axes = 3 if layout.rgb else 2
    every = layout.planes.size == int(np.prod(layout.shape[: len(layout.shape) - n_plane_axes]))
    try:
        with tifffile.TiffFile(path) as tif:
            series = tif.series[layout.series]
            if layout.pages_are_planes and not every:  # a few pages, each read into its place
                pages = series.pages
                first = pages[int(layout.planes[0])].asarray()
                out = np.empty((layout.planes.size, *first.shape), first.dtype)
                out[0] = first
                for i, k in enumerate(layout.planes[1:], start=1):
                    out[i] = pages[int(k)].asarray()
                return out
            data = series.asarray()  # every plane: tifffile's one read
    except Exception as exc:  # tifffile raises several types for corrupt files
        raise DataReadError(f"cannot read {path}: {exc}") from exc
    planes = data.reshape(-1, *data.shape[data.ndim - n_plane_axes :])
    return planes if every else planes[layout.planes]


def iter_planes(path: Path, layout: TiffLayout) -> Iterator[np.ndarray]:
    """The frames of ``layout`` one at a time (one page read per frame when pages are planes)."""
    if not layout.pages_are_planes:
        yield from read_planes(path, layout)
        return
    try:
        with tifffile.TiffFile(path) as tif:
            pages = tif.series[layout.series].pages
            for k in layout.planes:
                yield pages[int(k)].asarray()
    except Exception as exc:  # tifffile raises several types for corrupt files
        raise DataReadError(f"cannot read {path}: {exc}") from exc
