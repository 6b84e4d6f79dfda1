"""Large bright-field beads: a robust least-squares circle fit of their outer edge, and the bead check.

A bright-field bead of 15-60 px radius is a dark rim about a brighter centre. Its outer
edge (where the field turns brighter going outwards) is a circle; whatever touches the
bead (a cell, debris, a second bead out of focus) adds edges that are not on it. Each
candidate circle (a Hough circle) is refined by a robust geometric fit of the edge points
near it:

* the edge points are Canny's, each moved to the sub-pixel maximum of the gradient
  magnitude along its gradient (a parabola through three samples), all at once;
* only the points whose gradient points outwards from the candidate's centre (within 60
  degrees: the bead's outer edge, not its inner one nor a neighbour's) and that lie within a
  band about the circle are fitted;
* the fit minimises Tukey's biweight of the geometric distance ``|p - c| - R`` by
  Gauss-Newton steps (iteratively reweighted least squares), the band narrowing as the fit
  settles, so the points of a touching body get no weight.

A fitted circle is a bead when its inlier edge points cover most of its circumference
(:data:`MIN_COVERAGE` of 36 sectors: a body pressed on a bead hides a quarter of it, an
irregular body's outline is not a circle), its radius lies in the detector's range and its
edge is sharp (its median gradient at least :data:`MIN_SHARPNESS` of the sharpest bead's in
the frame: a bead out of focus has a blurred, faint edge). Candidates that converge on the
same circle count once.

References
----------
J. Canny, IEEE Trans. Pattern Anal. Mach. Intell. 8:679, 1986; P. J. Huber, Robust
Statistics, Wiley 1981 (M-estimation, iteratively reweighted least squares); S. J. Ahn, W.
Rauh and H.-J. Warnecke, Pattern Recognit. 34:2283, 2001 (geometric fitting of circles).
"""

from __future__ import annotations

import cv2
import numpy as np
from scipy.spatial import cKDTree

__all__ = [
    "MIN_COVERAGE",
    "MIN_SHARPNESS",
    "MIN_SYMMETRY",
    "EdgePoints",
    "edge_points",
    "fit_circles",
    "ransac_circle",
    "symmetry",
    "trackpy_ring",
]

#: Least fraction of the 36 sectors of a fitted circle that hold an inlier edge point for it to be a bead.
MIN_COVERAGE = 0.6
#: Least median gradient of a bead's edge, as a fraction of the sharpest bead's in the frame.
MIN_SHARPNESS = 0.4
#: Least fraction of a bead's variance over its disc explained by its mean radial profile.
MIN_SYMMETRY = 0.7
_SECTORS = 36
_INLIER_PX = 1.5  # an edge point within this distance (px) of the fitted circle is on it
_TUKEY_PX = 1.0  # Tukey's constant at the end of the fit (px)
_COS_OUTWARDS = 0.5  # gradient within 60 degrees of the outward radius


class EdgePoints:
    """The sub-pixel Canny edge points of a frame: positions (px), unit gradients and gradient magnitudes.

    Parameters
    ----------
    xy : ndarray, shape (N, 2)
        Positions (x, y) in px, at the sub-pixel maximum of the gradient along it.
    normal : ndarray, shape (N, 2)
        Unit gradient (towards brighter).
    magnitude : ndarray, shape (N,)
        Gradient magnitude (Sobel, 8-bit levels per px).
    """

    def __init__(self, xy: np.ndarray, normal: np.ndarray, magnitude: np.ndarray) -> None:
        self.xy, self.normal, self.magnitude = xy, normal, magnitude


