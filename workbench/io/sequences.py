"""Read image sequences for tracking: multi-page TIFF, folders of images, video files; truth CSVs.

A sequence is a 3-D (frame, y, x) array of grey frames in time order, with an
optional ground-truth table of tracks (``frame, particle, x, y`` in px, frames
numbered from 1, x = column, y = row, origin at the centre of pixel (0, 0)).
TIFF and folder reading share the rules of :mod:`workbench.io.stacks`
(natural file order, dtype kept, RGB to grey with a warning, float data
outside [0, 1] rescaled, ``bit_depth`` for a camera with fewer bits than its
file's type); video is read with OpenCV and converted to grey
(``cv2.COLOR_BGR2GRAY``).

The calibration (um per px) and the frame interval (s) are the caller's or the
file's (:mod:`workbench.io.tiff_axes`, a video's frame rate), each with where it came
from (:class:`Calibration`); a recording that records neither has none, and what is
measured on it stays in px and frames. No default camera is assumed.

:func:`open_sequence` opens a recording without loading it: its frames
(:class:`SequenceFrames`) are read from the file when they are used, one at a
time, so a tracking run on thousands of frames holds one frame in memory, not
the recording. :func:`read_sequence` loads the same frames into one array.
"""

from __future__ import annotations

import math
import operator
from collections.abc import Callable, Iterator, Mapping
from dataclasses import dataclass, field, replace
from functools import partial
from pathlib import Path
from typing import Any

import cv2
import numpy as np
import pandas as pd
import tifffile

from workbench.datatypes import HasFrames
from workbench.errors import ConfigError, DataReadError, InvalidStackError
from workbench.io.bit_depth import full_scale, scaled
from workbench.io.stacks import open_frames, write_stack_frames
from workbench.io.tiff_axes import refuse_select

__all__ = [
    "TRUTH_COLUMNS",
    "VIDEO_SUFFIXES",
    "Calibration",
    "ImageSequence",
    "SequenceFrames",
    "open_sequence",
    "read_sequence",
    "read_truth_csv",
    "write_sequence",
]

VIDEO_SUFFIXES = (".avi", ".mp4", ".mov", ".mkv", ".m4v", ".wmv", ".mpg", ".mpeg")

#: The source of a value given to :func:`open_sequence` (the experiments name their option instead).
GIVEN_PIXEL_UM = "given: pixel_um"
GIVEN_DT_S = "given: dt_s"

#: The file formats that record a calibration and an interval, for the line that asks for them.
FILE_UNITS = "OME, ImageJ or Micro-Manager metadata; a video's frame rate"


@dataclass(frozen=True)
class Calibration:
    """A sequence's pixel size and frame interval, each with where it came from; None when unknown.

    Parameters
    ----------
    pixel_um : (float, float) or None
        Pixel size, um per px (x, y).
    pixel_um_source : str or None
        Where ``pixel_um`` came from: ``"file: OME PhysicalSizeX/Y"``, ``"file: ImageJ
        resolution (micron)"``, ``"option: dataset.pixel_um_x/y"``, ``"synthetic camera
        (dataset.optics)"``, ...; None with the value.
    dt_s : float or None
        Time between frames (s).
    dt_s_source : str or None
        Where ``dt_s`` came from, as ``pixel_um_source``.

    Examples
    --------
    >>> from workbench.io import Calibration
    >>> cal = Calibration((0.152, 0.152), "file: ImageJ resolution (micron)", None, None)
    >>> cal.spatial, cal.temporal, cal.complete
    (True, False, False)
    >>> cal.record()["dt_s_source"] is None
    True
    >>> print(cal.line())  # doctest: +NORMALIZE_WHITESPACE
    calibration: 0.152 x 0.152 um/px (file: ImageJ resolution (micron)); frame interval unknown:
    motion in frames (px^2/frame); dataset.dt_s, or a file that records it, gives s
    """

    pixel_um: tuple[float, float] | None = None
    pixel_um_source: str | None = None
    dt_s: float | None = None
    dt_s_source: str | None = None

    @property
    def spatial(self) -> bool:
        """The pixel size is known: positions in um."""
        return self.pixel_um is not None

    @property
    def temporal(self) -> bool:
        """The frame interval is known: times in s."""
        return self.dt_s is not None

    @property
    def complete(self) -> bool:
        """Both are known: motion in um and s."""
        return self.spatial and self.temporal

    def record(self) -> dict[str, Any]:
        """Return the calibration for ``run.json``: ``pixel_um`` ([x, y] or None), ``dt_s``, their sources.

        Returns
        -------
        dict
            ``pixel_um`` (um/px, [x, y] or None), ``pixel_um_source``, ``dt_s`` (s or None),
            ``dt_s_source``.

        Examples
        --------
        >>> Calibration((0.5, 0.5), "given", 0.1, "given").record()
        {'pixel_um': [0.5, 0.5], 'pixel_um_source': 'given', 'dt_s': 0.1, 'dt_s_source': 'given'}
        """
        return {
            "pixel_um": None if self.pixel_um is None else [float(v) for v in self.pixel_um],
            "pixel_um_source": self.pixel_um_source,
            "dt_s": None if self.dt_s is None else float(self.dt_s),
            "dt_s_source": self.dt_s_source,
        }

    def line(self) -> str:
        """Return one line: each value and where it came from, or which options give what is missing.

        Returns
        -------
        str
            The line, for the run's log and report.

        Examples
        --------
        >>> Calibration((0.5, 0.5), "given", 0.1, "given").line()
        'calibration: 0.5 x 0.5 um/px (given); frame interval 0.1 s (given)'
        """
        px = (
            f"{self.pixel_um[0]:g} x {self.pixel_um[1]:g} um/px ({self.pixel_um_source})"
            if self.pixel_um is not None
            else "pixel size unknown"
        )
        dt = f"frame interval {self.dt_s:g} s ({self.dt_s_source})" if self.dt_s is not None else ""
        if self.complete:
            return f"calibration: {px}; {dt}"
        if not self.spatial and not self.temporal:
            return (
                "calibration: pixel size and frame interval unknown: tracks, drift and MSD stay in px "
                "and frames; dataset.pixel_um_x, dataset.pixel_um_y (um/px) and dataset.dt_s (s), or a "
                f"file that records them ({FILE_UNITS}), give um and s"
            )
        if self.spatial:
            return (
                f"calibration: {px}; frame interval unknown: motion in frames (px^2/frame); "
                "dataset.dt_s, or a file that records it, gives s"
            )
        return (
            f"calibration: pixel size unknown; {dt}: positions and MSD in px; dataset.pixel_um_x and "
            "dataset.pixel_um_y, or a file that records them, give um"
        )


