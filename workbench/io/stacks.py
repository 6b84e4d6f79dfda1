"""Read and write focus stacks: multi-page TIFF and folders of images.

:func:`read_stack` loads a whole stack into memory; :func:`open_stack` opens it to
be read a frame at a time (:class:`StackReader`), so a recording of thousands of
frames is scored in constant memory, and :func:`write_stack_frames` writes one the
same way.

Frame order is kept: a TIFF's page order, or a folder's file names in natural
order (``img2`` before ``img10``). A TIFF with more axes than the frames'
(OME-TIFF, ImageJ hyperstack) gives the planes :mod:`workbench.io.tiff_axes`
chooses. Pixels keep their dtype (8/16-bit integers or
float). Float data outside [0, 1] is rescaled by the stack's global minimum and
maximum (one linear map for all frames, so relative focus values are kept) and
the rescaling is recorded in ``notes``. Integer levels of a camera with fewer bits
than its container (12-bit data in 16-bit TIFFs) are scaled by that camera's full
scale when ``bit_depth`` or the file says so (:mod:`workbench.io.bit_depth`). RGB
frames are converted to grey (``skimage.color.rgb2gray``, Rec. 709 luma) with a
:class:`ColourConversionWarning`.
"""

from __future__ import annotations

import re
import warnings
from collections.abc import Iterable, Iterator, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import cv2
import numpy as np
import tifffile
from skimage.color import rgb2gray

from workbench.datatypes import FocusStack
from workbench.errors import DataReadError, InvalidStackError
from workbench.io.bit_depth import full_scale, low_range_note, scaled
from workbench.io.tiff_axes import (
    TiffLayout,
    iter_planes,
    quiet_tifffile,
    refuse_select,
    tiff_layout,
)
from workbench.io.z_positions import ZGiven

IMAGE_SUFFIXES = (".tif", ".tiff", ".png", ".bmp", ".jpg", ".jpeg", ".pgm")


class ColourConversionWarning(UserWarning):
    """RGB frames were converted to grey on reading (``skimage.color.rgb2gray``, Rec. 709 luma).

    Examples
    --------
    >>> from workbench.io import ColourConversionWarning
    >>> issubclass(ColourConversionWarning, UserWarning)
    True
    """


def _natural_key(path: Path) -> list[object]:
    return [int(t) if t.isdigit() else t.lower() for t in re.split(r"(\d+)", path.name)]


def read_image_file(path: Path) -> np.ndarray:
    """Return the pixels of one image file as stored: TIFF by tifffile, other formats by OpenCV (RGB order).

    Parameters
    ----------
    path : Path
        A TIFF, PNG, JPEG, BMP or other file OpenCV reads.

    Returns
    -------
    ndarray
        The file's array in its own dtype; colour images in RGB(A) order (OpenCV's BGR
        turned round), neither converted to grey nor scaled.

    Raises
    ------
    DataReadError
        The file cannot be read, or is no image.

    Examples
    --------
    >>> import tempfile, pathlib, numpy as np, cv2
    >>> from workbench.io.stacks import read_image_file
    >>> path = pathlib.Path(tempfile.mkdtemp()) / "f.png"
    >>> _ = cv2.imwrite(str(path), np.full((4, 6), 7, np.uint8))
    >>> read_image_file(path).shape, int(read_image_file(path)[0, 0])
    ((4, 6), 7)
    """
    try:
        if path.suffix.lower() in (".tif", ".tiff"):
            with quiet_tifffile():
                return tifffile.imread(path)
        data = cv2.imread(str(path), cv2.IMREAD_UNCHANGED)
    except Exception as exc:  # tifffile raises several types for corrupt files
        raise DataReadError(f"cannot read image {path}: {exc}") from exc
    if data is None:
        raise DataReadError(f"cannot read image {path}: not a readable image file")
    if data.ndim == 3 and data.shape[2] in (3, 4):  # OpenCV gives BGR(A)
        data = data[..., 2::-1] if data.shape[2] == 3 else data[..., [2, 1, 0, 3]]
    return data


