"""Polar Coordinate System Similarity (PCSS; Ruan & Zhao 2005; the paper's Eqs. 10-11).

For particle i of frame k with neighbours i_m (m = 1..M) and a candidate j of
frame k + 1 with neighbours j_n (n = 1..N), each neighbour in polar
coordinates (r, theta) about its particle,

    S_ij = sum_m sum_n H(eps_r - |r_im - r_jn|, eps_theta - |theta_im - theta_jn|)     (Eq. 10)

with H = 1 when both arguments are positive (Eq. 11). The paper's threshold rho
is a fraction, so S is normalised (the paper does not say how; a choice made here): by default
``S / M`` counting each neighbour m at most once (so S / M lies in [0, 1]);
``"2s_mn"`` gives ``2 S / (M + N)`` with the same once-per-m count. Angle
differences are wrapped to (-pi, pi]. PCSS ignores a uniform translation: the
patterns are relative positions, which is why it suits a drifting platform.

Neighbour patterns: all particles within ``radius_px`` (the paper's R) or,
after Shindler, Moroni & Cenedese 2010, the ``k`` nearest.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import cast

import numpy as np
from numpy.typing import ArrayLike
from scipy.spatial import cKDTree

from workbench.errors import ConfigError

__all__ = [
    "NORMALISATIONS",
    "FramePatterns",
    "PatternSpec",
    "frame_patterns",
    "neighbour_patterns",
    "similarity",
    "similarity_above",
]

NORMALISATIONS = ("s_over_m", "2s_mn")
NEIGHBOURS = ("radius", "knn")

#: A frame's neighbour patterns ``(r, theta, valid)``, as :func:`neighbour_patterns` returns them.
_Pattern = tuple[np.ndarray, np.ndarray, np.ndarray]


@dataclass(frozen=True)
class PatternSpec:
    """How neighbour patterns are built and compared (px, deg).

    Parameters
    ----------
    neighbours : str
        ``"radius"`` (within ``radius_px``, the paper) or ``"knn"`` (the ``k`` nearest).
    radius_px : float
        Interrogation radius R (px).
    k : int
        Neighbours per pattern for ``"knn"``.
    eps_r_px, eps_theta_deg : float
        Thresholds of Eq. 10 (the paper: 5 px, 5 deg).
    normalisation : str
        ``"s_over_m"`` (S / M) or ``"2s_mn"`` (2 S / (M + N)).

    Raises
    ------
    ConfigError
        An unknown pattern or normalisation, or a non-positive size.

    References
    ----------
    R.-J. Chang and Y.-C. Chien, Actuators 7(2):27, 2018, Eqs. 10-11 and Section
    4.2 (eps_r = 5 px, eps_theta = 5 deg); Y. Ruan and Y. Zhao, Acta Mech. Sin.
    21:430, 2005; L. Shindler, M. Moroni, A. Cenedese, Meas. Sci. Technol.
    21:115401, 2010 (k nearest neighbours).

    Examples
    --------
    >>> import numpy as np
    >>> from workbench.tracking import PatternSpec
    >>> from workbench.tracking.pcss import neighbour_patterns
    >>> r, theta, valid = neighbour_patterns(np.array([[0.0, 0.0], [3.0, 4.0]]), PatternSpec(radius_px=10.0))
    >>> r.tolist(), valid.tolist()
    ([[5.0], [5.0]], [[True], [True]])
    """

    neighbours: str = "radius"
    radius_px: float = 150.0
    k: int = 8
    eps_r_px: float = 5.0
    eps_theta_deg: float = 5.0
    normalisation: str = "s_over_m"

    def __post_init__(self) -> None:
        """Refuse an unknown neighbour pattern or normalisation, a size that is not positive, or k < 1."""
        if self.neighbours not in NEIGHBOURS:
            raise ConfigError(f"unknown neighbour pattern {self.neighbours!r}; expected one of {NEIGHBOURS}")
        if self.normalisation not in NORMALISATIONS:
            raise ConfigError(
                f"unknown PCSS normalisation {self.normalisation!r}; expected one of {NORMALISATIONS}"
            )
        if self.radius_px <= 0 or self.eps_r_px <= 0 or self.eps_theta_deg <= 0 or self.k < 1:
            raise ConfigError("PCSS radius_px, eps_r_px, eps_theta_deg must be positive and k >= 1")


def neighbour_patterns(points: np.ndarray, spec: PatternSpec) -> _Pattern:
    """Polar patterns of every point's neighbours, padded to one width.

    Parameters
    ----------
    points : ndarray, shape (n, 2)
        (x, y) in px.

    Returns
    -------
    (r, theta, valid) : ndarrays of shape (n, K)
        Polar radius (px) and angle (rad, atan2 of dy, dx) of each neighbour
        about its pole; ``valid`` marks real entries (first in each row).
    """
    return frame_patterns(points, spec).pattern


@dataclass(frozen=True)
class FramePatterns:
    """A frame's neighbour patterns and the neighbour pairs they were built from.

    Attributes
    ----------
    points : ndarray, shape (n, 2)
        The poles (x, y) in px.
    pattern : (r, theta, valid)
        As :func:`neighbour_patterns` returns them.
    pairs : (pole, other, r, theta) or None
        Every ordered pair of neighbours within ``radius_px``, sorted by pole then
        neighbour index, with its polar coordinates (px, rad); None for ``"knn"``.
    """

    points: np.ndarray
    pattern: _Pattern
    pairs: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray] | None


def frame_patterns(
    points: ArrayLike, spec: PatternSpec, previous: FramePatterns | None = None
) -> FramePatterns:
    """:func:`neighbour_patterns` of ``points``, re-using ``previous`` when they are its points reordered.

    A linker compares the tracks' positions of frame k with the detections of frame
    k + 1, and on the next frame pair the tracks' positions are mostly those same
    detections in another order. When ``points`` hold exactly the values of
    ``previous.points`` (bit for bit, in any order), the pairs within ``radius_px``
    and their polar coordinates are the same numbers: they are renumbered and
    re-sorted instead of searched and computed again. The result is identical to
    :func:`neighbour_patterns` either way.

    Parameters
    ----------
    points : array_like, shape (n, 2)
        (x, y) in px.
    spec : PatternSpec
    previous : FramePatterns, optional
        The patterns of another frame (or of the same points in another order).

    Returns
    -------
    FramePatterns

    Examples
    --------
    >>> import numpy as np
    >>> from workbench.tracking.pcss import PatternSpec, frame_patterns
    >>> pts = np.array([[0.0, 0.0], [3.0, 4.0], [20.0, 0.0]])
    >>> spec = PatternSpec(radius_px=10.0)
    >>> first = frame_patterns(pts, spec)
    >>> again = frame_patterns(pts[::-1], spec, previous=first)
    >>> again.pattern[0].tolist() == frame_patterns(pts[::-1], spec).pattern[0].tolist()
    True
    """
    pts = np.ascontiguousarray(np.asarray(points, dtype=np.float64).reshape(-1, 2))
    n = pts.shape[0]
    if n < 2:
        return FramePatterns(pts, (np.zeros((n, 0)), np.zeros((n, 0)), np.zeros((n, 0), bool)), None)
    if spec.neighbours == "knn":
        tree = cKDTree(pts)
        x, y = pts[:, 0].copy(), pts[:, 1].copy()  # contiguous: gathers and ufuncs on 1-D runs
        k = min(spec.k + 1, n)
        dist, idx = cast("tuple[np.ndarray, np.ndarray]", tree.query(pts, k=k))
        valid = np.isfinite(dist[:, 1:])
        dx, dy = x[idx[:, 1:]] - x[:, None], y[idx[:, 1:]] - y[:, None]
        pattern = (np.where(valid, np.hypot(dx, dy), 0.0), np.where(valid, np.arctan2(dy, dx), 0.0), valid)
        return FramePatterns(pts, pattern, None)
    renumber = _renumbering(previous, pts)
    if renumber is not None and previous is not None and previous.pairs is not None:
        pole_old, other_old, r_old, theta_old = previous.pairs
        key = renumber[pole_old] * n + renumber[other_old]
        order = np.argsort(key)  # keys are distinct: any sort gives this order
        pole, other = np.divmod(key[order], n)
        pairs = (pole, other, r_old[order], theta_old[order])
    else:
        pairs = _pairs_within(pts, spec.radius_px)
    return FramePatterns(pts, _padded(n, pairs[0], pairs[2], pairs[3]), pairs)


def _renumbering(previous: FramePatterns | None, pts: np.ndarray) -> np.ndarray | None:
    """Return the index in ``pts`` of each of ``previous.points`` when both hold the same values, else None.

    The same values bit for bit, in any order.
    """
    if previous is None or previous.pairs is None or previous.points.shape != pts.shape:
        return None
    old = previous.points
    order_new = np.lexsort((pts[:, 1], pts[:, 0]))
    order_old = np.lexsort((old[:, 1], old[:, 0]))
    # Compared as bits: -0.0 and 0.0 (or two NaNs) are not the same numbers for the polar angles.
    if not np.array_equal(pts[order_new].view(np.int64), old[order_old].view(np.int64)):
        return None
    renumber = np.empty(pts.shape[0], dtype=np.int64)
    renumber[order_old] = order_new
    return renumber


def _pairs_within(pts: np.ndarray, radius_px: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Every ordered pair of points within ``radius_px``, sorted by pole then neighbour, with (r, theta)."""
    n = pts.shape[0]
    tree = cKDTree(pts)
    x, y = pts[:, 0].copy(), pts[:, 1].copy()  # contiguous: gathers and ufuncs on 1-D runs
    # All pairs within R at once, both ways round, grouped by pole (then neighbour index).
    found = tree.query_pairs(radius_px, output_type="ndarray")
    key = np.sort(np.concatenate([found[:, 0] * n + found[:, 1], found[:, 1] * n + found[:, 0]]))
    pole, other = np.divmod(key, n)
    dx, dy = x[other] - x[pole], y[other] - y[pole]
    return pole, other, np.hypot(dx, dy), np.arctan2(dy, dx)


