"""Zero-mean normalised cross-correlation and coarse-to-fine template matching (Eqs. 12-13).

The paper (Section 3.3 and 4.2) scores a window ``f`` of the image against a
template ``t`` with the zero-mean normalised cross-correlation

    ZNCC = sum (f - mean f)(t - mean t) / sqrt( sum (f - mean f)^2 * sum (t - mean t)^2 )   (Eq. 12)

and takes the best placement as the match (Eq. 13). OpenCV's
``TM_CCOEFF_NORMED`` is the same quantity; :func:`zncc` uses it and
:func:`zncc_direct` evaluates Eq. 12 literally with numpy as the reference.

Coordinates: x = column, y = row, origin at the centre of pixel (0, 0), y down.
A template of size (h, w) placed with its top-left pixel at (u, v) has its
centre at ``(u + (w - 1) / 2, v + (h - 1) / 2)``.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np
from numpy.typing import ArrayLike, NDArray

from workbench.errors import ConfigError, InvalidImageError
from workbench.imaging import as_float_image

__all__ = ["Match", "match_template", "zncc", "zncc_direct"]

#: Window (or template) variance per pixel below which it counts as flat, in
#: squared [0, 1] grey units: far below one grey level of an 8-bit camera
#: ((1/255)^2 = 1.5e-5). Flat windows have no defined ZNCC; they score 0.
FLAT_VARIANCE = 1e-10

#: Smallest template side kept at the coarsest pyramid level (px); coarser
#: levels are dropped when the template would shrink below it.
MIN_COARSE_TEMPLATE_PX = 5

#: Half-width (in placements) of the window re-searched at each finer level.
REFINE_HALF_WIDTH = 2


@dataclass(frozen=True)
class Match:
    """Best placement of a template in an image.

    Parameters
    ----------
    x, y : float
        Template centre in image pixels (x = column, y = row), sub-pixel when asked.
    score : float
        ZNCC (Eq. 12) at the best integer placement, in [-1, 1].

    References
    ----------
    R.-J. Chang and Y.-C. Chien, Actuators 7(2):27, 2018, Eqs. 12-13.

    Examples
    --------
    >>> from workbench.tracking import Match
    >>> Match(x=12.25, y=8.0, score=0.97).score
    0.97
    """

    x: float
    y: float
    score: float


def _check_pair(image: ArrayLike, template: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
    tmpl_arr = np.asarray(template)
    img_arr = np.asarray(image)
    if tmpl_arr.ndim != img_arr.ndim:
        raise InvalidImageError(
            f"template has {tmpl_arr.ndim} dimension(s) {tmpl_arr.shape} but the image has "
            f"{img_arr.ndim} {img_arr.shape}; expected two 2-D grey arrays"
        )
    img = as_float_image(img_arr, name="image")
    tmpl = as_float_image(tmpl_arr, name="template")
    if tmpl.shape[0] > img.shape[0] or tmpl.shape[1] > img.shape[1]:
        raise InvalidImageError(
            f"template {tmpl.shape} is larger than the image {img.shape}; expected a template "
            "no larger than the image in either axis"
        )
    return img, tmpl


def _window_variance(img: np.ndarray, shape: tuple[int, int]) -> NDArray[np.float64]:
    """Per-pixel variance of every valid (h, w) window, from float64 integral images."""
    h, w = shape
    s1 = cv2.integral(img)  # float64, (H + 1, W + 1)
    s2 = cv2.integral(img * img)

    def box(s: np.ndarray) -> np.ndarray:
        return s[h:, w:] - s[:-h, w:] - s[h:, :-w] + s[:-h, :-w]

    n = float(h * w)
    mean = box(s1) / n
    return np.maximum(box(s2) / n - mean * mean, 0.0)


def _zncc_float(img: np.ndarray, tmpl: np.ndarray) -> NDArray[np.float64]:
    """ZNCC map of already converted float64 arrays (no checks)."""
    h, w = tmpl.shape
    out_shape = (img.shape[0] - h + 1, img.shape[1] - w + 1)
    if float(tmpl.var()) <= FLAT_VARIANCE:
        return np.zeros(out_shape)
    res = cv2.matchTemplate(img.astype(np.float32), tmpl.astype(np.float32), cv2.TM_CCOEFF_NORMED)
    res = res.astype(np.float64)
    # OpenCV leaves flat windows to a 0/1/sign rule and, in float32, near-flat
    # windows can come out as noise or NaN: the documented value there is 0.
    flat = _window_variance(img, (h, w)) <= FLAT_VARIANCE
    res[flat | ~np.isfinite(res)] = 0.0
    return np.clip(res, -1.0, 1.0)


def zncc(image: ArrayLike, template: ArrayLike) -> NDArray[np.float64]:
    """ZNCC (Eq. 12) of ``template`` at every valid placement in ``image``.

    Parameters
    ----------
    image : array_like
        2-D grey image (H, W), any integer dtype or float in [0, 1].
    template : array_like
        2-D grey template (h, w) with h <= H and w <= W.

    Returns
    -------
    ndarray of float64, shape (H - h + 1, W - w + 1)
        ``out[v, u]`` is the ZNCC of the template with its top-left pixel at
        column u, row v, in [-1, 1]. Flat windows (and a flat template) give 0.

    Raises
    ------
    InvalidImageError
        Arrays not 2-D, of different dimensionality, or template larger than the image.

    References
    ----------
    R.-J. Chang and Y.-C. Chien, Actuators 7(2):27, 2018, Eqs. 12-13 (OpenCV's
    ``TM_CCOEFF_NORMED`` is the same quantity).

    Examples
    --------
    >>> import numpy as np
    >>> from workbench.tracking import zncc
    >>> image = np.random.default_rng(0).random((20, 30))
    >>> scores = zncc(image, image[5:12, 10:19])
    >>> v, u = np.unravel_index(int(scores.argmax()), scores.shape)
    >>> scores.shape, (int(v), int(u)), round(float(scores.max()), 6)
    ((14, 22), (5, 10), 1.0)
    """
    img, tmpl = _check_pair(image, template)
    return _zncc_float(img, tmpl)


def zncc_direct(window: ArrayLike, template: ArrayLike) -> float:
    """Eq. 12 evaluated directly with numpy for one window of the template's size.

    Parameters
    ----------
    window, template : array_like
        2-D grey arrays of the same shape (any integer dtype or float in [0, 1]).

    Returns
    -------
    float
        The ZNCC in [-1, 1]; 0 when either array is flat.

    Raises
    ------
    InvalidImageError
        Arrays of different shapes.

    References
    ----------
    R.-J. Chang and Y.-C. Chien, Actuators 7(2):27, 2018, Eqs. 12-13 (Eq. 12 literally).

    Examples
    --------
    >>> import numpy as np
    >>> from workbench.tracking import zncc_direct
    >>> t = np.array([[0.1, 0.5], [0.9, 0.3]])
    >>> round(zncc_direct(t, t), 6), round(zncc_direct(1.0 - t, t), 6), zncc_direct(np.full((2, 2), 0.5), t)
    (1.0, -1.0, 0.0)
    """
    f = as_float_image(window, name="window")
    t = as_float_image(template, name="template")
    if f.shape != t.shape:
        raise InvalidImageError(f"window {f.shape} and template {t.shape} differ in shape; expected equal")
    fz = f - f.mean()
    tz = t - t.mean()
    if float(np.mean(fz * fz)) <= FLAT_VARIANCE or float(np.mean(tz * tz)) <= FLAT_VARIANCE:
        return 0.0
    return float(np.sum(fz * tz) / np.sqrt(np.sum(fz * fz) * np.sum(tz * tz)))


def _parabola_offset(fm: float, f0: float, fp: float) -> float:
    """Vertex of the parabola through (-1, fm), (0, f0), (1, fp), clipped to [-0.5, 0.5]."""
    denom = fm - 2.0 * f0 + fp
    if not denom < 0.0:  # not a strict maximum (or NaN): keep the integer peak
        return 0.0
    return float(np.clip(0.5 * (fm - fp) / denom, -0.5, 0.5))


def _argmax2(res: np.ndarray) -> tuple[int, int]:
    v, u = np.unravel_index(int(np.argmax(res)), res.shape)
    return int(u), int(v)


def _pyramid(img: np.ndarray, n: int) -> list[np.ndarray]:
    levels = [img]
    for _ in range(n - 1):
        levels.append(cv2.pyrDown(levels[-1]))
    return levels


def _search_window(
    image_shape: tuple[int, ...], template_shape: tuple[int, ...], search: tuple[float, float, float]
) -> tuple[tuple[int, int], tuple[int, int]]:
    """Rows and columns ``((v0, v1), (u0, u1))`` of the image that a search window needs.

    The allowed top-left placements are those whose template centre lies within the
    radius of (x, y) in each axis, clipped to keep the template inside the image.

    Raises
    ------
    ConfigError
        A negative radius.
    InvalidImageError
        No placement of the template inside the image.
    """
    sx, sy, radius = (float(v) for v in search)
    if not radius >= 0.0:
        raise ConfigError(f"search radius is {radius!r} px; expected >= 0")
    h, w = int(template_shape[0]), int(template_shape[1])
    cx_off, cy_off = (w - 1) / 2.0, (h - 1) / 2.0
    u_lo = max(0, int(np.ceil(sx - cx_off - radius)))
    u_hi = min(int(image_shape[1]) - w, int(np.floor(sx - cx_off + radius)))
    v_lo = max(0, int(np.ceil(sy - cy_off - radius)))
    v_hi = min(int(image_shape[0]) - h, int(np.floor(sy - cy_off + radius)))
    if u_lo > u_hi or v_lo > v_hi:
        raise InvalidImageError(
            f"search window at ({sx:.1f}, {sy:.1f}) +/- {radius:.1f} px holds no placement of the "
            f"{h}x{w} template inside the {image_shape[0]}x{image_shape[1]} image"
        )
    return (v_lo, v_hi + h), (u_lo, u_hi + w)


def match_template(
    image: ArrayLike,
    template: ArrayLike,
    *,
    levels: int = 2,
    search: tuple[float, float, float] | None = None,
    subpixel: bool = True,
) -> Match:
    """Locate ``template`` in ``image`` by ZNCC (Eqs. 12-13), coarse to fine.

    The image (or the search window) and the template are reduced ``levels - 1``
    times with ``cv2.pyrDown``. The full ZNCC map is computed at the coarsest
    level; at each finer level only the placements within
    ``REFINE_HALF_WIDTH`` of the doubled coarse peak are re-scored (the window
    moves uphill while the peak sits on its edge). The
    sub-pixel peak is the vertex of a 3-point parabola per axis through the
    full-resolution ZNCC values around the integer peak.

    Parameters
    ----------
    image : array_like
        2-D grey image, any integer dtype or float in [0, 1].
    template : array_like
        2-D grey template no larger than the image.
    levels : int
        Pyramid levels including full resolution (1 = exhaustive at full
        resolution). Levels at which the template would be smaller than
        ``MIN_COARSE_TEMPLATE_PX`` px, or the window smaller than the template,
        are dropped.
    search : (x, y, radius_px) or None
        Only placements whose template centre lies within ``radius_px`` of
        (x, y) in each axis (a square window) are considered; the window is
        clipped to the image, so near the border only placements with the
        template wholly inside the image count. Only the window's pixels are
        read and checked.
    subpixel : bool
        Refine the peak by parabola fits; else return the integer centre.

    Returns
    -------
    Match
        Template centre (x, y) in image px and its ZNCC score.

    Raises
    ------
    InvalidImageError
        Arrays not 2-D or of different dimensionality; template larger than
        the image; a search window with no placement of the template inside
        the image.
    ConfigError
        ``levels`` < 1 or a negative search radius.

    References
    ----------
    R.-J. Chang and Y.-C. Chien, Actuators 7(2):27, 2018, Eqs. 12-13 and Section 4.2
    (image pyramids for the correlation search).

    Examples
    --------
    >>> import numpy as np
    >>> from workbench.tracking import match_template
    >>> yy, xx = np.mgrid[0:64, 0:80]
    >>> image = np.exp(-((xx - 40.3) ** 2 + (yy - 21.6) ** 2) / 18.0)
    >>> template = np.exp(-((xx[:15, :15] - 7) ** 2 + (yy[:15, :15] - 7) ** 2) / 18.0)
    >>> m = match_template(image, template, levels=2)
    >>> round(m.x, 1), round(m.y, 1), round(m.score, 2)
    (40.3, 21.6, 0.99)
    >>> m = match_template(image, template, search=(40.0, 20.0, 6.0))
    >>> round(m.x, 1), round(m.y, 1)
    (40.3, 21.6)
    """
    if int(levels) != levels or levels < 1:
        raise ConfigError(f"levels is {levels!r}; expected an integer >= 1")
    ox = oy = 0
    if search is not None:
        # Only the window is read, converted and checked: a search costs the window, not the frame.
        raw = np.asarray(image)
        tmpl_shape = np.shape(template)
        fits = (
            len(tmpl_shape) == 2
            and raw.ndim == 2
            and tmpl_shape[0] <= raw.shape[0]
            and tmpl_shape[1] <= raw.shape[1]
        )
        if fits:  # else _check_pair says what is wrong with the pair
            window = _search_window(raw.shape, tmpl_shape, search)
            (v_lo, v_hi), (u_lo, u_hi) = window
            image = raw[v_lo:v_hi, u_lo:u_hi]
            ox, oy = u_lo, v_lo
    img, tmpl = _check_pair(image, template)
    h, w = tmpl.shape
    cx_off, cy_off = (w - 1) / 2.0, (h - 1) / 2.0

    # Drop pyramid levels that would make the template or the window too small.
    n = 1
    while n < levels:
        f = 2**n
        th, tw = -(-h // f), -(-w // f)
        ih, iw = -(-img.shape[0] // f), -(-img.shape[1] // f)
        if min(th, tw) < MIN_COARSE_TEMPLATE_PX or th > ih or tw > iw:
            break
        n += 1
    img_pyr = _pyramid(img, n)
    tmpl_pyr = _pyramid(tmpl, n)

    top = n - 1
    u, v = _argmax2(_zncc_float(img_pyr[top], tmpl_pyr[top]))
    for lev in range(top - 1, -1, -1):
        u, v = _climb(img_pyr[lev], tmpl_pyr[lev], 2 * u, 2 * v)

    # Full-resolution 3x3 neighbourhood of the peak for the score and the parabolas.
    full, tp = img_pyr[0], tmpl_pyr[0]
    u0, v0 = max(u - 1, 0), max(v - 1, 0)
    u1, v1 = min(u + 1, full.shape[1] - w), min(v + 1, full.shape[0] - h)
    res = _zncc_float(full[v0 : v1 + h, u0 : u1 + w], tp)
    ru, rv = u - u0, v - v0
    score = float(res[rv, ru])
    fx = fy = 0.0
    if subpixel:
        if 0 < ru < res.shape[1] - 1:
            fx = _parabola_offset(res[rv, ru - 1], res[rv, ru], res[rv, ru + 1])
        if 0 < rv < res.shape[0] - 1:
            fy = _parabola_offset(res[rv - 1, ru], res[rv, ru], res[rv + 1, ru])
    return Match(x=ox + u + fx + cx_off, y=oy + v + fy + cy_off, score=score)


def _climb(im: np.ndarray, tp: np.ndarray, u: int, v: int, max_steps: int = 8) -> tuple[int, int]:
    """Best placement near (u, v): re-score a small window, and move it while the peak sits on its edge."""
    max_u, max_v = im.shape[1] - tp.shape[1], im.shape[0] - tp.shape[0]
    u, v = min(max(u, 0), max_u), min(max(v, 0), max_v)
    for _ in range(max_steps):
        u0, u1 = max(u - REFINE_HALF_WIDTH, 0), min(u + REFINE_HALF_WIDTH, max_u)
        v0, v1 = max(v - REFINE_HALF_WIDTH, 0), min(v + REFINE_HALF_WIDTH, max_v)
        res = _zncc_float(im[v0 : v1 + tp.shape[0], u0 : u1 + tp.shape[1]], tp)
        du, dv = _argmax2(res)
        nu, nv = u0 + du, v0 + dv
        on_edge = (du == 0 and u0 > 0) or (du == res.shape[1] - 1 and u1 < max_u)
        on_edge |= (dv == 0 and v0 > 0) or (dv == res.shape[0] - 1 and v1 < max_v)
        u, v = nu, nv
        if not on_edge:
            break
    return u, v