#: Columns a truth CSV must have (more are kept); px, frames from 1.
TRUTH_COLUMNS = ("frame", "particle", "x", "y")


class SequenceFrames:
    """The frames of a recorded sequence, read from its file when they are used.

    Stands in for the (n, H, W) array :func:`read_sequence` loads, in the ways
    tracking uses one: ``len``, ``shape``, ``dtype``, iteration in time order (one
    pass over the file, one frame held at a time), and indexing by frame (from 0).
    Indexing is cheap when the indices rise, as the linker's do: the frame last read
    is kept, and a lower index starts a new pass. ``numpy.asarray`` loads every frame.
    :meth:`read_range` reads the frames of one stretch of time (a chunk of a long
    recording) without reading those before it, where the file allows. The frames
    handed out are read-only, since one may be handed out twice. It pickles without
    its open pass, so a worker process can read its own stretch of the file.

    Parameters
    ----------
    open_pass : callable
        Starts a pass over the file: returns an iterator of the converted frames; called
        with ``(start, stop)`` (from 0, as a slice) it yields those frames only, when
        ``ranged`` is true.
    n_frames : int
        Frames counted on opening.
    frame_shape : (int, int)
        Height and width (px).
    dtype : numpy.dtype
        Type of the frames yielded.
    source : str
        The file or folder, for messages.
    ranged : bool
        Whether ``open_pass(start, stop)`` reads from ``start`` without reading the frames
        before it (TIFF pages, image files); else :meth:`read_range` skips through a pass.

    Examples
    --------
    >>> import tempfile
    >>> from pathlib import Path
    >>> import numpy as np
    >>> import workbench as wb
    >>> tmp = tempfile.TemporaryDirectory()
    >>> frames = np.random.default_rng(0).integers(0, 256, (4, 8, 8), dtype=np.uint8)
    >>> path = wb.io.write_sequence(Path(tmp.name) / "seq.tif", frames)
    >>> seq_frames = wb.io.open_sequence(path).frames
    >>> len(seq_frames), seq_frames.shape, bool(np.array_equal(seq_frames[2], frames[2]))
    (4, (4, 8, 8), True)
    >>> tmp.cleanup()
    """

    ndim = 3

    def __init__(
        self,
        open_pass: Callable[..., Iterator[np.ndarray]],
        n_frames: int,
        frame_shape: tuple[int, int],
        dtype: np.dtype,
        source: str,
        ranged: bool = False,
    ) -> None:
        self._open_pass = open_pass
        self.ranged = bool(ranged)
        self.n_frames = int(n_frames)
        self.frame_shape = (int(frame_shape[0]), int(frame_shape[1]))
        self.dtype = np.dtype(dtype)
        self.source = source
        self._pass: Iterator[np.ndarray] | None = None
        self._next = 0  # index of the frame the open pass yields next
        self._last: np.ndarray | None = None

    @property
    def shape(self) -> tuple[int, int, int]:
        """(n_frames, height, width)."""
        return (self.n_frames, *self.frame_shape)

    def __len__(self) -> int:
        """Return the number of frames counted when the video was opened."""
        return self.n_frames

    def __iter__(self) -> Iterator[np.ndarray]:
        """Decode the frames in order, one pass over the file (read-only arrays)."""
        count = 0
        for frame in self._open_pass():
            count += 1
            if count > self.n_frames:
                raise InvalidStackError(f"{self.source} yields more than the {self.n_frames} frames counted")
            frame.flags.writeable = False
            yield frame
        if count != self.n_frames:
            raise InvalidStackError(f"{self.source} yields {count} frames; {self.n_frames} were counted")

    def read_range(self, start: int, stop: int) -> Iterator[np.ndarray]:
        """Yield the frames ``start:stop`` (from 0) in order, read-only, one held at a time.

        Parameters
        ----------
        start, stop : int
            The first frame and the one after the last (from 0, ``0 <= start <= stop <= n``).

        Yields
        ------
        numpy.ndarray
            Each frame (H, W), as iteration gives it.

        Raises
        ------
        IndexError
            A range outside the recording.

        Examples
        --------
        >>> import tempfile
        >>> from pathlib import Path
        >>> import numpy as np
        >>> import workbench as wb
        >>> tmp = tempfile.TemporaryDirectory()
        >>> frames = np.arange(5 * 4 * 4, dtype=np.uint8).reshape(5, 4, 4)
        >>> seq_frames = wb.io.open_sequence(wb.io.write_sequence(Path(tmp.name) / "s.tif", frames)).frames
        >>> [int(f[0, 0]) for f in seq_frames.read_range(2, 4)]
        [32, 48]
        >>> tmp.cleanup()
        """
        if not 0 <= start <= stop <= self.n_frames:
            raise IndexError(f"frame range {start}:{stop} outside 0:{self.n_frames}")
        if start == stop:
            return
        if not self.ranged:
            for k, frame in enumerate(self):
                if k >= start:
                    yield frame
                if k + 1 >= stop:
                    return
            return
        count = 0
        for frame in self._open_pass(start, stop):
            count += 1
            frame.flags.writeable = False
            yield frame
        if count != stop - start:
            raise InvalidStackError(
                f"{self.source} yields {count} frames from frame {start + 1}; {stop - start} were expected"
            )

    def __getstate__(self) -> dict[str, Any]:
        """Return the state to pickle: the open pass and the frame last read are left behind."""
        return {**self.__dict__, "_pass": None, "_next": 0, "_last": None}

    def __getitem__(self, index: int) -> np.ndarray:
        """Return frame ``index`` (from 0; negative from the end), decoding forward from the last one read."""
        k = operator.index(index)
        k = k + self.n_frames if k < 0 else k
        if not 0 <= k < self.n_frames:
            raise IndexError(f"frame index {index} outside 0..{self.n_frames - 1}")
        if self._last is not None and k == self._next - 1:
            return self._last
        if self._pass is None or k < self._next:
            self._pass, self._next = iter(self), 0
        try:
            while self._next <= k:
                self._last = next(self._pass)
                self._next += 1
        except BaseException:  # a frame refused: the pass is over, the next index starts a new one
            self._pass, self._next, self._last = None, 0, None
            raise
        assert self._last is not None
        return self._last

    def __array__(self, dtype: Any = None, copy: bool | None = None) -> np.ndarray:
        """Load every frame into one (n, H, W) array (``copy=False`` is refused: the frames are on disk)."""
        if copy is False:
            raise ValueError("the frames of a recorded sequence are on disk; loading them copies")
        out = np.empty(self.shape, dtype=self.dtype)
        for k, frame in enumerate(self):
            out[k] = frame
        return out if dtype is None else out.astype(dtype, copy=False)