def _padded(n: int, pole: np.ndarray, r_pair: np.ndarray, theta_pair: np.ndarray) -> _Pattern:
    """Return the pairs' polar coordinates scattered into rows of one width per pole (ragged rows padded)."""
    count = np.bincount(pole, minlength=n)
    width = int(count.max())
    at = pole * width + np.arange(pole.size) - np.repeat(np.cumsum(count) - count, count)  # flat (row, slot)
    r, theta, valid = np.zeros(n * width), np.zeros(n * width), np.zeros(n * width, bool)
    r[at], theta[at], valid[at] = r_pair, theta_pair, True
    return r.reshape(n, width), theta.reshape(n, width), valid.reshape(n, width)


def similarity(
    pattern_a: _Pattern,
    pattern_b: _Pattern,
    pairs_i: np.ndarray,
    pairs_j: np.ndarray,
    spec: PatternSpec,
    *,
    return_residual: bool = False,
) -> tuple[np.ndarray, ...]:
    """Normalised similarity of candidate pairs (i of frame k, j of frame k + 1), vectorised.

    Only neighbour pairs (m, n) with ``|theta_im - theta_jn| < eps_theta`` can
    count, so rather than comparing all M x N of them, each neighbour m of i
    reads the few neighbours of j in its angle band (buckets of angle, built once
    per frame pair) and the full test runs on those: the same S, M and residual
    as the full comparison, in time proportional to the (pair, m) count.

    Parameters
    ----------
    pattern_a, pattern_b : (r, theta, valid)
        Patterns of frame k and k + 1 from :func:`neighbour_patterns`.
    pairs_i, pairs_j : ndarray of int, shape (C,)
        Candidate pairs.

    Returns
    -------
    (score, m_count) : ndarrays of shape (C,)
        Normalised S (0 where i has no neighbour) and M, the number of i's neighbours;
        with ``return_residual`` also the mean deviation of the matched neighbours,
        ``|dr| / eps_r + |dtheta| / eps_theta`` of the closest n (for breaking ties).
    """
    pairs_i, pairs_j, m_count, n_count, buckets = _compared(pattern_a, pattern_b, pairs_i, pairs_j, spec)
    if buckets is None:
        zeros = np.zeros(pairs_i.size)
        return (zeros, m_count, zeros.copy()) if return_residual else (zeros, m_count)
    dev = _closest(pattern_a, buckets, pairs_i, pairs_j, spec, (0, pattern_a[0].shape[1]))
    score, s_once = _score(dev, m_count, n_count, spec)
    if not return_residual:
        return score, m_count
    return score, m_count, _residual(dev, s_once)