def _to_grey(frames: np.ndarray, source: str, notes: list[str]) -> np.ndarray:
    """Convert an (n, H, W, 3|4) RGB(A) stack to grey, keeping the integer dtype."""
    warnings.warn(
        f"{source}: RGB frames converted to grey (Rec. 709 luma)",
        ColourConversionWarning,
        stacklevel=3,
    )
    notes.append("RGB converted to grey (skimage.color.rgb2gray)")
    rgb = frames[..., :3]
    grey = rgb2gray(rgb)  # float in [0, 1] for integer input
    if np.issubdtype(frames.dtype, np.integer):
        top = np.iinfo(frames.dtype).max
        return np.rint(grey * top).astype(frames.dtype)
    return grey


def image_files(folder: Path) -> tuple[Path, ...]:
    """Return the image files of ``folder`` in natural name order (``f2`` before ``f10``).

    Parameters
    ----------
    folder : Path
        A folder of frames, one image file each.

    Returns
    -------
    tuple of Path
        The files whose suffix is one of ``IMAGE_SUFFIXES``, in natural order.

    Raises
    ------
    DataReadError
        The folder holds no image file.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> from workbench.io.stacks import image_files
    >>> folder = pathlib.Path(tempfile.mkdtemp())
    >>> for name in ("f10.png", "f2.png", "notes.txt"):
    ...     _ = (folder / name).write_bytes(b"")
    >>> [f.name for f in image_files(folder)]
    ['f2.png', 'f10.png']
    """
    files = sorted((f for f in folder.iterdir() if f.suffix.lower() in IMAGE_SUFFIXES), key=_natural_key)
    if not files:
        raise DataReadError(f"folder {folder} holds no image files ({', '.join(IMAGE_SUFFIXES)})")
    return tuple(files)


def _folder_note(files: tuple[Path, ...]) -> str:
    return f"{len(files)} files in natural order: {files[0].name} .. {files[-1].name}"


def workbench_metadata(path: Path) -> tuple[list[float] | None, float | None]:
    """Return the z positions (um) and true in-focus frame that :func:`write_stack` stored in a TIFF, if any.

    Parameters
    ----------
    path : Path
        A TIFF file.

    Returns
    -------
    (list of float or None, float or None)
        ``z_um`` and ``true_frame`` of the workbench's metadata; (None, None) for a file
        without it or one that cannot be read.

    Examples
    --------
    >>> import tempfile, pathlib, numpy as np
    >>> from workbench.io.stacks import workbench_metadata
    >>> import tifffile
    >>> path = pathlib.Path(tempfile.mkdtemp()) / "plain.tif"
    >>> tifffile.imwrite(path, np.zeros((2, 4, 4), np.uint8))
    >>> workbench_metadata(path)
    (None, None)
    """
    try:
        with quiet_tifffile(), tifffile.TiffFile(path) as tif:
            meta = tif.shaped_metadata
    except Exception:
        return None, None
    if not meta or not isinstance(meta[0], dict) or "z_um" not in meta[0]:
        return None, None
    return list(meta[0]["z_um"]), meta[0].get("true_frame")