@dataclass(frozen=True)
class ImageSequence(HasFrames):
    """Frames of a time series and, when known, the true tracks.

    Parameters
    ----------
    frames : ndarray, shape (n, H, W), or SequenceFrames
        Grey frames in time order (uint8, uint16 or float in [0, 1]); a
        :class:`SequenceFrames` when the recording was opened to stream.
    name : str
        Short name used in result tables.
    source : str
        Where the frames came from (a path, or ``synth:...``).
    truth : DataFrame or None
        True tracks: ``frame`` (from 1), ``particle``, ``x``, ``y`` (px), and for
        synthetic data ``x_um``, ``y_um`` (um, from the image origin).
    dt_s : float or None
        Sampling interval (s); None when neither the caller nor the file gives it.
    pixel_um : (float, float) or None
        Calibration (x, y) in um per px; None when neither the caller nor the file gives it.
    bead_diameter_px : (float, float) or None
        Range of particle diameters when known (synthetic data), for the detectors.
    notes : tuple of str
        What was done on reading or generating (conversions, parameters).
    snr_db_frames : tuple of float
        SNR (Eq. 8) measured on each frame when noise was added (synthetic data).
    pixel_um_source, dt_s_source : str or None
        Where ``pixel_um`` and ``dt_s`` came from (see :class:`Calibration`); None with
        the value. Left out beside a value, it is ``"given"``, or for a synthetic
        sequence (``source`` ``synth:...``) ``"synthetic (the generator's)"``.

    References
    ----------
    .. [1] R.-J. Chang and Y.-C. Chien, "Polymer Microgripper with Autofocusing and
       Visual Tracking Operations to Grip Particle Moving in Liquid", Actuators
       7(2):27, 2018, Section 4 (tracking) and Eq. 8 (SNR).

    Examples
    --------
    >>> import numpy as np
    >>> from workbench.io import ImageSequence
    >>> seq = ImageSequence(np.zeros((5, 48, 64), dtype=np.uint8), name="s", source="synth:doc")
    >>> seq.n_frames, seq.shape, seq.dt_s, seq.pixel_um
    (5, (48, 64), None, None)
    >>> ImageSequence(seq.frames, "s", "synth:doc", dt_s=0.1).calibration.dt_s_source
    "synthetic (the generator's)"
    """

    frames: np.ndarray | SequenceFrames
    name: str
    source: str
    truth: pd.DataFrame | None = None
    dt_s: float | None = None
    pixel_um: tuple[float, float] | None = None
    bead_diameter_px: tuple[float, float] | None = None
    notes: tuple[str, ...] = field(default_factory=tuple)
    snr_db_frames: tuple[float, ...] = field(default_factory=tuple)
    pixel_um_source: str | None = None
    dt_s_source: str | None = None

    def __post_init__(self) -> None:
        """Store the calibration as floats and, where not said, where each value came from."""
        default = "synthetic (the generator's)" if self.source.startswith("synth:") else "given"
        if self.pixel_um is None:
            object.__setattr__(self, "pixel_um_source", None)
        else:
            object.__setattr__(self, "pixel_um", (float(self.pixel_um[0]), float(self.pixel_um[1])))
            if self.pixel_um_source is None:
                object.__setattr__(self, "pixel_um_source", default)
        if self.dt_s is None:
            object.__setattr__(self, "dt_s_source", None)
        else:
            object.__setattr__(self, "dt_s", float(self.dt_s))
            if self.dt_s_source is None:
                object.__setattr__(self, "dt_s_source", default)

    @property
    def shape(self) -> tuple[int, int]:
        """Frame size (rows, columns)."""
        return self._frame_size()

    @property
    def calibration(self) -> Calibration:
        """The pixel size and frame interval with their sources (None where unknown)."""
        return Calibration(self.pixel_um, self.pixel_um_source, self.dt_s, self.dt_s_source)