def edge_points(g8: np.ndarray, canny_high: float) -> EdgePoints:
    """Return the Canny edge points of a smoothed 8-bit frame, moved along the gradient to sub-pixel.

    Parameters
    ----------
    g8 : ndarray of uint8, shape (H, W)
        The smoothed frame (:func:`~workbench.tracking.pixels.smoothed_uint8`).
    canny_high : float
        Upper Canny threshold (lower = half).

    Returns
    -------
    EdgePoints
        Every edge pixel, moved by at most half a pixel along its gradient to the vertex of the
        parabola through the gradient magnitude at -1, 0 and +1 px.
    """
    edges = cv2.Canny(g8, canny_high / 2.0, canny_high)
    rows, cols = np.nonzero(edges)
    if rows.size == 0:  # a flat frame: no edge
        return EdgePoints(np.zeros((0, 2)), np.zeros((0, 2)), np.zeros(0))
    g = g8.astype(np.float32)
    gx = cv2.Sobel(g, cv2.CV_32F, 1, 0, ksize=3)
    gy = cv2.Sobel(g, cv2.CV_32F, 0, 1, ksize=3)
    mag = cv2.magnitude(gx, gy)
    m0 = mag[rows, cols].astype(np.float64)
    safe = np.where(m0 > 0, m0, 1.0)
    nx, ny = gx[rows, cols] / safe, gy[rows, cols] / safe
    x, y = cols.astype(np.float64), rows.astype(np.float64)
    # the magnitude one pixel either side along the gradient, bilinear (one remap for both)
    map_x = np.concatenate([x - nx, x + nx]).astype(np.float32)
    map_y = np.concatenate([y - ny, y + ny]).astype(np.float32)
    side = _remap_points(mag, map_x, map_y)
    before, after = side[: x.size].astype(np.float64), side[x.size :].astype(np.float64)
    curv = before - 2.0 * m0 + after
    shift = np.where(curv < 0, 0.5 * (before - after) / np.where(curv < 0, curv, -1.0), 0.0)
    shift = np.clip(shift, -0.5, 0.5)
    xy = np.column_stack([x + shift * nx, y + shift * ny])
    return EdgePoints(xy, np.column_stack([nx, ny]), m0)


#: OpenCV's ``remap`` takes maps of fewer rows and columns than this (``SHRT_MAX``).
_REMAP_MAX = 32767


def _remap_points(image: np.ndarray, map_x: np.ndarray, map_y: np.ndarray) -> np.ndarray:
    """Return ``image`` bilinearly at the points (``map_x``, ``map_y``) (px), edges replicated.

    ``cv2.remap`` of the points as a column; more points than a map's side may hold (a large
    frame's edges) go as several columns of fewer than :data:`_REMAP_MAX`, each point
    interpolated as in one column.
    """
    step = _REMAP_MAX - 1
    parts = [
        cv2.remap(
            image,
            map_x[k : k + step, None],
            map_y[k : k + step, None],
            cv2.INTER_LINEAR,
            borderMode=cv2.BORDER_REPLICATE,
        )[:, 0]
        for k in range(0, map_x.size, step)
    ]
    return parts[0] if len(parts) == 1 else np.concatenate(parts)


def _sectors(dx: np.ndarray, dy: np.ndarray) -> float:
    """Return the fraction of the 36 sectors about a centre that hold a point at offset (dx, dy)."""
    sector = ((np.arctan2(dy, dx) + np.pi) * (_SECTORS / (2.0 * np.pi))).astype(np.intp) % _SECTORS
    return np.unique(sector).size / _SECTORS


def _coverage(edges: EdgePoints, cx: float, cy: float, r: float, cell: np.ndarray, band: float) -> float:
    """Return the sectors' fraction holding an outward edge point within ``band`` px of a circle."""
    pts, normal = edges.xy[cell], edges.normal[cell]
    dx, dy = pts[:, 0] - cx, pts[:, 1] - cy
    rho = np.hypot(dx, dy)
    safe = np.where(rho > 0, rho, 1.0)
    on = (np.abs(rho - r) < band) & ((normal[:, 0] * dx + normal[:, 1] * dy) / safe > _COS_OUTWARDS)
    return _sectors(dx[on], dy[on]) if on.any() else 0.0


