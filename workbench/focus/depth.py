"""Two-plane identification and depth between the gripper tips and the particles (Section 3.3, Eq. 9).

A global focus search through the tips and the particles gives a focus curve with two
local maxima (Figure 7). The tips' plane is told apart by the zero-mean normalised
cross-correlation (Eq. 12) of each frame against a template of the tips (Figure 8),
and the depth between the planes is

    Depth = |P_particle - P_gripper| * M_object_len                       (Eq. 9)

with frame positions P in focus-drive revolutions and M_object_len = 22.20 um/rev;
the paper's 16 and 3 give 288.6 um.

Identification rules (``rule``):

* ``"peaks_by_zncc"`` (default): the two highest interior maxima of the focus curve
  are the two planes; the one whose frame scores the higher ZNCC is the gripper's. It
  needs the focus curve to show both planes, and uses the template only to label them.
* ``"zncc_extrema"``: the paper's words taken literally (Section 3.3.1): the frame of
  highest ZNCC is the gripper's, the frame of lowest ZNCC the particles'. It ignores
  the focus curve, and fails where frames beyond the particles' plane blur the tips
  still more (their ZNCC then falls below the particles' frame's).

Note: the paper's text for Figure 7 calls the highest peak at position 16 the tips'
plane, while Figure 8 and Section 3.3.2 place the tips at 3 and the particles at 16;
this module follows Figure 8 and Eq. 9's numbers.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike

from workbench import constants as K
from workbench.errors import ConfigError, FocusPeakError, InvalidStackError, TemplateError
from workbench.focus.criteria import is_flat_curve
from workbench.focus.stack import normalise_curve

#: Focus travel per motor revolution, um (Section 3.3.2: motor gain x gear ratio x focus).
M_OBJECT_LEN_UM = K.M_OBJECT_LEN_UM

RULES = ("peaks_by_zncc", "zncc_extrema")
SUBPEAKS = ("parabolic", "gaussian", "none")


def depth_um(p_particle: float, p_gripper: float, *, um_per_rev: float = M_OBJECT_LEN_UM) -> float:
    """Eq. 9: ``|P_particle - P_gripper| * M_object_len`` (positions in revolutions, result in um)."""
    if not um_per_rev > 0.0:
        raise ConfigError(f"M_object_len {um_per_rev} um/rev must be positive")
    return abs(float(p_particle) - float(p_gripper)) * float(um_per_rev)


def curve_maxima(values: ArrayLike, *, n: int = 2, min_prominence: float = 0.05) -> list[int]:
    """0-based indices of the ``n`` highest interior local maxima of a focus curve, highest first.

    Maxima are those of :func:`scipy.signal.find_peaks` on the curve normalised to [0, 1]
    with a prominence of at least ``min_prominence`` (so noise wiggles do not count); the
    first and last frames are never interior maxima.

    Raises
    ------
    FocusPeakError
        A flat curve (the same value on every frame), no interior maximum, or fewer than ``n``.
    """
    v = np.asarray(values, dtype=np.float64)
    if v.ndim != 1 or v.size < 3 or not np.all(np.isfinite(v)):
        raise InvalidStackError(f"a focus curve needs at least 3 finite values; got shape {v.shape}")
    if is_flat_curve(v):
        raise FocusPeakError(
            f"the focus curve is flat (every frame scores {v[0]:.6g}): the measure sees no focus in the stack"
        )
    vn = normalise_curve(v)
    from scipy.signal import find_peaks  # imported on use: scipy.signal takes ~1.5 s to import

    peaks, _ = find_peaks(vn, prominence=min_prominence)
    if peaks.size == 0:
        raise FocusPeakError(
            f"the focus curve has no interior maximum (prominence >= {min_prominence}); its highest "
            f"value is at frame {int(np.argmax(v)) + 1} of {v.size}: widen the search range"
        )
    if peaks.size < n:
        found = ", ".join(str(int(p) + 1) for p in peaks)
        raise FocusPeakError(
            f"the focus curve has {peaks.size} interior maximum/maxima (frame {found}) where {n} are "
            "expected (gripper tips and particles): widen the range or lower min_prominence"
        )
    order = np.argsort(-vn[peaks], kind="stable")
    return [int(p) for p in peaks[order[:n]]]


def local_subpeak(values: ArrayLike, index: int, kind: str = "parabolic") -> float:
    """Sub-step position (frame from 1) of the maximum at 0-based ``index``, from its two neighbours.

    ``"parabolic"``: vertex of the 3-point parabola; ``"gaussian"``: the same on the log of
    the values (NaN if one is not positive); ``"none"``: the integer frame. The offset is
    kept within half a step of the integer peak.
    """
    if kind not in SUBPEAKS:
        raise ConfigError(f"unknown sub-peak fit {kind!r}; expected one of {SUBPEAKS}")
    v = np.asarray(values, dtype=np.float64)
    if kind == "none" or index <= 0 or index >= v.size - 1:
        return float(index + 1)
    three = v[index - 1 : index + 2]
    if kind == "gaussian":
        if np.any(three <= 0.0):
            return math.nan
        three = np.log(three)
    left, centre, right = three
    denominator = left - 2.0 * centre + right
    if not denominator < 0.0:
        return float(index + 1)
    return float(index + 1) + float(np.clip(0.5 * (left - right) / denominator, -0.5, 0.5))


def check_template(template: np.ndarray, frame: np.ndarray) -> None:
    """Refuse a template that is not 2-D, larger than the frame, or of another dtype than the frames.

    Raises
    ------
    TemplateError
    """
    t, f = np.asarray(template), np.asarray(frame)
    if t.ndim != 2:
        raise TemplateError(f"template has shape {t.shape}; expected a 2-D grey image")
    if t.dtype != f.dtype:
        raise TemplateError(
            f"template dtype {t.dtype} differs from the frames' {f.dtype}; capture it with the same camera "
            "or convert it to the frames' dtype"
        )
    if t.shape[0] > f.shape[0] or t.shape[1] > f.shape[1]:
        raise TemplateError(
            f"template {t.shape} is larger than the frames {f.shape}; expected a smaller crop"
        )
    if t.size < 9 or min(t.shape) < 3:
        raise TemplateError(f"template {t.shape} is too small to match; expected at least 3 x 3 px")


def template_scores(
    frames: ArrayLike, template: np.ndarray, *, levels: int = 2, only: Sequence[int] | None = None
) -> np.ndarray:
    """Best ZNCC (Eq. 12-13) of ``template`` over each frame, coarse to fine (Figure 8).

    Parameters
    ----------
    frames : array_like, shape (n, H, W)
    template : ndarray, shape (h, w)
        Same dtype as the frames, no larger than them.
    levels : int
        Pyramid levels of :func:`workbench.tracking.template.match_template`.
    only : sequence of int, optional
        Score only these frames (0-based indices; see :func:`frames_the_rule_reads`);
        the others are NaN.
    """
    from workbench.tracking.template import match_template

    stack = np.asarray(frames)
    if stack.ndim != 3 or stack.shape[0] < 1:
        raise InvalidStackError(f"frames have shape {stack.shape}; expected (frame, y, x)")
    check_template(template, stack[0])
    wanted = range(stack.shape[0]) if only is None else sorted(set(only))
    scores = np.full(stack.shape[0], np.nan)
    for k in wanted:
        scores[k] = match_template(stack[k], template, levels=levels, subpixel=False).score
    return scores


def frames_the_rule_reads(curve: ArrayLike, rule: str, *, min_prominence: float = 0.05) -> list[int]:
    """0-based frames whose template scores :func:`estimate_depth` reads under ``rule``.

    ``peaks_by_zncc`` compares the scores of the curve's two maxima only, so a caller
    that must be quick (the rig's coarse search) scores just those; ``zncc_extrema``
    reads every frame.

    Raises
    ------
    FocusPeakError
        Fewer than two maxima under ``peaks_by_zncc`` (as :func:`estimate_depth` would).
    ConfigError
        Unknown rule.
    """
    if rule not in RULES:
        raise ConfigError(f"unknown identification rule {rule!r}; expected one of {RULES}")
    v = np.asarray(curve, dtype=np.float64)
    if rule == "peaks_by_zncc":
        return sorted(curve_maxima(v, n=2, min_prominence=min_prominence))
    return list(range(v.size))


@dataclass(frozen=True)
class DepthEstimate:
    """Which maximum is which, and the depth between them.

    Frames are numbered from 1; ``*_subframe`` are the sub-step positions of the two
    maxima (equal to the integer frames when no fit is asked).
    """

    gripper_frame: int
    particle_frame: int
    depth_um: float
    gripper_subframe: float
    particle_subframe: float
    depth_subpeak_um: float
    maxima_frames: tuple[int, ...]
    rule: str
    subpeak: str
    step_um: float
    zncc_at_maxima: tuple[float, ...] = field(default=())

    def as_dict(self) -> dict[str, object]:
        """Fields for ``depth.json``."""
        return {
            "gripper_frame": self.gripper_frame,
            "particle_frame": self.particle_frame,
            "depth_um": self.depth_um,
            "gripper_subframe": self.gripper_subframe,
            "particle_subframe": self.particle_subframe,
            "depth_subpeak_um": self.depth_subpeak_um,
            "maxima_frames": list(self.maxima_frames),
            "zncc_at_maxima": list(self.zncc_at_maxima),
            "rule": self.rule,
            "subpeak": self.subpeak,
            "step_um": self.step_um,
        }


def estimate_depth(
    curve: ArrayLike,
    scores: Sequence[float] | np.ndarray,
    *,
    step_um: float = M_OBJECT_LEN_UM,
    rule: str = "peaks_by_zncc",
    subpeak: str = "parabolic",
    min_prominence: float = 0.05,
) -> DepthEstimate:
    """Identify the gripper's and the particles' frames and the depth between them (Eq. 9).

    Parameters
    ----------
    curve : array_like, shape (n,)
        Focus measure of each frame (E_PHF2 in the paper, Figure 7).
    scores : array_like, shape (n,)
        ZNCC of each frame against the tips template (Figure 8).
    step_um : float
        Focus travel between frames (one revolution, 22.20 um, in the paper).
    rule : str
        ``"peaks_by_zncc"`` or ``"zncc_extrema"`` (see the module notes).
    subpeak : str
        Sub-step fit around each maximum: ``"parabolic"``, ``"gaussian"`` or ``"none"``.
    min_prominence : float
        Least prominence of a maximum on the normalised curve.

    Raises
    ------
    FocusPeakError
        No interior maximum, or one where two are expected; both planes in one frame.
    ConfigError
        Unknown rule or sub-peak fit; curve and scores of different lengths.
    """
    if rule not in RULES:
        raise ConfigError(f"unknown identification rule {rule!r}; expected one of {RULES}")
    v = np.asarray(curve, dtype=np.float64)
    s = np.asarray(scores, dtype=np.float64)
    if v.shape != s.shape:
        raise ConfigError(f"focus curve ({v.size} frames) and template scores ({s.size}) differ in length")
    if rule == "peaks_by_zncc":
        maxima = curve_maxima(v, n=2, min_prominence=min_prominence)
        a, b = maxima
        gripper, particle = (a, b) if s[a] >= s[b] else (b, a)
    else:
        maxima = curve_maxima(v, n=1, min_prominence=min_prominence)  # still refuse a curve with no peak
        gripper, particle = int(np.argmax(s)), int(np.argmin(s))
        if gripper == particle:
            raise FocusPeakError("the template scores are constant: the two planes cannot be told apart")
    g_sub = local_subpeak(v, gripper, subpeak)
    p_sub = local_subpeak(v, particle, subpeak)
    return DepthEstimate(
        gripper_frame=gripper + 1,
        particle_frame=particle + 1,
        depth_um=depth_um(particle + 1, gripper + 1, um_per_rev=step_um),
        gripper_subframe=g_sub,
        particle_subframe=p_sub,
        depth_subpeak_um=abs(p_sub - g_sub) * step_um if math.isfinite(p_sub - g_sub) else math.nan,
        maxima_frames=tuple(m + 1 for m in maxima),
        rule=rule,
        subpeak=subpeak,
        step_um=float(step_um),
        zncc_at_maxima=tuple(float(s[m]) for m in maxima),
    )
