"""Score a whole focus stack with a list of measures into a tidy table."""

from __future__ import annotations

import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
import pandas as pd
from numpy.typing import ArrayLike

from workbench.errors import ConfigError, InvalidStackError
from workbench.focus.registry import get_measure
from workbench.imaging import as_float_image, as_float_stack, checked_image, checked_stack

CURVE_COLUMNS = ["stack", "frame", "z_um", "measure", "value", "value_norm"]


@dataclass(frozen=True)
class StackScores:
    """Focus curves of one stack.

    Attributes
    ----------
    curves : pandas.DataFrame
        Tidy table with the columns of ``focus_curves.csv``: stack, frame (from 1),
        z_um, measure, value, value_norm (each curve scaled to [0, 1] over the stack).
    ms_per_frame : dict
        Mean wall time per frame of each measure, in ms (measured, machine dependent).
    """

    curves: pd.DataFrame
    ms_per_frame: dict[str, float]

    def curve(self, measure: str) -> np.ndarray:
        """Raw values of one measure, in frame order."""
        rows = self.curves[self.curves["measure"] == measure]
        return rows["value"].to_numpy()


def normalise_curve(values: ArrayLike) -> np.ndarray:
    """Scale a curve to [0, 1] by its min and max; a constant curve maps to all zeros."""
    v = np.asarray(values, dtype=np.float64)
    lo, hi = float(v.min()), float(v.max())
    if hi <= lo:
        return np.zeros_like(v)
    return (v - lo) / (hi - lo)


class StackScorer:
    """Scores frames one at a time, so a stack of any length is scored in constant memory.

    Parameters
    ----------
    measures : sequence of str
        Registry names, checked (with their options) on construction, before any work.
    options : mapping, optional
        Per-measure keyword options, e.g. ``{"e_phf2": {"wavelet": "db2"}}``.
    name : str
        Stack name, for error messages and the ``stack`` column.

    Examples
    --------
    >>> scorer = StackScorer(["e_phf2"])          # doctest: +SKIP
    >>> for frame in reader.frames():             # doctest: +SKIP
    ...     scorer.add(frame)
    >>> scores = scorer.result(z_um=reader.z_um)  # doctest: +SKIP
    """

    def __init__(
        self,
        measures: Sequence[str],
        *,
        options: Mapping[str, Mapping[str, object]] | None = None,
        name: str = "stack",
    ) -> None:
        if len(measures) == 0:
            raise InvalidStackError("no focus measures given; expected at least one name")
        self.entries = [get_measure(m) for m in measures]
        opts = dict(options or {})
        self._kwargs = {e.name: e.check_options(dict(opts.get(e.name, {}))) for e in self.entries}
        self.name = name
        self._values: dict[str, list[float]] = {e.name: [] for e in self.entries}
        self._seconds = dict.fromkeys(self._values, 0.0)
        self._shape: tuple[int, ...] | None = None

    @property
    def n_frames(self) -> int:
        """Frames scored so far."""
        return len(next(iter(self._values.values())))

    def add(self, frame: ArrayLike) -> None:
        """Score one 2-D frame (any integer dtype, or float in [0, 1]) with every measure.

        Raises
        ------
        InvalidStackError
            A frame of another size than the first.
        InvalidImageError
            Not 2-D, NaN/inf pixels or floats outside [0, 1].
        """
        k = self.n_frames + 1
        name = f"{self.name} frame {k}"
        array = np.asarray(frame)
        g = checked_image(array, name=name) if array.dtype == np.uint8 else as_float_image(array, name=name)
        if self._shape is None:
            self._shape = g.shape
        elif g.shape != self._shape:
            raise InvalidStackError(
                f"{self.name} frame {k} is {g.shape}; frames differ in size (frame 1 is {self._shape})"
            )
        self._score(g)

    def _score(self, frame: np.ndarray) -> None:
        """Score a checked frame: uint8 as it is, any other dtype converted to float64 on [0, 1].

        A uint8 frame goes to each measure's 8-bit path where it has one; it is converted
        to float (once, untimed) only if some measure needs that.
        """
        is_uint8 = frame.dtype == np.uint8
        g = None if is_uint8 else frame
        for entry in self.entries:
            kwargs = self._kwargs[entry.name]
            try:
                if is_uint8:
                    start = time.perf_counter()
                    value = entry.score_uint8(frame, kwargs)
                    if value is not None:
                        self._seconds[entry.name] += time.perf_counter() - start
                        self._values[entry.name].append(value)
                        continue
                if g is None:
                    g = as_float_image(frame)
                start = time.perf_counter()
                value = entry.core(g, **kwargs)
            except ConfigError as exc:  # a frame too small for the measure's decomposition, say
                raise ConfigError(f"measure {entry.name}: {exc}") from exc
            self._seconds[entry.name] += time.perf_counter() - start
            self._values[entry.name].append(value)

    def result(self, z_um: ArrayLike | None = None, *, min_frames: int = 2) -> StackScores:
        """The tidy curves of the frames added, with ``z_um`` (um, NaN when not given).

        Raises
        ------
        InvalidStackError
            Fewer than ``min_frames`` frames, or ``z_um`` of another length.
        """
        n = self.n_frames
        if n == 0:
            raise InvalidStackError(f"{self.name} is empty; expected at least {min_frames} frames")
        if n < min_frames:
            raise InvalidStackError(f"{self.name} has {n} frame(s); expected at least {min_frames}")
        if z_um is None:
            z = np.full(n, np.nan)
        else:
            z = np.asarray(z_um, dtype=np.float64)
            if z.shape != (n,):
                raise InvalidStackError(f"z_um has {z.size} value(s) for a stack of {n} frames")
        frames = np.arange(1, n + 1)
        blocks = []
        for entry in self.entries:
            values = np.asarray(self._values[entry.name], dtype=np.float64)
            blocks.append(
                pd.DataFrame(
                    {
                        "stack": self.name,
                        "frame": frames,
                        "z_um": z,
                        "measure": entry.name,
                        "value": values,
                        "value_norm": normalise_curve(values),
                    }
                )
            )
        timings = {name: s * 1e3 / n for name, s in self._seconds.items()}
        return StackScores(pd.concat(blocks, ignore_index=True)[CURVE_COLUMNS], timings)