def _fit_one(
    edges: EdgePoints, tree: cKDTree, cx: float, cy: float, r0: float, cell: np.ndarray
) -> tuple[float, float, float, int, float, float]:
    """Fit one candidate robustly: centre, radius, inliers, coverage and median gradient of the inliers."""
    pts, normal = edges.xy[cell], edges.normal[cell]
    a, b, r = cx, cy, r0
    band = max(3.0, 0.35 * r0)
    for _ in range(16):
        dx, dy = pts[:, 0] - a, pts[:, 1] - b
        rho = np.hypot(dx, dy)
        safe = np.where(rho > 0, rho, 1.0)
        ux, uy = dx / safe, dy / safe
        e = rho - r
        use = (np.abs(e) < band) & (normal[:, 0] * ux + normal[:, 1] * uy > _COS_OUTWARDS)
        if use.sum() < 8:
            return a, b, r, 0, 0.0, 0.0
        scale = max(_TUKEY_PX, band)
        w = np.where(use, (1.0 - (e / scale) ** 2) ** 2, 0.0)
        w[np.abs(e) >= scale] = 0.0
        # Gauss-Newton on the weighted geometric distances: Jacobian rows (-ux, -uy, -1)
        wx, wy = w * ux, w * uy
        normal_eq = np.array(
            [
                [np.dot(wx, ux), np.dot(wx, uy), wx.sum()],
                [np.dot(wx, uy), np.dot(wy, uy), wy.sum()],
                [wx.sum(), wy.sum(), w.sum()],
            ]
        )
        det = np.linalg.det(normal_eq)
        if not det > 1e-9 * max(float(np.trace(normal_eq)), 1e-12) ** 3:
            return a, b, r, 0, 0.0, 0.0
        step = np.linalg.solve(normal_eq, np.array([np.dot(wx, e), np.dot(wy, e), np.dot(w, e)]))
        a, b, r = a + step[0], b + step[1], r + step[2]
        band = max(_TUKEY_PX, 0.6 * band)
        if np.abs(step).max() < 1e-3 and band <= _TUKEY_PX:
            break
    # the inliers of the fitted circle, among all the edge points near it (the candidate's reach
    # may have cut it when the candidate was smaller)
    near = np.asarray(tree.query_ball_point((a, b), abs(r) + _INLIER_PX + 1.0), dtype=np.intp)
    pts, normal = edges.xy[near], edges.normal[near]
    dx, dy = pts[:, 0] - a, pts[:, 1] - b
    rho = np.hypot(dx, dy)
    safe = np.where(rho > 0, rho, 1.0)
    on = (np.abs(rho - r) < _INLIER_PX) & ((normal[:, 0] * dx + normal[:, 1] * dy) / safe > _COS_OUTWARDS)
    if not on.any():
        return a, b, r, 0, 0.0, 0.0
    return a, b, r, int(on.sum()), _sectors(dx[on], dy[on]), float(np.median(edges.magnitude[near][on]))


def symmetry(image: np.ndarray, xy: np.ndarray, radius_px: np.ndarray) -> np.ndarray:
    """Fraction of each disc's variance carried by its mean radial profile (1: rotationally symmetric).

    The frame is sampled (bilinear) on 14 radii from 0.1 r to r + 1.5 px and 48 angles about
    each centre; the result is ``var(profile) / (var(profile) + mean angular variance)``.

    Parameters
    ----------
    image : ndarray, shape (H, W)
        The frame (any real dtype).
    xy : ndarray, shape (n, 2)
        Centres (px).
    radius_px : ndarray, shape (n,)
        Radii (px).

    Returns
    -------
    ndarray, shape (n,)
        In [0, 1]; 0 for a flat disc.
    """
    xy = np.asarray(xy, dtype=np.float64).reshape(-1, 2)
    r = np.asarray(radius_px, dtype=np.float64).reshape(-1)
    if r.size == 0:
        return np.zeros(0)
    frac = np.linspace(0.0, 1.0, 14)
    rad = 0.1 * r[:, None] + frac[None, :] * (0.9 * r[:, None] + 1.5)  # (n, 14)
    theta = np.linspace(0.0, 2.0 * np.pi, 48, endpoint=False)
    map_x = (xy[:, 0, None, None] + rad[:, :, None] * np.cos(theta)).reshape(-1, 48).astype(np.float32)
    map_y = (xy[:, 1, None, None] + rad[:, :, None] * np.sin(theta)).reshape(-1, 48).astype(np.float32)
    values = cv2.remap(
        np.asarray(image, np.float32), map_x, map_y, cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE
    )
    values = values.reshape(r.size, 14, 48).astype(np.float64)
    radial = values.mean(axis=2).var(axis=1)
    angular = values.var(axis=2).mean(axis=1)
    total = radial + angular
    return np.where(total > 0, radial / np.where(total > 0, total, 1.0), 0.0)