def read_stack(path: str | Path, **options: Any) -> FocusStack:
    """Read a focus stack from a multi-page TIFF or a folder of images, whole.

    The frames of :func:`open_stack` (the same options, checks and conversions), loaded
    into one array (:meth:`StackReader.load`).

    Parameters
    ----------
    path : str or Path
        A ``.tif``/``.tiff`` file (pages are frames) or a folder of image files.
    **options
        The keyword options of :func:`open_stack`: ``z_step_um``, ``z_table``,
        ``true_frame``, ``true_z_um``, ``name``, ``min_frames``, ``select``,
        ``bit_depth``, ``series``.

    Returns
    -------
    FocusStack
        The frames (n, H, W) with their dtype kept (float64 where rescaled), ``z_um``
        (um, NaN when unknown) and ``z_um_source``, name, source, ``true_frame``,
        ``true_z_um`` and ``notes`` on what was done on reading.

    Raises
    ------
    DataReadError
        Missing path, unreadable or unknown file, empty folder.
    InvalidStackError
        Too few frames, frames of different sizes, NaN/inf pixels, two varying axes
        without ``select``, a level above the full scale of ``bit_depth``.
    ConfigError
        As :func:`open_stack`.
    TypeError
        An option :func:`open_stack` does not take.

    References
    ----------
    .. [1] R.-J. Chang and Y.-C. Chien, "Polymer Microgripper with Autofocusing and
       Visual Tracking Operations to Grip Particle Moving in Liquid", Actuators
       7(2):27, 2018, Section 3.2 (focus stacks scored for Figures 5 and 6).

    Examples
    --------
    >>> import pathlib, tempfile
    >>> import numpy as np
    >>> import workbench as wb
    >>> frames = np.random.default_rng(0).integers(0, 256, (4, 16, 24), dtype=np.uint8)
    >>> path = wb.io.write_stack(pathlib.Path(tempfile.mkdtemp()) / "stack.tif", frames)
    >>> stack = wb.io.read_stack(path, z_step_um=22.2)
    >>> stack.frames.shape, stack.dtype, stack.z_um.tolist()
    ((4, 16, 24), dtype('uint8'), [0.0, 22.2, 44.4, 66.6])
    >>> bool(np.array_equal(stack.frames, frames)), stack.z_um_source
    (True, 'given: z_step_um')
    """
    return open_stack(path, **options).load()


def stack_metadata(stack: FocusStack | StackReader) -> dict[str, object]:
    """Return what a written TIFF stores of a stack (name, source, z_um, true_frame), for reading it back.

    Parameters
    ----------
    stack : FocusStack or StackReader
        The stack.

    Returns
    -------
    dict
        ``name``, ``source``, ``z_um`` (list of float, um) and, when known, ``true_frame``.

    Examples
    --------
    >>> import numpy as np
    >>> from workbench.datatypes import FocusStack
    >>> from workbench.io import stack_metadata
    >>> stack = FocusStack(np.zeros((2, 4, 4), np.uint8), np.array([0.0, 22.2]), "s", "synth:doc")
    >>> stack_metadata(stack)
    {'name': 's', 'source': 'synth:doc', 'z_um': [0.0, 22.2]}
    """
    meta: dict[str, object] = {
        "name": stack.name,
        "source": stack.source,
        "z_um": [float(z) for z in stack.z_um],
    }
    if stack.true_frame is not None:
        meta["true_frame"] = stack.true_frame
    return meta


def write_stack(path: str | Path, stack: FocusStack | np.ndarray) -> Path:
    """Write frames as a multi-page TIFF (one page per frame, dtype kept), atomically.

    The stack's source and z positions go into the TIFF's ImageDescription as JSON,
    where :func:`read_stack` finds them again.

    Parameters
    ----------
    path : str or Path
        The ``.tif`` file to write (its folder is created).
    stack : FocusStack or ndarray, shape (n_frames, H, W)
        The frames, and for a FocusStack its metadata (:func:`stack_metadata`).

    Returns
    -------
    Path
        ``path``, the file written.

    Raises
    ------
    InvalidStackError
        Frames that are not 3-D (frame, y, x).

    Examples
    --------
    >>> import tempfile
    >>> from pathlib import Path
    >>> import numpy as np
    >>> import workbench as wb
    >>> tmp = tempfile.TemporaryDirectory()
    >>> frames = np.zeros((3, 8, 8), dtype=np.uint16)
    >>> path = wb.io.write_stack(Path(tmp.name) / "zeros.tif", frames)
    >>> path.name, wb.io.read_stack(path).frames.shape
    ('zeros.tif', (3, 8, 8))
    >>> tmp.cleanup()
    """
    p = Path(path)
    frames = stack.frames if isinstance(stack, FocusStack) else np.asarray(stack)
    if frames.ndim != 3:
        raise InvalidStackError(f"cannot write frames of shape {frames.shape}; expected (frame, y, x)")
    meta = stack_metadata(stack) if isinstance(stack, FocusStack) else {}
    p.parent.mkdir(parents=True, exist_ok=True)
    tmp = p.with_name(p.name + ".partial")
    tifffile.imwrite(tmp, frames, metadata=meta or None, photometric="minisblack")
    tmp.replace(p)
    return p


