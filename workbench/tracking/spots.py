"""Small spots and the choice of a detector: Crocker-Grier location on OpenCV, and ``detector=auto``.

:func:`locate_spots` finds small bright or dark Gaussian-like spots (radius about 2-6 px,
the particles trackpy's ``locate`` is made for) by the steps of Crocker & Grier 1996: a
band pass (Gaussian of 1 px minus a boxcar of the spot's size), local maxima above a noise
threshold, and the brightness-weighted centroid over a disk of the spot's radius, moved
until it sits within 0.6 px of its integer centre. The filters are OpenCV's and the
centroids are computed for all spots at once, so a frame of 600 spots takes a few ms.

:func:`choose_detector` looks at the first frames of a recording and picks a detector:
the particles' polarity (bright, dark, or both: a bright-field ring or the paper's
ball-lens beads) from the tails of the frame's contrast, their extent from the contrast's
second moment about each particle, and the size of small spots by scale-space selection
(the scale at which the scale-normalised Laplacian of Gaussian peaks, Lindeberg 1998),
which thresholds do not bias. Small spots of one polarity go to :func:`locate_spots`;
everything else (rings, beads wider than 6 px) to the refined circular Hough transform of
:mod:`workbench.tracking.detect`.

Coordinates: x = column, y = row, origin at the centre of pixel (0, 0), px.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING, Any

import cv2
import numpy as np
import pandas as pd
from numpy.typing import ArrayLike
from scipy.spatial import cKDTree

from workbench.errors import ConfigError, InvalidImageError
from workbench.imaging import as_float_image

if TYPE_CHECKING:  # detect imports this module
    from workbench.tracking.detect import DetectorSpec

__all__ = ["POLARITIES", "PROBE_SIDE_PX", "DetectorChoice", "choose_detector", "locate_spots", "resolve"]

#: The particles' polarities a detector takes: brighter or darker than the background.
POLARITIES = ("bright", "dark")

#: Largest spot radius (px, 2 sigma of a Gaussian spot: 2 x its scale-space scale) that
#: ``detector=auto`` gives to the spot locator; wider particles go to the Hough path.
SPOT_RADIUS_MAX_PX = 7.0
#: Largest extent (px, the radius of a uniform disc of the particle's second moment above the
#: noise, :func:`_radius_by_moments`) of a particle that can be a spot: beyond it (the paper's
#: 30-50 um beads, 6-10 px) it is a bead for the Hough path whatever its fine structure's scale.
SPOT_EXTENT_MAX_PX = 6.0
#: Least :attr:`DetectorChoice.spot_share` of a spot choice for which :func:`resolve` looks for no
#: large bead: most of the contrast in blobs of spot size leaves no bead rim of 12 px or more.
SPOT_SHARE_MIN = 0.5
#: Particles the scale-space search looks at: it reads the frames in turn until it has seen this
#: many (a field of colloids has them in its first frame; the median scale of their stronger half
#: is then known to about 1%).
SCALE_PARTICLES_MIN = 200
#: Scales of the scale-space search (px, Gaussian sigma): 0.7 to 6.8 px in steps of 10%.
SCALES_PX = tuple(float(0.7 * 1.1**k) for k in range(25))
#: Centroid disk of the spot locator, as a multiple of the spot's radius (2 sigma): 2.5 sigma,
#: which holds 96% of a Gaussian spot's mass.
DISK_PER_RADIUS = 1.25
#: The band pass's Gaussian of 1 px as OpenCV's ``GaussianBlur`` takes it for float frames (9 taps).
_GAUSS_1PX = cv2.getGaussianKernel(9, 1.0, cv2.CV_32F)


def _float32(image: ArrayLike) -> np.ndarray:
    """Return the frame as float32 in [0, 1] (integer types by their range), checked once."""
    arr = np.asarray(image)
    if arr.ndim == 2 and arr.dtype == np.uint8:
        return arr.astype(np.float32) * np.float32(1.0 / 255.0)
    return as_float_image(arr).astype(np.float32)


def _disk(radius: int) -> np.ndarray:
    offs = np.arange(-radius, radius + 1)
    return (offs[:, None] ** 2 + offs[None, :] ** 2 <= radius * radius + 0.5).astype(np.uint8)


def _median(a: np.ndarray) -> float:
    """Return the median of a finite array, equal to ``np.median``'s, by one partition.

    ``np.median`` partitions at three places (the two middle ranks and the end, for its NaN
    check); one partition at the upper middle rank and the largest value below it give the
    same value in a fraction of the time. The frames this is used on are finite (checked
    on entry).

    Examples
    --------
    >>> values = np.random.default_rng(0).normal(size=1000).astype(np.float32)
    >>> _median(values) == float(np.median(values)), _median(values[1:]) == float(np.median(values[1:]))
    (True, True)
    """
    flat = np.ravel(a)
    half = flat.size // 2
    part = np.partition(flat, half)
    if flat.size % 2:
        return float(part[half])
    return float(np.mean(np.stack([part[:half].max(), part[half]])))


def _above(values: np.ndarray, level: float) -> np.ndarray:
    """Return ``values`` less ``level``, negative differences as zero (float32)."""
    return np.maximum(values - np.float32(level), np.float32(0.0))


def _band_pass(image: ArrayLike, size: int, polarity: str) -> np.ndarray:
    """Return the Crocker-Grier band pass of a frame, the spots positive: Gaussian of 1 px minus a boxcar.

    Float32 in [0, 1] levels. The boxcar is ``size`` px wide (border reflected), the Gaussian
    OpenCV's of sigma 1 px; both have unit sum, so the band pass of the inverted frame (dark
    spots) is the band pass of the frame with the sign turned. An 8-bit frame is filtered as
    it is (its boxcar summed exactly in integers) and scaled once.
    """
    arr = np.asarray(image)
    sign = {"bright": 1.0, "dark": -1.0}.get(polarity)
    if sign is None:
        raise ValueError(f"polarity {polarity!r}: expected 'bright' or 'dark'")
    if arr.ndim == 2 and arr.dtype == np.uint8:
        smooth = cv2.sepFilter2D(arr, cv2.CV_32F, _GAUSS_1PX, _GAUSS_1PX)
        box = cv2.boxFilter(arr, cv2.CV_32F, (size, size), normalize=False, borderType=cv2.BORDER_REFLECT)
        return cv2.addWeighted(smooth, sign / 255.0, box, -sign / (255.0 * size * size), 0.0)
    g = _float32(arr)
    smooth = cv2.GaussianBlur(g, (0, 0), 1.0)
    box = cv2.blur(g, (size, size), borderType=cv2.BORDER_REFLECT)
    return cv2.addWeighted(smooth, sign, box, -sign, 0.0)


def locate_spots(
    image: ArrayLike,
    *,
    radius_px: float = 5.0,
    polarity: str = "bright",
    min_snr: float = 5.0,
    separation_px: float | None = None,
    max_iterations: int = 10,
) -> pd.DataFrame:
    """Small bright or dark spots of one frame, sub-pixel (Crocker & Grier 1996, on OpenCV).

    Parameters
    ----------
    image : array_like, shape (H, W)
        Grey frame: integer types scaled by their range, or float in [0, 1].
    radius_px : float
        Spot radius (px): the boxcar of the band pass is ``2 ceil(r) + 1`` wide and the
        centroid is taken over a disk of radius ``ceil(r)``.
    polarity : {"bright", "dark"}
        Spots brighter or darker than the background (dark spots are located on the
        inverted frame).
    min_snr : float
        A local maximum of the band-passed frame counts as a spot when it exceeds
        ``min_snr`` times the frame's noise there (1.4826 x the median absolute
        deviation of the band-passed frame).
    separation_px : float, optional
        Least distance between two spots (px); default ``ceil(r) + 1``: two maxima closer than
        that share more than half their disks, one spot. Of two closer spots the one of
        smaller mass is dropped.
    max_iterations : int
        Centroid moves at most (each re-centres the disk by whole pixels).

    Returns
    -------
    DataFrame
        Columns ``x``, ``y`` (px), ``r`` (px, the radius used), ``mass`` (summed band-passed
        brightness over the disk, in [0, 1] levels) and ``snr`` (peak over noise); sorted by
        ``y`` then ``x``. Spots whose disk crosses the frame edge are left out.

    Raises
    ------
    InvalidImageError
        A frame that is not 2-D, or float outside [0, 1].
    ConfigError
        Through :class:`~workbench.tracking.detect.DetectorSpec` when used as a detector.

    References
    ----------
    J. C. Crocker and D. G. Grier, J. Colloid Interface Sci. 179:298, 1996 (band pass,
    local maxima, centroid refinement); D. B. Allan et al., trackpy (the same steps in
    ``trackpy.locate``); R.-J. Chang and Y.-C. Chien, Actuators 7(2):27, 2018 (the
    workbench's tracking problem).

    Examples
    --------
    >>> import numpy as np
    >>> from workbench.tracking.spots import locate_spots
    >>> yy, xx = np.mgrid[0:40, 0:60]
    >>> frame = 0.6 - 0.3 * np.exp(-((xx - 20.3) ** 2 + (yy - 15.6) ** 2) / (2 * 2.0 ** 2))
    >>> spots = locate_spots(frame, radius_px=4, polarity="dark")
    >>> spots[["x", "y"]].round(1).values.tolist()
    [[20.3, 15.6]]
    """
    r = max(int(np.ceil(radius_px)), 1)
    bp = _band_pass(image, 2 * r + 1, polarity)
    med = _median(bp)
    noise = 1.4826 * _median(np.abs(bp - np.float32(med)))
    sep = float(separation_px) if separation_px is not None else float(r + 1)
    level = max(min_snr * noise, 1e-6)
    rows, cols = bp.shape
    # local maxima above the noise, away from the edge: the candidates above the level first,
    # then the maximum filter read at them only (the background ``med`` is taken off the values
    # read, not off the frame: the maximum filter commutes with it)
    inner = bp[r : rows - r, r : cols - r]
    iy, ix = np.divmod(np.flatnonzero(inner > np.float32(med + level)), max(cols - 2 * r, 1))
    flat = (iy + r) * cols + (ix + r)
    dil = cv2.dilate(bp, _disk(max(int(np.floor(sep / 2.0)), 1)))
    values = bp.ravel()
    flat = flat[values[flat] >= dil.ravel()[flat]]
    cols_out = ["x", "y", "r", "mass", "snr"]
    if flat.size == 0:
        return pd.DataFrame({c: np.zeros(0) for c in cols_out})
    cy, cx = np.divmod(flat, cols)
    disk = _disk(r).astype(bool)
    oy, ox = (v[disk] for v in np.mgrid[-r : r + 1, -r : r + 1])
    ring = oy * cols + ox  # the disk's flat offsets
    ox32, oy32 = ox.astype(np.float32), oy.astype(np.float32)
    fx = np.zeros(cx.size, np.float32)
    fy = np.zeros(cy.size, np.float32)
    active = np.arange(cx.size)
    for _ in range(max(int(max_iterations), 1)):
        patch = _above(values.take((cy[active] * cols + cx[active])[:, None] + ring), med)
        mass = patch.sum(axis=1)
        safe = np.where(mass > 0, mass, np.float32(1.0))
        dx, dy = (patch @ ox32) / safe, (patch @ oy32) / safe
        fx[active], fy[active] = dx, dy
        step_x = np.where(np.abs(dx) > 0.6, np.sign(dx), 0).astype(np.intp)
        step_y = np.where(np.abs(dy) > 0.6, np.sign(dy), 0).astype(np.intp)
        nx, ny = cx[active] + step_x, cy[active] + step_y
        move = ((step_x != 0) | (step_y != 0)) & (nx >= r) & (nx < cols - r) & (ny >= r) & (ny < rows - r)
        cx[active[move]], cy[active[move]] = nx[move], ny[move]
        active = active[move]
        if active.size == 0:
            break
    centre = cy * cols + cx
    mass = _above(values.take(centre[:, None] + ring), med).sum(axis=1).astype(np.float64)
    x = cx + fx.astype(np.float64)
    y = cy + fy.astype(np.float64)
    snr = _above(values[centre], med).astype(np.float64) / max(noise, 1e-12)
    keep = np.ones(x.size, bool)
    if x.size > 1:  # of two spots closer than the separation, the brighter stays
        pairs = cKDTree(np.column_stack([x, y])).query_pairs(sep - 1e-9, output_type="ndarray")
        if len(pairs):
            order = np.argsort(-mass, kind="stable")
            rank = np.empty_like(order)
            rank[order] = np.arange(order.size)
            for a, b in pairs[np.argsort(np.minimum(rank[pairs[:, 0]], rank[pairs[:, 1]]))]:
                if keep[a] and keep[b]:
                    keep[b if rank[a] < rank[b] else a] = False
    kept = np.flatnonzero(keep)
    kept = kept[np.lexsort((x[kept], y[kept]))]  # by y, then x
    table = np.column_stack([x[kept], y[kept], np.full(kept.size, float(r)), mass[kept], snr[kept]])
    return pd.DataFrame(table, columns=cols_out)


@dataclass(frozen=True)
class DetectorChoice:
    """What :func:`choose_detector` saw and chose.

    Parameters
    ----------
    kind : str
        ``"spots"`` or ``"hough"``.
    polarity : str
        ``"bright"``, ``"dark"`` or ``"both"`` (a ring: bright centre and dark rim, or the reverse).
    radius_px : float
        Estimated particle radius (px): for spots 2 sigma (twice their scale-space scale),
        for Hough particles their extent (the radius of a disc of their second moment).
    reason : str
        One line saying what was chosen and why.
    disk_px : float, optional
        ``kind="spots"``: the centroid disk for :func:`locate_spots` (:func:`spot_disk_px`);
        NaN for ``"hough"``.
    spot_share : float, optional
        The least share, over the frames looked at, of the contrast above the noise that lies
        in blobs no wider than :data:`SPOT_EXTENT_MAX_PX` (:func:`_radius_by_moments`): near 1
        for a field of small spots, near 0 where a bead's rim or a cell holds the contrast;
        NaN when the radius was given.

    References
    ----------
    J. C. Crocker and D. G. Grier, J. Colloid Interface Sci. 179:298, 1996 (the spots);
    R.-J. Chang and Y.-C. Chien, Actuators 7(2):27, 2018, Section 4.2 (the beads, for Hough).

    Examples
    --------
    >>> from workbench.tracking import DetectorChoice
    >>> DetectorChoice("spots", "dark", 2.5, "spots: dark, radius 2.5 px").kind
    'spots'
    """

    kind: str
    polarity: str
    radius_px: float
    reason: str
    disk_px: float = math.nan
    spot_share: float = math.nan


def _contrast(frame: np.ndarray) -> np.ndarray:
    """Frame minus its smooth background (a wide Gaussian): the particles' contrast, float32."""
    return frame - cv2.GaussianBlur(frame, (0, 0), 12.0)


def _radius_by_moments(c: np.ndarray) -> tuple[float, float]:
    """Particle radius (px) from the contrast-weighted second moment of the median particle; spots' share.

    Blobs: ``|c|`` smoothed by 1 px above 4 noise standard deviations, closed by a 5 px
    disk (a ring's dark rim and bright centre become one blob); blobs of fewer than 5 px
    are noise. For each, ``R = sqrt(2 <rho^2>)`` with ``rho`` the distance to its
    ``|c|``-weighted centroid: the radius of a uniform disc, 2 sigma of a Gaussian spot.
    Returns the median R and the share of the blobs' summed ``|c|`` in blobs of R up to
    :data:`SPOT_EXTENT_MAX_PX` (NaN and 0 when no blob is left).
    """
    a = cv2.GaussianBlur(np.abs(c), (0, 0), 1.0)
    sigma = _noise_sigma(cv2.GaussianBlur(c, (0, 0), 1.0))
    mask = (a > 4.0 * sigma + _median(a)).astype(np.uint8)
    mask = cv2.morphologyEx(mask, cv2.MORPH_CLOSE, _disk(2))
    n, labels, stats, _ = cv2.connectedComponentsWithStats(mask, connectivity=8)
    yy, xx = np.nonzero(labels)
    if yy.size == 0:
        return float("nan"), 0.0
    lab: np.ndarray = labels[yy, xx]
    w = np.abs(c[yy, xx]).astype(np.float64)
    m0 = np.bincount(lab, w, n)
    safe = np.where(m0 > 0, m0, 1.0)
    mx, my = np.bincount(lab, w * xx, n) / safe, np.bincount(lab, w * yy, n) / safe
    r2 = np.bincount(lab, w * ((xx - mx[lab]) ** 2 + (yy - my[lab]) ** 2), n) / safe
    ok = (stats[:, cv2.CC_STAT_AREA] >= 5) & (m0 > 0)
    ok[0] = False
    if not ok.any():
        return float("nan"), 0.0
    small = ok & (2.0 * r2 <= SPOT_EXTENT_MAX_PX**2)
    return float(np.sqrt(2.0 * np.median(r2[ok]))), float(m0[small].sum() / m0[ok].sum())


def _scale_by_log(c: np.ndarray) -> tuple[float, int]:
    """Characteristic scale (px, Gaussian sigma) of the particles of one polarity: scale-space selection.

    ``c`` is the contrast with the particles positive. Its scale-normalised Laplacian of
    Gaussian ``L(x, y, s) = -s^2 (laplacian of G_s * c)`` (Lindeberg 1998) is computed at
    :data:`SCALES_PX`; a particle is a local maximum of ``L`` over position and scale
    (3 x 3 x 3) above 5 times the robust noise of ``L`` at that scale, and its scale is that of
    the maximum, refined by a parabola in log-scale. For a Gaussian spot of standard deviation
    ``sigma`` the maximum lies at ``s = sigma``; for a uniform disc of radius R at R/sqrt(2).
    Returns the median scale of the stronger half of the particles (NaN when none) and the
    number of particles.
    """
    stack, planar = [], []
    box = np.ones((3, 3), np.uint8)
    for s in SCALES_PX:
        g = cv2.GaussianBlur(c, (0, 0), s)
        lap = np.float32(-s * s) * cv2.Laplacian(g, cv2.CV_32F, ksize=1)
        stack.append(lap.ravel())
        planar.append(cv2.dilate(lap, box).ravel())
    noise = [_noise_sigma(x.reshape(c.shape)[::2, ::2]) for x in stack]  # a quarter of the pixels
    # the maxima over position and scale, read at the pixels above the noise only; a maximum
    # at the ends of the range is not located in scale
    ks, found = [], []
    for i in range(1, len(stack) - 1):
        at = np.flatnonzero(stack[i] > np.float32(5.0) * np.float32(noise[i]))
        v = stack[i][at]
        at = at[(v >= planar[i - 1][at]) & (v >= planar[i][at]) & (v >= planar[i + 1][at])]
        ks.append(np.full(at.size, i))
        found.append([stack[i - 1][at], stack[i][at], stack[i + 1][at]])
    k = np.concatenate(ks)
    if k.size == 0:
        return float("nan"), 0
    lo, resp, hi = (np.concatenate([f[i] for f in found]).astype(np.float64) for i in range(3))
    curv = lo - 2.0 * resp + hi
    shift = np.where(curv < 0, 0.5 * (lo - hi) / np.where(curv < 0, curv, -1.0), 0.0)
    log_s = np.log(np.asarray(SCALES_PX))[k] + np.clip(shift, -0.5, 0.5) * np.log(1.1)
    strong = resp >= np.median(resp)
    return float(np.exp(np.median(log_s[strong]))), int(k.size)


def _noise_sigma(c: np.ndarray) -> float:
    """Robust noise standard deviation of the contrast (1.4826 x its median absolute deviation)."""
    return 1.4826 * _median(np.abs(c - np.asarray(_median(c), c.dtype)))


def choose_detector(
    frames: ArrayLike, *, n_frames: int = 3, radius_px: float | None = None, polarity: str = "auto"
) -> DetectorChoice:
    """Estimate the particles' size and polarity from the first frames and pick a detector.

    Polarity: the contrast ``c`` (frame minus a 12 px Gaussian background) has a dark tail
    (median minus its 0.05% quantile) and a bright tail (99.95% quantile minus median),
    each less the 3.3 noise standard deviations that Gaussian noise alone reaches there;
    one more than twice the other names the polarity, else the particles are both (a
    bright-field ring). Extent: the contrast-weighted second moment of
    the median particle (:func:`_radius_by_moments`; it counts only the contrast above the
    noise, so it is short of a smooth spot's size but tells a spot from a bead). Particles of
    one polarity and an extent up to :data:`SPOT_EXTENT_MAX_PX` are spots; their radius is
    2 sigma, with sigma the median scale at which the particles' scale-normalised Laplacian of
    Gaussian peaks (:func:`_scale_by_log`: exact for Gaussian spots of any size, free of the
    threshold), the median over the frames read until :data:`SCALE_PARTICLES_MIN` particles
    have been seen (the first alone in a field of colloids). Spots up to
    :data:`SPOT_RADIUS_MAX_PX` go to :func:`locate_spots` with a centroid disk of
    :func:`spot_disk_px` (1.25 times the radius, at least 2 px); others to the refined Hough
    transform, with radii 0.7-1.4 times the extent.

    Parameters
    ----------
    frames : array_like, shape (n, H, W) or (H, W), or SequenceFrames
        The recording (only the first ``n_frames`` are read).
    n_frames : int
        Frames to look at.
    radius_px : float, optional
        The particles' radius (px), when known: it replaces the estimate (a spot of this
        radius up to :data:`SPOT_RADIUS_MAX_PX` goes to :func:`locate_spots`, whose centroid
        disk it becomes; a wider particle to the Hough transform, radii 0.7-1.4 times it).
    polarity : {"auto", "bright", "dark"}
        The particles' polarity, when known; ``"auto"`` estimates it from the tails.

    Returns
    -------
    DetectorChoice
        The kind, polarity and radius chosen, and a line saying so.

    Raises
    ------
    InvalidImageError
        No particle stands out of the noise in the frames looked at (a blank or
        saturated recording): give the detector yourself (``detector=spots`` or ``hough``).

    References
    ----------
    J. C. Crocker and D. G. Grier, J. Colloid Interface Sci. 179:298, 1996; T. Lindeberg,
    Int. J. Comput. Vision 30:79, 1998 (scale selection by the normalised Laplacian); R.-J.
    Chang and Y.-C. Chien, Actuators 7(2):27, 2018, Section 4.2 (Hough circles for the beads).

    Examples
    --------
    >>> import numpy as np
    >>> from workbench.tracking.spots import choose_detector
    >>> yy, xx = np.mgrid[0:120, 0:160]
    >>> frame = np.full((120, 160), 0.6)
    >>> for x0 in range(20, 150, 25):
    ...     for y0 in range(20, 110, 25):
    ...         frame -= 0.3 * np.exp(-((xx - x0 - 0.3) ** 2 + (yy - y0) ** 2) / (2 * 2.0**2))
    >>> choice = choose_detector(frame)
    >>> choice.kind, choice.polarity, round(choice.radius_px)  # 2 sigma of the spots
    ('spots', 'dark', 4)
    """
    if polarity not in ("auto", *POLARITIES):
        raise ConfigError(f"polarity {polarity!r}: expected 'auto', 'bright' or 'dark'")
    if radius_px is not None and not (math.isfinite(radius_px) and radius_px > 0):
        raise ConfigError(f"radius_px {radius_px} must be a finite radius > 0 (px)")
    # a 3-D array or an ImageSequence's frames (read on access): len() and [k] are all it needs
    arr: Any = frames if getattr(frames, "ndim", np.ndim(frames)) == 3 else np.asarray(frames)[None]
    n = min(int(n_frames), len(arr))
    cs = [_contrast(_float32(arr[k])) for k in range(n)]
    c = np.concatenate([x.ravel() for x in cs])
    med = _median(c)
    lo, hi = np.quantile(c, [0.0005, 0.9995])
    floor = 3.3 * _noise_sigma(c)
    dark, bright = max(med - float(lo) - floor, 0.0), max(float(hi) - med - floor, 0.0)
    given = polarity != "auto"
    if given:
        pass
    elif dark > 2.0 * bright:
        polarity = "dark"
    elif bright > 2.0 * dark:
        polarity = "bright"
    else:
        polarity = "both"
    tails = f"contrast above noise: dark {dark:.3f}, bright {bright:.3f}"
    if radius_px is not None:
        return _given_radius(float(radius_px), polarity, f"frames 1-{n}: {tails}")
    moments = [_radius_by_moments(x) for x in cs]
    radii = [r for r, _ in moments if np.isfinite(r)]
    share = min(f for _, f in moments)
    if not radii or (max(dark, bright) <= 0.0 and not given):
        raise InvalidImageError(
            f"detector=auto found no particle standing out of the noise in the first {n} frame(s)"
        )
    radius = float(np.median(radii))
    why = "bright and dark parts (rings)" if polarity == "both" else f"extent above {SPOT_EXTENT_MAX_PX:g} px"
    if polarity != "both" and radius <= SPOT_EXTENT_MAX_PX:
        sign = -1.0 if polarity == "dark" else 1.0
        scales, seen = [], 0
        for x in cs:  # frames until SCALE_PARTICLES_MIN particles have been seen
            v, count = _scale_by_log(sign * x)
            scales += [v] if np.isfinite(v) else []
            seen += count
            if seen >= SCALE_PARTICLES_MIN:
                break
        spot_r = 2.0 * float(np.median(scales)) if scales else radius
        if spot_r <= SPOT_RADIUS_MAX_PX:
            disk = spot_disk_px(spot_r, radius)
            return DetectorChoice(
                "spots",
                polarity,
                spot_r,
                f"detector=auto chose spots: {polarity} particles of radius {spot_r:.1f} px "
                f"(2 x their scale-space scale; {radius:.1f} px above the noise), centroid disk "
                f"{disk:g} px (frames 1-{n}: {tails})",
                disk,
                share,
            )
        why = f"radius {spot_r:.1f} px (scale space) above {SPOT_RADIUS_MAX_PX:g} px"
    return DetectorChoice(
        "hough",
        polarity,
        radius,
        f"detector=auto chose hough: {polarity} particles of radius {radius:.1f} px, {why} "
        f"(frames 1-{n}: {tails})",
        spot_share=share,
    )


def _given_radius(radius_px: float, polarity: str, seen: str) -> DetectorChoice:
    """Return the choice for radius ``radius_px``: spots up to :data:`SPOT_RADIUS_MAX_PX`, else Hough."""
    if polarity != "both" and radius_px <= SPOT_RADIUS_MAX_PX:
        return DetectorChoice(
            "spots",
            polarity,
            radius_px,
            f"detector=auto chose spots: {polarity} particles of the given radius {radius_px:g} px, "
            f"centroid disk {radius_px:g} px ({seen})",
            radius_px,
        )
    why = "bright and dark parts (rings)" if polarity == "both" else f"above {SPOT_RADIUS_MAX_PX:g} px"
    return DetectorChoice(
        "hough",
        polarity,
        radius_px,
        f"detector=auto chose hough: {polarity} particles of the given radius {radius_px:g} px, {why} "
        f"({seen})",
    )


def spot_disk_px(radius_px: float, extent_px: float = math.inf) -> float:
    """Return the spot locator's centroid disk (px) for spots of ``radius_px`` (2 sigma) and ``extent_px``.

    :data:`DISK_PER_RADIUS` times the radius (2.5 sigma), but no more than one pixel beyond 1.5
    times the extent above the noise (:func:`_radius_by_moments`): on faint spots a wider disk
    only adds noise and neighbours to the centroid. At least 2 px.

    Examples
    --------
    >>> from workbench.tracking.spots import spot_disk_px
    >>> spot_disk_px(3.2), spot_disk_px(1.0), spot_disk_px(4.9, extent_px=2.0)
    (4.0, 2.0, 4.0)
    """
    cap = round(1.5 * extent_px) + 1 if math.isfinite(extent_px) else math.inf
    return float(max(min(round(DISK_PER_RADIUS * radius_px), cap), 2))


#: The side (px) of the central window of a frame that the large-bead search of :func:`resolve`
#: reads: its radii reach a third of the window, and its cost grows with the window's pixels
#: times that radius.
PROBE_SIDE_PX = 1024


class _Window:
    """The first frames of a recording cut to a window (rows, columns), read frame by frame."""

    ndim = 3

    def __init__(self, frames: Any, rows: slice, cols: slice) -> None:
        self.frames, self.rows, self.cols = frames, rows, cols

    def __len__(self) -> int:
        return len(self.frames)

    def __getitem__(self, k: int) -> np.ndarray:
        return np.asarray(self.frames[k])[self.rows, self.cols]


def _probe_window(frames: Any) -> Any:
    """Return ``frames`` (n, H, W) or (H, W), cut to their central :data:`PROBE_SIDE_PX` window if larger."""
    shape = getattr(frames, "frame_shape", None) or np.shape(frames)[-2:]
    h, w = int(shape[0]), int(shape[1])
    if h <= PROBE_SIDE_PX and w <= PROBE_SIDE_PX:
        return frames
    r0, c0 = max((h - PROBE_SIDE_PX) // 2, 0), max((w - PROBE_SIDE_PX) // 2, 0)
    rows, cols = slice(r0, r0 + PROBE_SIDE_PX), slice(c0, c0 + PROBE_SIDE_PX)
    stack = frames if getattr(frames, "ndim", np.ndim(frames)) == 3 else np.asarray(frames)[None]
    return _Window(stack, rows, cols)


def resolve(
    spec: DetectorSpec, frames: ArrayLike, *, radius_px: float | None = None, polarity: str = "auto"
) -> tuple[DetectorSpec, str | None]:
    """``spec`` with ``kind="auto"`` replaced by :func:`choose_detector`'s choice, and its line.

    Frames holding bright-field beads of 12 px radius or more (found by their edges,
    :func:`~workbench.tracking.hough.large_bead_spec`, when ``radius_px`` is not given; in a
    frame wider or taller than :data:`PROBE_SIDE_PX`, in its central window of that side, so
    the search's time and memory stay those of a window) get circle fits of the beads' outer
    edge (``kind="hough"``, ``refine="circle"``). That search is skipped for a spot choice
    whose :attr:`~DetectorChoice.spot_share` is at least :data:`SPOT_SHARE_MIN` (small spots
    hold most of the contrast: a field of colloids, where the search would fit hundreds of
    Hough candidates in vain). Otherwise
    a spot choice becomes ``kind="spots"`` with the choice's polarity and centroid disk;
    a Hough choice ``kind="hough"`` with radii 0.7-1.4 times the particles' radius (at
    least 2-3 px) and ``min_dist_px`` 1.6 times the smallest. A spec of another kind is
    returned as it is, with None.

    Parameters
    ----------
    spec : DetectorSpec
        The detector; only ``kind="auto"`` is replaced.
    frames : array_like, shape (n, H, W) or (H, W), or SequenceFrames
        The recording the choice is made from (its first 3 frames).
    radius_px : float, optional
        The particles' radius (px), when known (:func:`choose_detector`).
    polarity : {"auto", "bright", "dark"}
        The particles' polarity, when known.

    Returns
    -------
    (DetectorSpec, str or None)
        The detector to run and the line saying what was chosen (None when ``spec`` was not auto).

    References
    ----------
    J. C. Crocker and D. G. Grier, J. Colloid Interface Sci. 179:298, 1996; R.-J. Chang
    and Y.-C. Chien, Actuators 7(2):27, 2018, Section 4.2.

    Examples
    --------
    >>> import numpy as np
    >>> from workbench.tracking import DetectorSpec
    >>> from workbench.tracking.spots import resolve
    >>> frame = np.full((60, 80), 0.6)
    >>> spec, line = resolve(DetectorSpec(kind="auto"), frame, radius_px=3.0, polarity="dark")
    >>> spec.kind, spec.polarity, spec.radius_px
    ('spots', 'dark', (3.0, 3.0))
    >>> resolve(DetectorSpec(kind="hough"), frame)[1] is None
    True
    """
    if getattr(spec, "kind", None) != "auto":
        return spec, None
    choice = choose_detector(frames, radius_px=radius_px, polarity=polarity)
    from workbench.tracking.hough import large_bead_spec  # hough imports this module

    clearly_spots = choice.kind == "spots" and choice.spot_share >= SPOT_SHARE_MIN
    search = radius_px is None and not clearly_spots
    large = large_bead_spec(_probe_window(frames), spec) if search else None
    if large is not None:  # beads of 12 px and more: located by circle fits of their own edge
        return large
    r = choice.radius_px
    if choice.kind == "spots":
        disk = choice.disk_px
        return replace(spec, kind="spots", polarity=choice.polarity, radius_px=(disk, disk)), choice.reason
    lo, hi = max(0.7 * r, 2.0), max(1.4 * r, 3.0)
    return replace(spec, kind="hough", radius_px=(lo, hi), min_dist_px=max(1.6 * lo, 3.0)), choice.reason