def _compared(
    pattern_a: _Pattern, pattern_b: _Pattern, pairs_i: ArrayLike, pairs_j: ArrayLike, spec: PatternSpec
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, _AngleBuckets | None]:
    """Return what both similarities start from: the pairs as int64 indices, M and N, and the angle buckets.

    M and N are how many neighbours each i and each j has; the buckets of ``pattern_b``
    are None when there is nothing to compare (no pair, or a frame without neighbours).
    """
    va, vb = pattern_a[2], pattern_b[2]
    pairs_i = np.asarray(pairs_i, dtype=np.int64)
    pairs_j = np.asarray(pairs_j, dtype=np.int64)
    c = pairs_i.size
    # M and N per row once, then read per pair
    m_count = va.sum(axis=1)[pairs_i] if va.shape[1] else np.zeros(c, dtype=np.int64)
    n_count = vb.sum(axis=1)[pairs_j] if vb.shape[1] else np.zeros(c, dtype=np.int64)
    if c == 0 or va.shape[1] == 0 or vb.shape[1] == 0:
        return pairs_i, pairs_j, m_count, n_count, None
    rb, tb, _ = pattern_b
    return pairs_i, pairs_j, m_count, n_count, _AngleBuckets(tb, rb, vb, np.deg2rad(spec.eps_theta_deg))