# --- streaming ---------------------------------------------------------------------------


@dataclass(frozen=True)
class StackReader:
    """A focus stack on disk, read one frame at a time by :meth:`iter_frames`.

    The attributes mirror :class:`~workbench.datatypes.FocusStack` (``name``,
    ``source``, ``z_um``, ``true_frame``, ``notes``, ``n_frames``) so code that only
    iterates frames takes either. Made by :func:`open_stack`.

    Parameters
    ----------
    path : Path
        The TIFF file or the folder.
    name : str
        Short name used in result tables.
    source : str
        Where the frames came from (the path as given).
    n_frames : int
        Number of frames.
    frame_shape : (int, int)
        Height and width of every frame (px).
    dtype : numpy.dtype
        Pixel type of the frames :meth:`iter_frames` yields (float data rescaled to [0, 1],
        and integer levels scaled by a camera's full scale, come as float64).
    z_um : numpy.ndarray
        Focus position of each frame (um; NaN where unknown).
    true_frame : float or None, optional
        The in-focus frame (from 1) when the file records it.
    notes : tuple of str, optional
        What was done on reading (conversions, axes chosen).
    files : tuple of Path, optional
        The image files of a folder, in natural name order (empty for a TIFF file).
    float_range : (float, float) or None, optional
        Lowest and highest value of float data, mapped linearly to [0, 1] for all frames.
    layout : TiffLayout or None, optional
        The TIFF's axes and the planes read (:func:`workbench.io.tiff_axes.tiff_layout`).
    full_scale : int or None, optional
        The level that maps to 1.0 when the camera has fewer bits than the file's type
        (:mod:`workbench.io.bit_depth`); the frames are stored as ``stored_dtype``.
    stored_dtype : numpy.dtype or None, optional
        Pixel type of the frames as stored, when ``full_scale`` rescales them.
    scaled_dtype : numpy.dtype, optional
        The float type of frames scaled by ``full_scale`` (float64 for focus stacks,
        float32 for tracking sequences, which are long).
    z_um_source : str or None, optional
        Where ``z_um`` came from (see :class:`~workbench.datatypes.FocusStack`).
    true_z_um : float or None, optional
        The in-focus Z (um) when known.

    Examples
    --------
    >>> import tempfile
    >>> from pathlib import Path
    >>> import numpy as np
    >>> import workbench as wb
    >>> tmp = tempfile.TemporaryDirectory()
    >>> frames = np.random.default_rng(0).integers(0, 256, (3, 8, 8), dtype=np.uint8)
    >>> reader = wb.io.open_stack(wb.io.write_stack(Path(tmp.name) / "s.tif", frames))
    >>> reader.n_frames, reader.frame_shape, reader.dtype
    (3, (8, 8), dtype('uint8'))
    >>> [int(f.sum()) == int(g.sum()) for f, g in zip(reader.iter_frames(), frames)]
    [True, True, True]
    >>> tmp.cleanup()
    """

    path: Path
    name: str
    source: str
    n_frames: int
    frame_shape: tuple[int, int]
    dtype: np.dtype
    z_um: np.ndarray
    true_frame: float | None = None
    notes: tuple[str, ...] = ()
    files: tuple[Path, ...] = field(default=(), repr=False)
    float_range: tuple[float, float] | None = field(default=None, repr=False)
    layout: TiffLayout | None = field(default=None, repr=False)
    full_scale: int | None = field(default=None, repr=False)
    stored_dtype: np.dtype | None = field(default=None, repr=False)
    scaled_dtype: np.dtype = field(default=np.dtype(np.float64), repr=False)
    z_um_source: str | None = None
    true_z_um: float | None = None

    def iter_frames(self, start: int = 0, stop: int | None = None) -> Iterator[np.ndarray]:
        """Yield the frames in order as 2-D grey arrays; only one frame is held at a time.

        Parameters
        ----------
        start, stop : int
            The frames ``start:stop`` (from 0; ``stop`` None: to the end), as a slice: a TIFF
            page or an image file before ``start`` is not read.

        Yields
        ------
        numpy.ndarray
            One frame (H, W) of :attr:`dtype`.

        Raises
        ------
        DataReadError
            A file or page that cannot be read.
        InvalidStackError
            A frame of another size or type than the first.

        Examples
        --------
        >>> import tempfile
        >>> from pathlib import Path
        >>> import numpy as np
        >>> import workbench as wb
        >>> tmp = tempfile.TemporaryDirectory()
        >>> path = wb.io.write_stack(Path(tmp.name) / "s.tif", np.zeros((2, 4, 4), dtype=np.uint8))
        >>> [f.shape for f in wb.io.open_stack(path).iter_frames()]
        [(4, 4), (4, 4)]
        >>> tmp.cleanup()
        """
        first = max(0, int(start))
        for k, raw in enumerate(self._iter_raw(first, stop), start=first + 1):
            yield self._convert(raw, k)

    def load(self) -> FocusStack:
        """Return the stack in memory, every frame read into one array: :func:`read_stack`'s result.

        Returns
        -------
        FocusStack
            The frames (n, H, W), as :meth:`iter_frames` yields them one by one, with this
            reader's Z, truth, name, source and notes.

        Examples
        --------
        >>> import pathlib, tempfile
        >>> import numpy as np
        >>> from workbench.io import open_stack, write_stack
        >>> ramp = np.arange(3 * 4 * 5, dtype=np.uint16).reshape(3, 4, 5)
        >>> path = write_stack(pathlib.Path(tempfile.mkdtemp()) / "ramp.tif", ramp)
        >>> reader = open_stack(path, z_step_um=1.5)
        >>> stack = reader.load()
        >>> bool(np.array_equal(stack.frames, ramp)), stack.z_um.tolist(), stack.z_um_source
        (True, [0.0, 1.5, 3.0], 'given: z_step_um')
        """
        frames = np.empty((self.n_frames, *self.frame_shape), dtype=self.dtype)
        for k, frame in enumerate(self.iter_frames()):
            frames[k] = frame
        record = (self.true_frame, self.notes, self.z_um_source, self.true_z_um)
        return FocusStack(frames, self.z_um, self.name, self.source, *record)

    def _iter_raw(self, start: int = 0, stop: int | None = None) -> Iterator[np.ndarray]:
        if self.files:
            for f in self.files[start:stop]:
                yield read_image_file(f)
            return
        layout = self.layout or tiff_layout(self.path)
        yield from iter_planes(self.path, layout, start, stop)

    def _convert(self, raw: np.ndarray, k: int) -> np.ndarray:
        frame = _grey_frame(raw, f"{self.source} frame {k}")
        if frame.shape != self.frame_shape:
            raise InvalidStackError(
                f"{self.source} frame {k} is {frame.shape}; "
                f"frames differ in size (frame 1 is {self.frame_shape})"
            )
        if np.issubdtype(frame.dtype, np.floating):
            if not np.all(np.isfinite(frame)):
                raise InvalidStackError(f"{self.source} frame {k} has NaN or infinite pixels")
            if self.float_range is not None:  # as read_stack: one linear map to [0, 1] for all frames
                lo, hi = self.float_range
                return (frame.astype(np.float64) - lo) / ((hi - lo) or 1.0)
        stored = self.stored_dtype or self.dtype
        if frame.dtype != stored:
            raise InvalidStackError(
                f"{self.source} frame {k} has dtype {frame.dtype}; "
                f"frames differ in type (frame 1 is {stored})"
            )
        if self.full_scale is None:
            return frame
        return scaled(frame, self.full_scale, self.source, k, dtype=self.scaled_dtype.type)