def fit_circles(
    edges: EdgePoints, guesses: np.ndarray, radius_px: tuple[float, float], image: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Fit each candidate circle to the outer-edge points near it; keep the ones that are beads.

    Parameters
    ----------
    edges : EdgePoints
        The frame's edge points (:func:`edge_points`).
    guesses : ndarray, shape (n, 3)
        Candidate circles (x, y, r) in px (Hough circles).
    radius_px : (float, float)
        The detector's radius range (px); a fitted radius more than 15% outside it is no bead.
    image : ndarray, shape (H, W)
        The frame the edges are of, for the symmetry of each circle's inside (:func:`symmetry`).

    Returns
    -------
    (ndarray, ndarray)
        Centres (m, 2) and radii (m,) in px of the beads, most edge points first.

    Examples
    --------
    >>> import numpy as np
    >>> from workbench.tracking.circle_fit import edge_points, fit_circles
    >>> yy, xx = np.mgrid[0:96, 0:96]
    >>> rho = np.hypot(xx - 47.3, yy - 48.6)
    >>> g8 = np.where(rho < 20.0, 60, 180).astype(np.uint8)  # a dark disc, its edge at 20 px
    >>> g8[rho < 12.0] = 200  # a bright centre, as a bright-field bead
    >>> guess = np.array([[46.0, 49.0, 18.0]])
    >>> xy, r = fit_circles(edge_points(g8, 60.0), guess, (15.0, 25.0), g8)
    >>> np.round(xy, 1).tolist(), bool(abs(r[0] - 20.0) < 1.0)
    ([[47.3, 48.6]], True)
    """
    guesses = np.asarray(guesses, dtype=np.float64).reshape(-1, 3)
    if guesses.shape[0] == 0 or edges.xy.shape[0] == 0:
        return np.zeros((0, 2)), np.zeros(0)
    lo, hi = radius_px
    # the edge points within reach of each candidate, found at once
    tree = cKDTree(edges.xy)
    cells = tree.query_ball_point(guesses[:, :2], 1.5 * guesses[:, 2] + 4.0)
    fits: list[tuple[int, float, float, float, float]] = []
    tried: list[tuple[float, float, float]] = []  # the circles fitted, beads or not
    for (cx, cy, r0), cell in zip(guesses, cells, strict=True):
        # a candidate about the centre of a circle already fitted would find it again (a smaller
        # one is its inner edge); one whose own circle has outward edges on less than half its
        # sectors cannot reach MIN_COVERAGE
        if any(np.hypot(cx - t[0], cy - t[1]) < 0.3 * t[2] for t in tried):
            continue
        idx = np.asarray(cell, dtype=np.intp)
        if _coverage(edges, cx, cy, r0, idx, 0.25 * r0 + 2.0) < 0.5:
            continue
        a, b, r, n_on, coverage, sharp = _fit_one(edges, tree, cx, cy, r0, idx)
        if n_on:  # a circle was fitted: a candidate that would end on it is not fitted again
            tried.append((a, b, r))
        if n_on and coverage >= MIN_COVERAGE and 0.85 * lo <= r <= 1.15 * hi:
            fits.append((n_on, a, b, r, sharp))
    if not fits:
        return np.zeros((0, 2)), np.zeros(0)
    fits.sort(key=lambda f: -f[0])
    kept: list[tuple[int, float, float, float, float]] = []
    for f in fits:  # candidates that found the same circle count once (the one with most points)
        if all(np.hypot(f[1] - k[1], f[2] - k[2]) > 0.5 * min(f[3], k[3]) for k in kept):
            kept.append(f)
    arr = np.array([k[1:] for k in kept], dtype=np.float64)
    arr = arr[symmetry(image, arr[:, :2], arr[:, 2]) >= MIN_SYMMETRY]
    if arr.shape[0] == 0:
        return np.zeros((0, 2)), np.zeros(0)
    arr = arr[arr[:, 3] >= MIN_SHARPNESS * arr[:, 3].max()]
    return arr[:, :2], arr[:, 2]


def ransac_circle(
    image: np.ndarray, xy: tuple[float, float], radius_px: float, *, seed: int = 0
) -> tuple[float, float, float]:
    """Locate a bead as a peer does: scikit-image's ``CircleModel`` by ``ransac`` on Canny edges about it.

    The frame is cropped to a window of twice the radius about ``xy`` (the region of
    interest a user draws); scikit-image's Canny (sigma 2 px) gives the edge pixels, and
    ``measure.ransac`` (3 points a sample, inliers within 1 px, at most 1000 trials, stopping
    at 99.9% confidence of an outlier-free sample; seeded) fits
    a circle to them, refined by least squares on its inliers.

    Parameters
    ----------
    image : ndarray, shape (H, W)
        The frame.
    xy : (float, float)
        The bead's approximate centre (px).
    radius_px : float
        Its approximate radius (px).
    seed : int
        Seed of ransac's samples.

    Returns
    -------
    (float, float, float)
        Centre x, y and radius (px); NaN when no circle is found.
    """
    import warnings

    from skimage import feature, measure

    half = int(np.ceil(2.0 * radius_px))
    xc, yc = round(xy[0]), round(xy[1])
    x0, y0 = max(xc - half, 0), max(yc - half, 0)
    frame = np.asarray(image)
    levels = float(np.iinfo(frame.dtype).max) if np.issubdtype(frame.dtype, np.integer) else 1.0
    window = frame[y0 : yc + half + 1, x0 : xc + half + 1]
    sub = window.astype(np.float64) / levels  # in [0, 1], where Canny's default thresholds are set
    rows, cols = np.nonzero(feature.canny(sub, sigma=2.0))
    if rows.size < 3:
        return float("nan"), float("nan"), float("nan")
    pts = np.column_stack([cols, rows]).astype(np.float64)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # scikit-image's deprecation notes of its model API
        model, _ = measure.ransac(
            pts,
            measure.CircleModel,
            min_samples=3,
            residual_threshold=1.0,
            max_trials=1000,
            stop_probability=0.999,
            rng=seed,
        )
        if model is None:
            return float("nan"), float("nan"), float("nan")
        cx, cy, r = (float(v) for v in model.params)
    return cx + x0, cy + y0, r


def trackpy_ring(image: np.ndarray, xy: tuple[float, float], radius_px: float) -> tuple[float, float, float]:
    """Locate a bright-field ring as trackpy does: its ``locate_brightfield_ring`` started at ``xy``.

    Parameters
    ----------
    image : ndarray, shape (H, W)
        The frame.
    xy : (float, float)
        The bead's approximate centre (px), trackpy's ``previous_coords``.
    radius_px : float
        Its approximate radius (px): the diameter given is ``2 int(r) + 1`` (odd, as trackpy asks).

    Returns
    -------
    (float, float, float)
        Centre x, y and the radius of trackpy's ring fit (px); NaN when trackpy finds none.
    """
    import warnings

    import pandas as pd
    import trackpy

    prev = pd.DataFrame({"x": [xy[0]], "y": [xy[1]], "r": [radius_px], "frame": [0], "particle": [0]})
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        found = trackpy.locate_brightfield_ring(
            np.asarray(image), 2 * int(radius_px) + 1, previous_coords=prev, processes=1
        )
    if len(found) == 0:
        return float("nan"), float("nan"), float("nan")
    return float(found["x"].iloc[0]), float(found["y"].iloc[0]), float(found["r"].iloc[0])