def read_truth_csv(path: str | Path, *, n_frames: int | None = None) -> pd.DataFrame:
    """Read a truth table with columns ``frame, particle, x, y`` (px, frames from 1).

    Parameters
    ----------
    path : str or Path
        CSV file with a header row; further columns are kept.
    n_frames : int, optional
        Number of frames of the sequence, to check the frame numbers against.

    Returns
    -------
    DataFrame
        Sorted by particle then frame, ``frame`` and ``particle`` as int64, ``x`` and
        ``y`` (px) as float64.

    Raises
    ------
    DataReadError
        Missing file, missing columns, non-numeric or non-finite values, frames
        outside 1..n_frames, or a particle listed twice in one frame.

    Examples
    --------
    >>> import tempfile
    >>> from pathlib import Path
    >>> import numpy as np
    >>> import workbench as wb
    >>> tmp = tempfile.TemporaryDirectory()
    >>> path = Path(tmp.name) / "truth.csv"
    >>> import pandas as pd
    >>> pd.DataFrame({"frame": [2, 1], "particle": [0, 0], "x": [11.5, 10.0], "y": [3.0, 3.0]}).to_csv(
    ...     path, index=False)
    >>> wb.io.read_truth_csv(path, n_frames=2).to_dict("list")
    {'frame': [1, 2], 'particle': [0, 0], 'x': [10.0, 11.5], 'y': [3.0, 3.0]}
    >>> tmp.cleanup()
    """
    p = Path(path)
    if not p.is_file():
        raise DataReadError(f"truth CSV {p} does not exist")
    try:
        table = pd.read_csv(p)
    except Exception as exc:  # pandas raises several types for malformed files
        raise DataReadError(f"cannot read truth CSV {p}: {exc}") from exc
    missing = [c for c in TRUTH_COLUMNS if c not in table.columns]
    if missing:
        raise DataReadError(
            f"truth CSV {p} lacks column(s) {', '.join(missing)}; expected {', '.join(TRUTH_COLUMNS)} "
            f"(has {', '.join(map(str, table.columns))})"
        )
    for col in TRUTH_COLUMNS:
        values = pd.to_numeric(table[col], errors="coerce")
        if values.isna().any() or not np.all(np.isfinite(values.to_numpy(dtype=float))):
            raise DataReadError(f"truth CSV {p}: column {col} has missing or non-numeric values")
        table[col] = values
    for col in ("frame", "particle"):
        as_float = table[col].to_numpy(dtype=float)
        if np.any(as_float != np.round(as_float)):
            raise DataReadError(f"truth CSV {p}: column {col} must hold whole numbers")
        table[col] = as_float.astype(np.int64)
    table["x"] = table["x"].astype(np.float64)
    table["y"] = table["y"].astype(np.float64)
    if len(table) and table["frame"].min() < 1:
        raise DataReadError(f"truth CSV {p}: frames are numbered from 1; found {table['frame'].min()}")
    if n_frames is not None and len(table) and table["frame"].max() > n_frames:
        raise DataReadError(
            f"truth CSV {p}: frame {table['frame'].max()} is past the sequence's {n_frames} frames"
        )
    if table.duplicated(["frame", "particle"]).any():
        raise DataReadError(f"truth CSV {p}: a particle appears twice in one frame")
    return table.sort_values(["particle", "frame"], kind="stable").reset_index(drop=True)