def _grey_frame(data: np.ndarray, source: str) -> np.ndarray:
    """One page or file as a 2-D grey frame (RGB(A) converted, warning once per stack)."""
    data = np.asarray(data)
    if data.ndim == 3 and data.shape[-1] in (3, 4):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", ColourConversionWarning)
            data = _to_grey(data[None], source, [])[0]
    if data.ndim != 2:
        raise InvalidStackError(f"{source}: image data of shape {data.shape} is not a 2-D grey frame")
    if not (
        data.dtype == np.bool_
        or np.issubdtype(data.dtype, np.integer)
        or np.issubdtype(data.dtype, np.floating)
    ):
        raise DataReadError(
            f"{source}: pixel type {data.dtype} is not supported; expected integer or float grey"
        )
    return data


def open_stack(
    path: str | Path,
    *,
    z_step_um: float | None = None,
    true_frame: float | None = None,
    name: str | None = None,
    min_frames: int = 2,
    select: Mapping[str, int] | None = None,
    bit_depth: int | None = None,
    series: int | None = None,
    z_table: str | Path | None = None,
    true_z_um: float | None = None,
) -> StackReader:
    """Open a focus stack (multi-page TIFF or folder of images) to read a frame at a time.

    The checks and conversions of :func:`read_stack`, without loading the frames:
    only the first frame is read here (and, for float data, every frame once, one at
    a time, for the global range that :func:`read_stack` rescales by). A level above
    a ``bit_depth``'s full scale is found when its frame is read; the note on a
    16-bit stack of low levels looks at frame 1 only.

    Parameters
    ----------
    path : str or Path
        A ``.tif``/``.tiff`` file (pages are frames) or a folder of image files.
    z_step_um : float, optional
        Focus-drive step between frames (um; frame 1 at 0). When neither it nor
        ``z_table`` is given: the z positions the workbench wrote into the file, else
        the Z of each plane the file records (OME planes' ``PositionZ``, Micro-Manager
        ``ZPositionUm``), else the file's Z step (OME ``PhysicalSizeZ``, ImageJ
        ``spacing``, Micro-Manager ``z-step_um``), else NaN; the note and ``z_um_source``
        name it (:mod:`workbench.io.z_positions`).
    true_frame : float, optional
        Known best-focus frame (from 1), for scoring accuracy.
    name : str, optional
        Stack name; default the file or folder name without suffix.
    min_frames : int
        Fewest frames accepted.
    select : mapping of str to int, optional
        For a TIFF with more axes than the frames' (OME-TIFF, ImageJ hyperstack): the
        plane to take of each other axis, by tifffile's axis letter, e.g. ``{"C": 1}``
        (see :mod:`workbench.io.tiff_axes`).
    bit_depth : int, optional
        Bits per pixel the camera digitised, when fewer than the file's integer type
        holds (12 for a 12-bit camera's 16-bit TIFF): levels are scored as
        ``level / (2**bit_depth - 1)``, as float64. Default: the file's OME
        ``SignificantBits``, else the type's own range (see :mod:`workbench.io.bit_depth`).
    series : int, optional
        Which image series of a TIFF that holds several (one per stage position of a
        multi-position acquisition); required for such a file.
    z_table : str or Path, optional
        A CSV of each frame's Z, for unevenly spaced planes: columns ``file,z_um`` for a
        folder (one row per image file, by name) or ``frame,z_um`` for a multi-page
        file (frames from 1); the Z must rise or fall throughout. Not with ``z_step_um``.
    true_z_um : float, optional
        Known best-focus Z (um, on the scale of the frames' Z), instead of ``true_frame``.

    Returns
    -------
    StackReader
        Its :meth:`~StackReader.iter_frames` yields the frames one at a time.

    Raises
    ------
    DataReadError
        Missing path, unreadable or unknown file, empty folder.
    InvalidStackError
        Too few frames, pages of different sizes, NaN/inf pixels.
    ConfigError
        As :func:`read_stack`.

    Examples
    --------
    >>> import tempfile
    >>> from pathlib import Path
    >>> import numpy as np
    >>> import workbench as wb
    >>> tmp = tempfile.TemporaryDirectory()
    >>> frames = np.random.default_rng(0).integers(0, 256, (5, 16, 16), dtype=np.uint8)
    >>> reader = wb.io.open_stack(wb.io.write_stack(Path(tmp.name) / "s.tif", frames), z_step_um=22.2)
    >>> curves = wb.focus.curve(reader, ["e_phf2"])  # scored a frame at a time
    >>> curves.shape, float(curves["z_um"].iloc[-1])
    ((5, 6), 88.8)
    >>> tmp.cleanup()
    """
    z_given = ZGiven(z_step_um, true_frame, z_table, true_z_um)
    return open_frames(
        path, name=name, min_frames=min_frames, select=select, bit_depth=bit_depth, series=series, z=z_given
    )


