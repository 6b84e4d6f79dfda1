"""Polar Coordinate System Similarity (PCSS; Ruan & Zhao 2005; the paper's Eqs. 10-11).

For particle i of frame k with neighbours i_m (m = 1..M) and a candidate j of
frame k + 1 with neighbours j_n (n = 1..N), each neighbour in polar
coordinates (r, theta) about its particle,

    S_ij = sum_m sum_n H(eps_r - |r_im - r_jn|, eps_theta - |theta_im - theta_jn|)     (Eq. 10)

with H = 1 when both arguments are positive (Eq. 11). The paper's threshold rho
is a fraction, so S is normalised (REFERENCE.md section 4): by default
``S / M`` counting each neighbour m at most once (so S / M lies in [0, 1]);
``"2s_mn"`` gives ``2 S / (M + N)`` with the same once-per-m count. Angle
differences are wrapped to (-pi, pi]. PCSS ignores a uniform translation: the
patterns are relative positions, which is why it suits a drifting platform.

Neighbour patterns: all particles within ``radius_px`` (the paper's R) or,
after Shindler, Moroni & Cenedese 2010, the ``k`` nearest.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

from workbench.errors import ConfigError

__all__ = ["NORMALISATIONS", "PatternSpec", "neighbour_patterns", "similarity"]

NORMALISATIONS = ("s_over_m", "2s_mn")
NEIGHBOURS = ("radius", "knn")


@dataclass(frozen=True)
class PatternSpec:
    """How neighbour patterns are built and compared (px, deg).

    Attributes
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
        ``"s_over_m"`` or ``"2s_mn"``.
    """

    neighbours: str = "radius"
    radius_px: float = 150.0
    k: int = 8
    eps_r_px: float = 5.0
    eps_theta_deg: float = 5.0
    normalisation: str = "s_over_m"

    def __post_init__(self) -> None:
        if self.neighbours not in NEIGHBOURS:
            raise ConfigError(f"unknown neighbour pattern {self.neighbours!r}; expected one of {NEIGHBOURS}")
        if self.normalisation not in NORMALISATIONS:
            raise ConfigError(
                f"unknown PCSS normalisation {self.normalisation!r}; expected one of {NORMALISATIONS}"
            )
        if self.radius_px <= 0 or self.eps_r_px <= 0 or self.eps_theta_deg <= 0 or self.k < 1:
            raise ConfigError("PCSS radius_px, eps_r_px, eps_theta_deg must be positive and k >= 1")


def neighbour_patterns(points: np.ndarray, spec: PatternSpec) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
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
    pts = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    n = pts.shape[0]
    if n < 2:
        return np.zeros((n, 0)), np.zeros((n, 0)), np.zeros((n, 0), bool)
    tree = cKDTree(pts)
    if spec.neighbours == "knn":
        k = min(spec.k + 1, n)
        dist, idx = tree.query(pts, k=k)
        dist, idx = dist[:, 1:], idx[:, 1:]
        valid = np.isfinite(dist)
    else:
        # All pairs within R at once, both ways round, grouped by pole (ragged rows padded).
        pairs = tree.query_pairs(spec.radius_px, output_type="ndarray")
        pole = np.concatenate([pairs[:, 0], pairs[:, 1]])
        other = np.concatenate([pairs[:, 1], pairs[:, 0]])
        order = np.lexsort((other, pole))
        pole, other = pole[order], other[order]
        count = np.bincount(pole, minlength=n)
        width = int(count.max()) if count.size else 0
        slot = np.arange(pole.size) - np.repeat(np.cumsum(count) - count, count)
        idx = np.zeros((n, width), dtype=np.int64)
        valid = np.zeros((n, width), dtype=bool)
        idx[pole, slot] = other
        valid[pole, slot] = True
    d = pts[idx] - pts[:, None, :]
    r = np.where(valid, np.hypot(d[..., 0], d[..., 1]), 0.0)
    theta = np.where(valid, np.arctan2(d[..., 1], d[..., 0]), 0.0)
    return r, theta, valid


def similarity(
    pattern_a: tuple[np.ndarray, np.ndarray, np.ndarray],
    pattern_b: tuple[np.ndarray, np.ndarray, np.ndarray],
    pairs_i: np.ndarray,
    pairs_j: np.ndarray,
    spec: PatternSpec,
    *,
    return_residual: bool = False,
) -> tuple[np.ndarray, ...]:
    """Normalised similarity of candidate pairs (i of frame k, j of frame k + 1), vectorised.

    Only neighbour pairs (m, n) with ``|r_im - r_jn| < eps_r`` can count, so rather
    than comparing all M x N of them, each neighbour m of i looks up the band of
    j's neighbours sorted by radius (one ``searchsorted`` for all pairs) and the
    angle test runs on those few: the same S, M and residual as the full
    comparison, in time proportional to the candidates in the bands.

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
    ra, ta, va = pattern_a
    rb, tb, vb = pattern_b
    pairs_i = np.asarray(pairs_i, dtype=np.int64)
    pairs_j = np.asarray(pairs_j, dtype=np.int64)
    c = pairs_i.size
    m_count = va[pairs_i].sum(axis=1) if va.shape[1] else np.zeros(c, dtype=np.int64)
    n_count = vb[pairs_j].sum(axis=1) if vb.shape[1] else np.zeros(c, dtype=np.int64)
    if c == 0 or ra.shape[1] == 0 or rb.shape[1] == 0:
        zeros = np.zeros(c)
        return (zeros, m_count, zeros.copy()) if return_residual else (zeros, m_count)
    eps_r, eps_t = spec.eps_r_px, np.deg2rad(spec.eps_theta_deg)
    # Triples (pair, m): every real neighbour m of every candidate pair's i.
    pair_of, slot = np.nonzero(va[pairs_i])
    r_m, t_m = ra[pairs_i[pair_of], slot], ta[pairs_i[pair_of], slot]
    row_b = pairs_j[pair_of]
    # j's neighbours sorted by radius, all rows in one ascending array (row k offset by k * span).
    span = 2.0 * (max(float(ra.max()), float(rb.max())) + 2.0 * eps_r + 2.0)
    r_sorted, t_sorted = _sorted_rows(
        rb, tb, vb, pad=0.5 * span
    )  # padding between the bands and the next row
    flat = (np.arange(rb.shape[0])[:, None] * span + r_sorted).ravel()
    margin = 1e-6 * span  # wider than the band by far more than rounding; the exact test follows
    base = row_b * span
    lo = np.searchsorted(flat, base + (r_m - eps_r - margin), side="left")
    hi = np.searchsorted(flat, base + (r_m + eps_r + margin), side="right")
    count = hi - lo
    triple = np.repeat(np.arange(pair_of.size), count)
    cand = np.arange(triple.size) - np.repeat(np.cumsum(count) - count, count) + np.repeat(lo, count)
    dr = np.abs(r_m[triple] - r_sorted.ravel()[cand])
    dtheta = np.abs(np.remainder(t_m[triple] - t_sorted.ravel()[cand] + np.pi, 2.0 * np.pi) - np.pi)
    hit = (eps_r - dr > 0) & (eps_t - dtheta > 0)
    # Closest matching n of each matched m, in units of the thresholds (0 = exactly, 2 = at both).
    dev = np.full(pair_of.size, np.inf)
    np.minimum.at(dev, triple[hit], (dr / eps_r + dtheta / eps_t)[hit])
    matched = np.isfinite(dev)
    s_once = np.bincount(pair_of[matched], minlength=c).astype(np.float64)  # each m counted at most once
    if spec.normalisation == "s_over_m":
        score = s_once / np.maximum(m_count, 1)
    else:
        score = np.minimum(2.0 * s_once / np.maximum(m_count + n_count, 1), 1.0)
    if not return_residual:
        return score, m_count
    # S/M takes few values, so the residual breaks ties between candidates of equal S.
    residual = np.bincount(pair_of[matched], weights=dev[matched], minlength=c) / np.maximum(s_once, 1.0)
    return score, m_count, residual


def _sorted_rows(
    r: np.ndarray, theta: np.ndarray, valid: np.ndarray, *, pad: float
) -> tuple[np.ndarray, np.ndarray]:
    """Each row's real (r, theta) sorted by r, padding last with r = ``pad``."""
    key = np.where(valid, r, np.inf)
    order = np.argsort(key, axis=1, kind="stable")
    r_sorted = np.take_along_axis(key, order, axis=1)
    return np.where(np.isfinite(r_sorted), r_sorted, pad), np.take_along_axis(theta, order, axis=1)