def _video_pass(p: Path, *, keep_colour: bool = False) -> Iterator[np.ndarray]:
    """Return the frames of a video, decoded by OpenCV one at a time and converted to grey (or kept BGR)."""
    cap = cv2.VideoCapture(str(p))
    try:
        if not cap.isOpened():
            raise DataReadError(f"cannot open video {p} (OpenCV has no decoder for it, or it is corrupt)")
        while True:
            ok, frame = cap.read()
            if not ok:
                return
            yield cv2.cvtColor(frame, cv2.COLOR_BGR2GRAY) if frame.ndim == 3 and not keep_colour else frame
    finally:
        cap.release()


def video_frame_interval_s(p: Path) -> float | None:
    """Seconds between a video's frames, from its container's frame rate (OpenCV); None if unknown."""
    cap = cv2.VideoCapture(str(p))
    try:
        fps = float(cap.get(cv2.CAP_PROP_FPS)) if cap.isOpened() else 0.0
    finally:
        cap.release()
    return 1.0 / fps if math.isfinite(fps) and fps > 0.0 else None


def _channels_differ(frame: np.ndarray, levels: int = 2) -> bool:
    """Return True when a BGR frame's channels differ by more than ``levels`` (lossy codecs blur by 1-2)."""
    bgr = frame[..., :3].astype(np.int16)
    return bool(np.abs(bgr - bgr[..., 1:2]).max() > levels)


def _open_video(
    p: Path, bit_depth: int | None, notes: list[str], scaled_dtype: type
) -> tuple[Callable[[], Iterator[np.ndarray]], int, tuple[int, int], np.dtype]:
    """Return a video's passes, frame count, size and type: one decoding pass counts and checks the frames.

    OpenCV's frame count is the container's estimate, so the frames are counted by decoding.
    """
    n, first, colour = 0, None, False
    for frame in _video_pass(p, keep_colour=True):
        if frame.ndim == 3:  # a grey video decodes as BGR too: colour is channels apart by > 2 levels
            colour = colour or _channels_differ(frame)
            frame = cv2.cvtColor(frame, cv2.COLOR_BGR2GRAY)
        n += 1
        if first is None:
            first = frame
        elif frame.shape != first.shape:
            raise InvalidStackError(
                f"{p} frame {n} is {frame.shape}; frames differ in size (frame 1 is {first.shape})"
            )
    if first is None:
        raise DataReadError(f"video {p} holds no frames that OpenCV can decode")
    notes.append(
        "RGB converted to grey (OpenCV COLOR_BGR2GRAY): a colour video"
        if colour
        else "video decoded by OpenCV, converted to grey (its channels are equal)"
    )
    scale = full_scale(first.dtype, bit_depth, None, str(p), notes)
    dtype = first.dtype if scale is None else np.dtype(scaled_dtype)
    # a partial of a module function, not a closure: the frames pickle (to a worker process)
    open_pass = partial(_scaled_video_pass, p, scale, scaled_dtype)
    return open_pass, n, (int(first.shape[0]), int(first.shape[1])), dtype