def open_frames(
    path: str | Path,
    *,
    name: str | None = None,
    min_frames: int = 2,
    select: Mapping[str, int] | None = None,
    bit_depth: int | None = None,
    series: int | None = None,
    z: ZGiven | None = None,
    what: str = "a focus stack",
    scaled_dtype: type = np.float64,
) -> StackReader:
    """Open a TIFF or a folder of images as frames read one at a time (:func:`open_stack`'s engine).

    ``z`` is what the caller gave of a focus stack's Z (:class:`ZGiven`), whose z positions
    come from it or from the file; ``None`` for a time series (``z_um`` all NaN, the
    file's Z calibration ignored). ``what`` names the data in the too-few-frames
    message; ``scaled_dtype`` is the float type of frames scaled by a camera's bit depth.
    """
    p = Path(path)
    if not p.exists():
        raise DataReadError(f"{'stack' if z is not None else 'sequence'} path {p} does not exist")
    notes: list[str] = []
    files: tuple[Path, ...] = ()
    saved: tuple[list[float] | None, float | None] = (None, None)
    layout = None
    if p.is_dir():
        refuse_select(select, p, series)
        files = image_files(p)
        n, rgb = len(files), read_image_file(files[0]).ndim == 3
        notes.append(_folder_note(files))
    elif p.suffix.lower() in (".tif", ".tiff"):
        layout = tiff_layout(p, select, series)
        n, rgb = layout.n_frames, layout.rgb
        notes.extend(layout.notes)
        if z is not None and z.nothing:
            saved = workbench_metadata(p)
    else:
        raise DataReadError(f"{p} is neither a folder nor a TIFF file (.tif, .tiff)")
    if n < min_frames:
        raise InvalidStackError(f"{p} has {n} frame(s); {what} needs at least {min_frames}")
    if rgb:
        warnings.warn(
            f"{p}: RGB frames converted to grey (Rec. 709 luma)", ColourConversionWarning, stacklevel=3
        )
        notes.append("RGB converted to grey (skimage.color.rgb2gray)")
    if z is not None:
        z_um, z_source, true_frame, true_z = z.resolve(
            n, files=files or None, saved=saved, layout=layout, notes=notes
        )
    else:
        z_um, z_source, true_frame, true_z = np.full(n, np.nan), None, None, None
    probe = StackReader(
        p, name or p.stem, str(p.resolve()), n, (0, 0), np.dtype(np.float64), z_um, files=files, layout=layout
    )
    first = _grey_frame(next(probe._iter_raw()), f"{probe.source} frame 1")
    if np.issubdtype(first.dtype, np.floating) and not np.all(np.isfinite(first)):
        # checked here, before frame 1's levels are looked at (the later frames, as they are read)
        raise InvalidStackError(f"{probe.source} frame 1 has NaN or infinite pixels")
    reader = StackReader(
        path=p,
        name=probe.name,
        source=probe.source,
        n_frames=n,
        frame_shape=(int(first.shape[0]), int(first.shape[1])),
        dtype=first.dtype,
        z_um=z_um,
        true_frame=true_frame,
        notes=tuple(notes),
        files=files,
        layout=layout,
        scaled_dtype=np.dtype(scaled_dtype),
        z_um_source=z_source,
        true_z_um=true_z,
    )
    file_bits = layout.significant_bits if layout is not None else None
    scale = full_scale(first.dtype, bit_depth, file_bits, probe.source, notes)
    if scale is not None:
        scaled(first, scale, probe.source)
        changed = {"notes": tuple(notes), "full_scale": scale, "stored_dtype": first.dtype}
        return StackReader(**{**reader.__dict__, **changed, "dtype": np.dtype(scaled_dtype)})
    integer = np.issubdtype(first.dtype, np.integer)
    note = low_range_note(int(first.max()), first.dtype) if bit_depth is None and integer else None
    if note:
        return StackReader(**{**reader.__dict__, "notes": (*notes, note)})
    if np.issubdtype(first.dtype, np.floating):
        lo, hi = _float_range(reader)
        if lo < 0.0 or hi > 1.0:
            notes.append(f"float data rescaled from [{lo:.6g}, {hi:.6g}] to [0, 1]")
            rescaled = {"notes": tuple(notes), "float_range": (lo, hi), "dtype": np.dtype(np.float64)}
            return StackReader(**{**reader.__dict__, **rescaled})
    return reader