def score_stack(
    stack: ArrayLike | Sequence[ArrayLike],
    measures: Sequence[str],
    *,
    z_um: ArrayLike | None = None,
    options: Mapping[str, Mapping[str, object]] | None = None,
    stack_name: str = "stack",
) -> StackScores:
    """Score every frame of ``stack`` with every measure in ``measures``.

    Parameters
    ----------
    stack : array_like, shape (n_frames, H, W), or a sequence of 2-D frames
        Any integer or float dtype (floats in [0, 1]); checked and converted once.
        8-bit frames are converted only for measures without an 8-bit path.
    measures : sequence of str
        Registry names (see :func:`workbench.focus.available_measures`).
    z_um : array_like, optional
        Focus-drive position of each frame in um; NaN when not given.
    options : mapping, optional
        Per-measure keyword options, e.g. ``{"e_phf2": {"wavelet": "db2"}}``.
    stack_name : str
        Value of the ``stack`` column.

    Returns
    -------
    StackScores
        Tidy curves and the time per frame of each measure.

    Raises
    ------
    InvalidStackError, InvalidImageError
        Bad stack; UnknownMeasureError for an unknown name (checked before any work).

    See Also
    --------
    StackScorer : the same, a frame at a time (for stacks read from disk as they stream).
    """
    scorer = StackScorer(measures, options=options, name=stack_name)
    frames = checked_stack(stack, min_frames=2, name=stack_name)
    if frames.dtype != np.uint8:  # 8-bit frames are scored as they are, by frame (see StackScorer)
        frames = as_float_stack(frames, min_frames=2, name=stack_name)
    if z_um is not None and np.asarray(z_um).shape != (frames.shape[0],):
        raise InvalidStackError(
            f"z_um has {np.asarray(z_um).size} value(s) for a stack of {frames.shape[0]} frames"
        )
    for frame in frames:  # checked (and converted unless 8-bit) once, above
        scorer._score(frame)
    return scorer.result(z_um)