def _scaled_video_pass(p: Path, scale: int | None, scaled_dtype: type) -> Iterator[np.ndarray]:
    """One pass over a video's grey frames, levels scaled to [0, 1] by ``scale`` when given."""
    for k, frame in enumerate(_video_pass(p), start=1):
        yield frame if scale is None else scaled(frame, scale, str(p), k, dtype=scaled_dtype)


def open_sequence(
    path: str | Path,
    *,
    truth: str | Path | None = None,
    name: str | None = None,
    dt_s: float | None = None,
    pixel_um: tuple[float, float] | None = None,
    min_frames: int = 1,
    select: Mapping[str, int] | None = None,
    bit_depth: int | None = None,
    series: int | None = None,
) -> ImageSequence:
    """Open a recorded sequence (multi-page TIFF, folder of images or video) to read a frame at a time.

    Parameters
    ----------
    path : str or Path
        ``.tif``/``.tiff`` (pages are frames), a folder of images (natural name
        order) or a video file (``VIDEO_SUFFIXES``, decoded by OpenCV).
    truth : str or Path, optional
        CSV of true tracks (see :func:`read_truth_csv`).
    name : str, optional
        Sequence name; default the file or folder name without suffix.
    dt_s : float, optional
        Sampling interval (s). Default: the file's (the OME planes' ``DeltaT`` or
        ``TimeIncrement``, ImageJ ``finterval``, Micro-Manager ``Interval_ms``, a video's
        frame rate), else none: the sequence's ``dt_s`` is None and its motion stays in frames.
    pixel_um : (float, float), optional
        Calibration (x, y) in um per px. Default: the file's (OME ``PhysicalSizeX/Y``,
        ImageJ resolution and unit, Micro-Manager ``PixelSize_um``), else none: the
        sequence's ``pixel_um`` is None and its positions stay in px. A value given that
        differs from the file's is used, and the difference noted. Where each value came
        from is the sequence's ``pixel_um_source`` and ``dt_s_source``.
    min_frames : int
        Fewest frames accepted (one frame is a valid, if trivial, sequence).
    select : mapping of str to int, optional
        For a TIFF with more axes than the frames' (OME-TIFF, ImageJ hyperstack): the
        plane to take of each other axis, by tifffile's axis letter, e.g. ``{"C": 1}``
        (see :mod:`workbench.io.tiff_axes`).
    bit_depth : int, optional
        Bits per pixel the camera digitised when fewer than the file's type holds:
        levels become ``level / (2**bit_depth - 1)``, as float32 (half the memory of
        float64, twice that of uint16). Default: the file's OME
        ``SignificantBits``, else the type's range (:mod:`workbench.io.bit_depth`).
        The detectors see frames on this scale (their Canny thresholds are 8-bit
        levels), so a 12-bit sequence read on the 16-bit range looks nearly blank.
    series : int, optional
        Which image series of a TIFF that holds several (one per stage position of a
        multi-position acquisition); required for such a file.

    Returns
    -------
    ImageSequence
        With ``frames`` a :class:`SequenceFrames`. The file's layout, size, type and
        the truth are checked here, on frame 1 (a float recording and a video are
        read once through, for the range and the frame count); a frame that breaks
        the rules later (another size, NaN pixels, a level above the full scale) is
        refused when it is read.

    Raises
    ------
    DataReadError
        Missing path, unknown format, unreadable file, bad truth CSV.
    InvalidStackError
        Too few frames, frames of different sizes, NaN pixels, a level above the full
        scale of ``bit_depth``.
    ConfigError
        A ``select`` outside the file's axes, a ``bit_depth`` that cannot apply, an interval
        or a calibration that is not a positive number.

    References
    ----------
    .. [1] OME data model, ``Pixels`` (``PhysicalSizeX/Y``, ``TimeIncrement``) and ``Plane``
       (``DeltaT``); ImageJ's TIFF description (``unit``, ``finterval``); Micro-Manager's
       summary metadata (``PixelSize_um``, ``Interval_ms``).

    Examples
    --------
    >>> import tempfile
    >>> from pathlib import Path
    >>> import numpy as np
    >>> import workbench as wb
    >>> tmp = tempfile.TemporaryDirectory()
    >>> frames = np.random.default_rng(0).integers(0, 256, (6, 8, 8), dtype=np.uint8)
    >>> path = wb.io.write_sequence(Path(tmp.name) / "seq.tif", frames)
    >>> seq = wb.io.open_sequence(path)  # the file records no calibration: none is made up
    >>> seq.n_frames, seq.shape, seq.dt_s, seq.pixel_um
    (6, (8, 8), None, None)
    >>> given = wb.io.open_sequence(path, pixel_um=(0.5, 0.5), dt_s=0.04)
    >>> given.calibration.record()
    {'pixel_um': [0.5, 0.5], 'pixel_um_source': 'given: pixel_um', 'dt_s': 0.04, 'dt_s_source': 'given: dt_s'}
    >>> tmp.cleanup()
    """
    if dt_s is not None and not (math.isfinite(dt_s) and dt_s > 0.0):
        raise ConfigError(f"sampling interval dt_s {dt_s} s must be a finite number > 0")
    if pixel_um is not None and (
        len(pixel_um) != 2 or not all(math.isfinite(v) and v > 0.0 for v in pixel_um)
    ):
        raise ConfigError(
            f"calibration pixel_um {tuple(pixel_um)} must be two finite um/px values > 0 (x, y)"
        )
    p = Path(path)
    if not p.exists():
        raise DataReadError(f"sequence path {p} does not exist")
    # float32 when levels are scaled: a recording holds thousands of frames, and the detectors
    # need no finer levels
    open_pass: Callable[..., Iterator[np.ndarray]]
    if p.is_dir() or p.suffix.lower() in (".tif", ".tiff"):
        reader = open_frames(
            p,
            name=name,
            min_frames=max(min_frames, 1),
            select=select,
            bit_depth=bit_depth,
            series=series,
            z=None,
            what="a sequence",
            scaled_dtype=np.float32,
        )
        notes = list(reader.notes)
        layout = reader.layout
        file_pixel = (layout.pixel_um, layout.pixel_um_source) if layout is not None else (None, None)
        file_dt = (layout.frame_interval_s, layout.frame_interval_source) if layout else (None, None)
        open_pass, n, frame_shape, dtype = (
            reader.iter_frames,
            reader.n_frames,
            reader.frame_shape,
            reader.dtype,
        )
        ranged = True
    elif p.suffix.lower() in VIDEO_SUFFIXES:
        refuse_select(select, p, series)
        notes = []
        open_pass, n, frame_shape, dtype = _open_video(p, bit_depth, notes, np.float32)
        ranged = False  # a video decodes from its start
        file_pixel, file_dt = (None, None), (video_frame_interval_s(p), "the video container's frame rate")
    else:
        raise DataReadError(f"{p} is neither a folder, a TIFF file nor a video ({', '.join(VIDEO_SUFFIXES)})")
    if n < min_frames:
        raise InvalidStackError(f"{p} has {n} frame(s); expected at least {min_frames}")
    table = read_truth_csv(truth, n_frames=n) if truth is not None else None
    cal = _calibration(pixel_um, file_pixel, dt_s, file_dt, notes)
    return ImageSequence(
        frames=SequenceFrames(open_pass, n, frame_shape, dtype, str(p), ranged=ranged),
        name=name or p.stem,
        source=str(p.resolve()),
        truth=table,
        dt_s=cal.dt_s,
        pixel_um=cal.pixel_um,
        notes=tuple(notes),
        pixel_um_source=cal.pixel_um_source,
        dt_s_source=cal.dt_s_source,
    )