def _float_range(reader: StackReader) -> tuple[float, float]:
    """Global minimum and maximum of a float stack, one frame at a time (checks NaN/inf on the way)."""
    lo, hi = np.inf, -np.inf
    for frame in reader.iter_frames():
        lo, hi = min(lo, float(frame.min())), max(hi, float(frame.max()))
    return lo, hi


def write_stack_frames(
    path: str | Path,
    frames: Iterable[np.ndarray],
    *,
    n_frames: int,
    frame_shape: tuple[int, int],
    dtype: np.dtype,
    metadata: dict[str, object] | None = None,
) -> Path:
    """Write ``n_frames`` frames from an iterable as one multi-page TIFF, a frame at a time, atomically.

    The file is the same series :func:`write_stack` writes; it appears under ``path``
    only once every frame is written (a ``.partial`` file is renamed).

    Parameters
    ----------
    path : str or Path
        The ``.tif`` file to write.
    frames : iterable of ndarray, shape (H, W)
        The frames, read as they are written.
    n_frames : int
        How many frames the iterable yields.
    frame_shape : (int, int)
        Height and width of every frame (px).
    dtype : numpy.dtype
        Type of every frame.
    metadata : dict, optional
        JSON metadata for the ImageDescription (see :func:`stack_metadata`).

    Returns
    -------
    Path
        ``path``, there once every frame is written.

    Raises
    ------
    InvalidStackError
        The iterable yields another number of frames, or a frame of another shape or dtype.

    Examples
    --------
    >>> import tempfile
    >>> from pathlib import Path
    >>> import numpy as np
    >>> import workbench as wb
    >>> tmp = tempfile.TemporaryDirectory()
    >>> frames = (np.full((4, 6), k, dtype=np.uint8) for k in range(3))
    >>> path = wb.io.write_stack_frames(Path(tmp.name) / "s.tif", frames, n_frames=3,
    ...                                 frame_shape=(4, 6), dtype=np.uint8)
    >>> wb.io.read_stack(path).frames[:, 0, 0].tolist()
    [0, 1, 2]
    >>> tmp.cleanup()
    """
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    tmp = p.with_name(p.name + ".partial")
    expected = (tuple(frame_shape), np.dtype(dtype))

    def checked() -> Iterator[np.ndarray]:
        count = 0
        for frame in frames:
            count += 1
            if count > n_frames or (frame.shape, frame.dtype) != expected:
                raise InvalidStackError(
                    f"frame {count} of {frame.shape} {frame.dtype} does not fit a stack of "
                    f"{n_frames} x {frame_shape} {np.dtype(dtype)}"
                )
            yield frame
        if count != n_frames:
            raise InvalidStackError(f"{count} frame(s) written; expected {n_frames}")

    try:
        tifffile.imwrite(
            tmp,
            checked(),
            shape=(n_frames, *frame_shape),
            dtype=dtype,
            metadata=metadata or None,
            photometric="minisblack",
        )
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    tmp.replace(p)
    return p