def similarity_above(
    pattern_a: _Pattern,
    pattern_b: _Pattern,
    pairs_i: np.ndarray,
    pairs_j: np.ndarray,
    spec: PatternSpec,
    rho: float,
    *,
    chunk: int = 12,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """:func:`similarity` (with the residual) of the pairs whose score can exceed ``rho``; 0 for the rest.

    A linker only keeps pairs scoring above rho. The neighbours of each i are
    compared ``chunk`` at a time: a pair with u of them unmatched so far has
    S <= M - u, and once that bound cannot score above rho the pair is dropped.
    Most candidates are wrong and soon drop out, so the whole comparison runs on
    few pairs. Exact: a pair scoring above rho gets the score and residual
    :func:`similarity` gives it; every other pair gets 0 (whatever its score).

    Returns
    -------
    (score, m_count, residual) : ndarrays of shape (C,)
    """
    pairs_i, pairs_j, m_count, n_count, buckets = _compared(pattern_a, pattern_b, pairs_i, pairs_j, spec)
    c = pairs_i.size
    score, residual = np.zeros(c), np.zeros(c)
    if buckets is None:
        return score, m_count, residual
    va = pattern_a[2]
    alive = np.arange(c)  # pairs that may still score above rho
    unmatched = np.zeros(c, dtype=np.int64)
    parts: list[np.ndarray] = []  # deviations of the alive pairs, chunk by chunk
    width = va.shape[1]
    for lo in range(0, width, max(int(chunk), 1)):
        hi = min(lo + max(int(chunk), 1), width)
        dev = _closest(pattern_a, buckets, pairs_i[alive], pairs_j[alive], spec, (lo, hi))
        unmatched[alive] += (va[pairs_i[alive], lo:hi] & ~np.isfinite(dev)).sum(axis=1)
        bound, _ = _score(
            None, m_count[alive], n_count[alive], spec, s_once=m_count[alive] - unmatched[alive]
        )
        still = bound > rho
        alive = alive[still]
        parts = [part[still] for part in parts] + [dev[still]]
        if alive.size == 0:
            return score, m_count, residual
    dev = np.concatenate(parts, axis=1)
    score[alive], s_once = _score(dev, m_count[alive], n_count[alive], spec)
    residual[alive] = _residual(dev, s_once)
    return score, m_count, residual


def _closest(
    pattern_a: _Pattern,
    buckets: _AngleBuckets,
    pairs_i: np.ndarray,
    pairs_j: np.ndarray,
    spec: PatternSpec,
    slots: tuple[int, int],
) -> np.ndarray:
    """Deviation of the closest matching n for each pair and each neighbour slot ``lo <= m < hi`` of i.

    Returns an array (C, hi - lo): ``|dr| / eps_r + |dtheta| / eps_theta`` (0 = exactly,
    2 = at both thresholds) of the n of j nearest to m among those within both
    thresholds; inf where none is (or slot m is padding).
    """
    lo_slot, hi_slot = slots
    ra, ta, va = (a[:, lo_slot:hi_slot] for a in pattern_a)
    n_slots = hi_slot - lo_slot
    eps_r, eps_t = spec.eps_r_px, np.deg2rad(spec.eps_theta_deg)
    c = pairs_i.size
    # For every pair and every neighbour slot m of its i (C, K): the neighbours n of j in the angle
    # band |theta_m - theta_n| < eps_theta, as a run of `count` entries from `lo` in the buckets.
    lo, count = buckets.band(ta, pairs_i, pairs_j)
    count = np.where(va[pairs_i], count, 0).ravel()
    triple = np.repeat(np.arange(count.size), count)  # (pair, m) of each candidate, flat
    cand = np.repeat(lo.ravel() - (np.cumsum(count) - count), count) + np.arange(triple.size)
    m_index = (pairs_i[:, None] * n_slots + np.arange(n_slots)).ravel()[triple]
    dr = np.abs(np.ascontiguousarray(ra).ravel()[m_index] - buckets.r[cand])
    dtheta = np.abs(np.ascontiguousarray(ta).ravel()[m_index] - buckets.theta[cand])
    dtheta = np.minimum(dtheta, 2.0 * np.pi - dtheta)  # wrapped to (-pi, pi], then |.|
    hit = np.flatnonzero((eps_r - dr > 0) & (eps_t - dtheta > 0))
    dev = np.full(count.size, np.inf)
    if hit.size:  # the least deviation of each (pair, m): triple is sorted, so per run of equal values
        owner = triple[hit]
        first = np.flatnonzero(np.concatenate([[True], owner[1:] != owner[:-1]]))
        dev[owner[first]] = np.minimum.reduceat(dr[hit] / eps_r + dtheta[hit] / eps_t, first)
    return dev.reshape(c, n_slots)


def _score(
    dev: np.ndarray | None,
    m_count: np.ndarray,
    n_count: np.ndarray,
    spec: PatternSpec,
    *,
    s_once: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Normalised S and S itself (each neighbour m counted at most once) from :func:`_closest`."""
    if s_once is None:
        if dev is None:
            raise ValueError("_score needs the deviations dev or the counts s_once")
        s_once = np.isfinite(dev).sum(axis=1)
    s_once = s_once.astype(np.float64)
    if spec.normalisation == "s_over_m":
        return s_once / np.maximum(m_count, 1), s_once
    return np.minimum(2.0 * s_once / np.maximum(m_count + n_count, 1), 1.0), s_once


def _residual(dev: np.ndarray, s_once: np.ndarray) -> np.ndarray:
    """Mean deviation of the matched neighbours: S/M takes few values, this breaks ties."""
    return np.where(np.isfinite(dev), dev, 0.0).sum(axis=1) / np.maximum(s_once, 1.0)


class _AngleBuckets:
    """The neighbours of every pattern row in buckets of angle, for band look-ups.

    Every row's angles, and copies + 2 pi of those a band across -pi can reach, go
    in buckets of width eps / 2 (row-major, one flat array). A band ``t +- eps``
    then touches at most 5 buckets (2.5 eps), a run of consecutive entries: a
    superset of the neighbours n with ``|wrap(t - theta_n)| < eps``, each at
    most once while eps < pi.
    """

    def __init__(self, theta: np.ndarray, r: np.ndarray, valid: np.ndarray, eps: float) -> None:
        self.eps = eps
        self.inv_width = 2.0 / eps
        self.base = -np.pi - 2.0 * eps - 1.0  # below every bucketed angle and every band
        # Bands end below pi + 2.5 eps (a band reaching below -pi is read shifted by 2 pi): only the
        # copies of angles below -pi + 3 eps + 1 are ever read, and the buckets end there.
        top = np.pi + 3.0 * eps + 1.0
        self.n_buckets = int(np.ceil((top - self.base) * self.inv_width)) + 2
        row, col = np.nonzero(valid)
        t_real, r_real = theta[row, col], r[row, col]
        wrap = t_real + 2.0 * np.pi < top
        t_all = np.concatenate([t_real, t_real[wrap]])  # the real angle, also for the copies
        bucket = np.floor((np.concatenate([t_real, t_real[wrap] + 2.0 * np.pi]) - self.base) * self.inv_width)
        key = np.concatenate([row, row[wrap]]) * self.n_buckets + bucket.astype(np.int64)
        order = np.argsort(key, kind="stable")
        self.theta = t_all[order]
        self.r = np.concatenate([r_real, r_real[wrap]])[order]
        self.start = np.zeros(theta.shape[0] * self.n_buckets + 1, dtype=np.int64)
        np.cumsum(np.bincount(key, minlength=theta.shape[0] * self.n_buckets), out=self.start[1:])

    def band(
        self, theta_a: np.ndarray, rows_a: np.ndarray, rows_b: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """First entry and count, each (C, K), of row ``rows_b[c]``'s bands about ``theta_a[rows_a[c]]``."""
        eps = self.eps
        # Bands reaching below -pi are read shifted by + 2 pi, among the copies.
        t_band = np.where(theta_a - eps < -np.pi, theta_a + 2.0 * np.pi, theta_a)
        b_lo = np.floor((t_band - eps - self.base) * self.inv_width).astype(np.int64)
        b_hi = np.floor((t_band + eps - self.base) * self.inv_width).astype(np.int64) + 1
        offset = (rows_b * self.n_buckets)[:, None]
        lo = self.start[offset + b_lo[rows_a]]
        return lo, self.start[offset + b_hi[rows_a]] - lo