def _calibration(
    pixel_um: tuple[float, float] | None,
    file_pixel: tuple[tuple[float, float] | None, str | None],
    dt_s: float | None,
    file_dt: tuple[float | None, str | None],
    notes: list[str],
) -> Calibration:
    """Return the calibration (um/px) and interval (s): given, else the file's, else none; with sources.

    ``file_pixel`` and ``file_dt`` are the file's values with the metadata they came
    from. A value given that differs from the file's is used, and the difference noted.
    """
    file_px, px_from = file_pixel
    file_dt_s, dt_from = file_dt
    px: tuple[float, float] | None = None
    px_source = dt_source = None
    if pixel_um is not None:
        px, px_source = (float(pixel_um[0]), float(pixel_um[1])), GIVEN_PIXEL_UM
        if file_px is not None and not np.allclose(px, file_px, rtol=1e-3):
            notes.append(f"calibration {px[0]:g} x {px[1]:g} um/px as given; the file says "
                         f"{file_px[0]:g} x {file_px[1]:g} ({px_from})")  # fmt: skip
    elif file_px is not None:
        px, px_source = (float(file_px[0]), float(file_px[1])), f"file: {px_from}"
        notes.append(f"calibration {px[0]:g} x {px[1]:g} um/px from the file's metadata ({px_from})")
    dt: float | None = None
    if dt_s is not None:
        dt, dt_source = float(dt_s), GIVEN_DT_S
        if file_dt_s is not None and not math.isclose(dt, file_dt_s, rel_tol=1e-3):
            notes.append(f"frame interval {dt:g} s as given; the file says {file_dt_s:g} s ({dt_from})")
    elif file_dt_s is not None:
        dt, dt_source = float(file_dt_s), f"file: {dt_from}"
        notes.append(f"frame interval {dt:g} s from the file's metadata ({dt_from})")
    return Calibration(px, px_source, dt, dt_source)


