"""The docstring sections the readers share, registered once (see :mod:`workbench.docstrings`).

:func:`~workbench.io.read_stack` and :func:`~workbench.io.open_stack` take the
same parameters (section ``io_stack_parameters``), as do
:func:`~workbench.io.open_sequence` and :func:`~workbench.io.read_sequence`
(``io_sequence_parameters``); the TIFF options both families take are written once.
The examples of the readers and writers start from one set-up
(``io_example_setup``: a temporary folder). A reader imports :func:`fill` from
here, so the sections are registered before its docstrings are filled.
"""

from __future__ import annotations

from workbench.docstrings import fill, register

__all__ = ["fill"]

_SELECT = """\
select : mapping of str to int, optional
    For a TIFF with more axes than the frames' (OME-TIFF, ImageJ hyperstack): the
    plane to take of each other axis, by tifffile's axis letter, e.g. ``{"C": 1}``
    (see :mod:`workbench.io.tiff_axes`)."""

_SERIES = """\
series : int, optional
    Which image series of a TIFF that holds several (one per stage position of a
    multi-position acquisition); required for such a file."""

_STACK = f"""\
Parameters
----------
path : str or Path
    A ``.tif``/``.tiff`` file (pages are frames) or a folder of image files.
z_step_um : float, optional
    Focus-drive step between frames (um). When not given: the z positions the
    workbench wrote into the file, else the file's Z calibration (OME
    ``PhysicalSizeZ`` or the planes' ``PositionZ``, ImageJ ``spacing``,
    Micro-Manager ``z-step_um``; the note names it), else NaN.
true_frame : float, optional
    Known best-focus frame (from 1), for scoring accuracy.
name : str, optional
    Stack name; default the file or folder name without suffix.
min_frames : int
    Fewest frames accepted.
{_SELECT}
bit_depth : int, optional
    Bits per pixel the camera digitised, when fewer than the file's integer type
    holds (12 for a 12-bit camera's 16-bit TIFF): levels are scored as
    ``level / (2**bit_depth - 1)``, as float64. Default: the file's OME
    ``SignificantBits``, else the type's own range (see :mod:`workbench.io.bit_depth`).
{_SERIES}"""

_SEQUENCE = f"""\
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
{_SELECT}
bit_depth : int, optional
    Bits per pixel the camera digitised when fewer than the file's type holds:
    levels become ``level / (2**bit_depth - 1)``, as float32 (half the memory of
    float64, twice that of uint16). Default: the file's OME
    ``SignificantBits``, else the type's range (:mod:`workbench.io.bit_depth`).
    The detectors see frames on this scale (their Canny thresholds are 8-bit
    levels), so a 12-bit sequence read on the 16-bit range looks nearly blank.
{_SERIES}"""

register(
    io_stack_parameters=_STACK,
    io_sequence_parameters=_SEQUENCE,
    io_example_setup="""\
>>> import tempfile
>>> from pathlib import Path
>>> import numpy as np
>>> import workbench as wb
>>> tmp = tempfile.TemporaryDirectory()""",
)