def read_sequence(path: str | Path, **options: Any) -> ImageSequence:
    """Read a recorded sequence (multi-page TIFF, folder of images or video) and its truth, whole.

    The frames of :func:`open_sequence` (the same options, conversions and errors),
    loaded into one (n, H, W) array.

    Parameters
    ----------
    path : str or Path
        ``.tif``/``.tiff`` (pages are frames), a folder of images (natural name
        order) or a video file (``VIDEO_SUFFIXES``, decoded by OpenCV).
    **options
        The keyword options of :func:`open_sequence`: ``truth``, ``name``, ``dt_s``,
        ``pixel_um``, ``min_frames``, ``select``, ``bit_depth``, ``series``.

    Returns
    -------
    ImageSequence
        With ``frames`` an ndarray, shape (n_frames, H, W).

    Raises
    ------
    DataReadError, InvalidStackError, ConfigError
        As :func:`open_sequence`.
    TypeError
        An option :func:`open_sequence` does not take.

    Examples
    --------
    >>> import pathlib, tempfile
    >>> import numpy as np
    >>> import workbench as wb
    >>> path = pathlib.Path(tempfile.mkdtemp()) / "seq.tif"
    >>> _ = wb.io.write_sequence(path, np.arange(3 * 8 * 8, dtype=np.uint16).reshape(3, 8, 8))
    >>> seq = wb.io.read_sequence(path, dt_s=0.1)
    >>> type(seq.frames).__name__, seq.frames.shape, seq.dt_s, seq.dt_s_source
    ('ndarray', (3, 8, 8), 0.1, 'given: dt_s')
    """
    seq = open_sequence(path, **options)
    return replace(seq, frames=np.asarray(seq.frames))


def write_sequence(
    path: str | Path,
    sequence: ImageSequence | np.ndarray | SequenceFrames,
    *,
    truth_path: str | Path | None = None,
) -> Path:
    """Write frames as a multi-page TIFF (dtype kept) and, optionally, the truth as CSV.

    Both files are written through a temporary name and a rename. Streamed frames
    (:class:`SequenceFrames`) are written a frame at a time, as they are read.

    Parameters
    ----------
    path : str or Path
        The ``.tif`` file to write.
    sequence : ImageSequence, ndarray of shape (n_frames, H, W), or SequenceFrames
        The frames (and, for an ImageSequence, the truth).
    truth_path : str or Path, optional
        Where to write the sequence's truth table as CSV.

    Returns
    -------
    Path
        ``path``.

    Raises
    ------
    InvalidStackError
        Frames that are not 3-D, or ``truth_path`` for a sequence without truth.

    Examples
    --------
    >>> import tempfile
    >>> from pathlib import Path
    >>> import numpy as np
    >>> import workbench as wb
    >>> tmp = tempfile.TemporaryDirectory()
    >>> path = wb.io.write_sequence(Path(tmp.name) / "seq.tif", np.zeros((2, 4, 4), np.uint8))
    >>> wb.io.read_sequence(path).frames.shape
    (2, 4, 4)
    >>> tmp.cleanup()
    """
    p = Path(path)
    frames = sequence.frames if isinstance(sequence, ImageSequence) else sequence
    if isinstance(frames, SequenceFrames):
        write_stack_frames(
            p, frames, n_frames=frames.n_frames, frame_shape=frames.frame_shape, dtype=frames.dtype
        )
    else:
        frames = np.asarray(frames)
        if frames.ndim != 3:
            raise InvalidStackError(f"cannot write frames of shape {frames.shape}; expected (frame, y, x)")
        p.parent.mkdir(parents=True, exist_ok=True)
        tmp = p.with_name(p.name + ".partial")
        tifffile.imwrite(tmp, frames, photometric="minisblack", metadata=None)
        tmp.replace(p)
    if truth_path is not None:
        if not isinstance(sequence, ImageSequence) or sequence.truth is None:
            raise InvalidStackError("truth_path given but the sequence carries no truth table")
        t = Path(truth_path)
        tmp_t = t.with_name(t.name + ".partial")
        sequence.truth.to_csv(tmp_t, index=False, lineterminator="\n")
        tmp_t.replace(t)
    return p
