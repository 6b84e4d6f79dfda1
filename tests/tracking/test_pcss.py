"""PCSS patterns and similarity (Eqs. 10-11) on hand-built point sets."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from workbench.errors import ConfigError
from workbench.tracking.pcss import (
    PatternSpec,
    frame_patterns,
    neighbour_patterns,
    similarity,
    similarity_above,
)

# Pole at the origin, neighbours at 10 px east, 10 px south (y down), 10 px west.
FRAME_K = np.array([[0.0, 0.0], [10.0, 0.0], [0.0, 10.0], [-10.0, 0.0]])


def _pole_similarity(a: np.ndarray, b: np.ndarray, spec: PatternSpec) -> tuple[np.ndarray, ...]:
    """:func:`similarity` of point 0 of ``a`` (frame k) to point 0 of ``b`` (frame k + 1)."""
    return similarity(neighbour_patterns(a, spec), neighbour_patterns(b, spec), [0], [0], spec)


def test_patterns_are_polar_about_each_pole():
    r, theta, valid = neighbour_patterns(FRAME_K, PatternSpec(radius_px=12.0))
    assert valid[0].sum() == 3
    order = np.argsort(theta[0][valid[0]])
    np.testing.assert_allclose(r[0][valid[0]][order], [10.0, 10.0, 10.0])
    np.testing.assert_allclose(np.sort(theta[0][valid[0]]), [0.0, np.pi / 2, np.pi])
    assert valid[1].sum() == 1  # (10, 0) sees only the pole within 12 px


def test_translation_is_ignored_and_a_moved_neighbour_lowers_s():
    spec = PatternSpec(radius_px=12.0)
    moved = FRAME_K + np.array([24.0, 0.0])  # the paper's drift: S ignores it
    s, m = _pole_similarity(FRAME_K, moved, spec)
    assert s[0] == 1.0 and m[0] == 3
    moved[2] += [0.0, 6.0]  # one neighbour 6 px further out: |dr| > eps_r = 5 px
    s, _ = _pole_similarity(FRAME_K, moved, PatternSpec(radius_px=20.0))
    assert s[0] == pytest.approx(2 / 3)


def test_two_s_over_m_plus_n_and_once_per_neighbour():
    spec = PatternSpec(radius_px=12.0, normalisation="2s_mn")
    # Frame k+1: the same three neighbours plus a fourth close to the first (both within eps of it).
    nxt = np.vstack([FRAME_K, [[10.0, 1.0]]])
    s, _ = _pole_similarity(FRAME_K, nxt, spec)
    # S counted once per m: 3 of M = 3; N = 4: 2 * 3 / (3 + 4).
    assert s[0] == pytest.approx(6 / 7)
    s1, _ = _pole_similarity(FRAME_K, nxt, PatternSpec(radius_px=12.0))
    assert s1[0] == 1.0  # S / M with each m at most once, not 4 / 3


def test_angle_difference_wraps_across_pi():
    spec = PatternSpec(radius_px=20.0, eps_theta_deg=5.0)
    a = np.array([[0.0, 0.0], [-10.0, 0.1]])  # neighbour at +179.4 deg
    b = np.array([[0.0, 0.0], [-10.0, -0.1]])  # at -179.4 deg: 1.1 deg apart, not 358.9
    s, _ = _pole_similarity(a, b, spec)
    assert s[0] == 1.0


def test_rotation_beyond_eps_theta_is_not_similar():
    spec = PatternSpec(radius_px=12.0, eps_theta_deg=5.0)
    ang = np.deg2rad(8.0)
    rot = FRAME_K @ np.array([[np.cos(ang), np.sin(ang)], [-np.sin(ang), np.cos(ang)]])
    s, _ = _pole_similarity(FRAME_K, rot, spec)
    assert s[0] == 0.0


def test_knn_patterns_and_bad_options():
    r, _, valid = neighbour_patterns(FRAME_K, PatternSpec(neighbours="knn", k=2))
    assert valid.sum(axis=1).tolist() == [2, 2, 2, 2]
    assert r[0][valid[0]].tolist() == [10.0, 10.0]
    with pytest.raises(ConfigError, match="normalisation"):
        PatternSpec(normalisation="raw")
    with pytest.raises(ConfigError, match="neighbour pattern"):
        PatternSpec(neighbours="grid")


def test_similarity_above_rho_is_exact_for_the_pairs_it_keeps():
    rng = np.random.default_rng(7)
    p = rng.uniform(0, [400, 300], (80, 2))
    q = p + np.array([24.0, 0.0]) + rng.normal(0.0, 1.0, p.shape)  # drift, jitter: true pairs score high
    for spec in (PatternSpec(radius_px=100.0), PatternSpec(neighbours="knn", normalisation="2s_mn")):
        pa, pb = neighbour_patterns(p, spec), neighbour_patterns(q, spec)
        pi = np.repeat(np.arange(80), 80)
        pj = np.tile(np.arange(80), 80)
        s, m, r = similarity(pa, pb, pi, pj, spec, return_residual=True)
        s_above, m_above, r_above = similarity_above(pa, pb, pi, pj, spec, 0.7)
        above = s > 0.7
        assert above.sum() >= 70 and np.array_equal(m, m_above)
        np.testing.assert_array_equal(s_above[above], s[above])
        np.testing.assert_array_equal(r_above[above], r[above])
        assert np.all(s_above[~above] <= 0.7)


def _literal_patterns(points: np.ndarray, spec: PatternSpec) -> list[list[tuple[float, float]]]:
    """Each point's neighbours within R (by index) as (r, theta): the definition, point by point."""
    rows = []
    for i, (x, y) in enumerate(points):
        row = []
        for j, (u, v) in enumerate(points):
            dx, dy = u - x, v - y
            if j != i and dx * dx + dy * dy <= spec.radius_px * spec.radius_px:
                row.append((float(np.hypot(dx, dy)), float(np.arctan2(dy, dx))))
        rows.append(row)
    return rows


def _literal_rows(pattern) -> list[tuple[list[float], list[float]]]:
    """Each pole's valid neighbours of a pattern, in order, as Python floats: (r list, theta list)."""
    r, theta, valid = pattern
    return [(r[i][valid[i]].tolist(), theta[i][valid[i]].tolist()) for i in range(len(valid))]


def _literal_similarity(rows_a, rows_b, i: int, j: int, spec: PatternSpec) -> tuple[float, int, float]:
    """Eqs. 10-11 for one pair, neighbour by neighbour: normalised S, M and the residual.

    ``rows_a``, ``rows_b``: the patterns of frames k and k + 1 as :func:`_literal_rows` gives them.
    """
    eps_r, eps_t = spec.eps_r_px, float(np.deg2rad(spec.eps_theta_deg))
    (ra, ta), (rb, tb) = rows_a[i], rows_b[j]
    devs = []
    for r_m, t_m in zip(ra, ta, strict=True):
        best = math.inf
        for r_k, t_k in zip(rb, tb, strict=True):
            dr = abs(r_m - r_k)
            dt = abs(t_m - t_k)
            dt = min(dt, 2.0 * math.pi - dt)
            if eps_r - dr > 0 and eps_t - dt > 0:
                best = min(best, dr / eps_r + dt / eps_t)
        if math.isfinite(best):
            devs.append(best)
    s, m_count, n_count = len(devs), len(ra), len(rb)
    if spec.normalisation == "s_over_m":
        score = s / max(m_count, 1)
    else:
        score = min(2.0 * s / max(m_count + n_count, 1), 1.0)
    return score, m_count, sum(devs) / max(s, 1)


_points = st.integers(0, 40).flatmap(
    lambda n: st.lists(
        st.tuples(st.integers(0, 60), st.integers(0, 45)), min_size=n, max_size=n
    )  # a 5 px lattice: repeated distances and angles, pairs at exactly R
)


@settings(max_examples=60, deadline=None)
@given(points=_points, radius=st.sampled_from([5.0, 12.5, 25.0, 80.0, 400.0]))
def test_radius_patterns_equal_the_definition(points, radius):
    pts = 5.0 * np.array(points, dtype=np.float64).reshape(-1, 2)
    spec = PatternSpec(radius_px=radius)
    r, theta, valid = neighbour_patterns(pts, spec)
    want = _literal_patterns(pts, spec)
    assert valid.shape[0] == len(pts)
    for k, row in enumerate(want):
        assert valid[k].sum() == len(row) and valid[k, : len(row)].all()  # real entries first
        assert [
            (float(a), float(b)) for a, b in zip(r[k, : len(row)], theta[k, : len(row)], strict=True)
        ] == row
        assert not r[k, len(row) :].any() and not theta[k, len(row) :].any()


@settings(max_examples=40, deadline=None)
@given(
    seed=st.integers(0, 2**16),
    eps_theta=st.sampled_from([1.0, 5.0, 30.0, 90.0, 170.0]),
    normalisation=st.sampled_from(["s_over_m", "2s_mn"]),
    neighbours=st.sampled_from(["radius", "knn"]),
    rho=st.floats(0.0, 1.0),
)
def test_similarity_equals_eq10_neighbour_by_neighbour(seed, eps_theta, normalisation, neighbours, rho):
    rng = np.random.default_rng(seed)
    n = int(rng.integers(2, 30))
    p = np.round(rng.uniform(0, 120, (n, 2)))  # whole px: angles at +-pi, ties in r and theta
    q = p + np.round(rng.normal(0.0, 2.0, p.shape)) + rng.integers(-20, 20, 2)
    spec = PatternSpec(
        radius_px=60.0, eps_theta_deg=eps_theta, normalisation=normalisation, neighbours=neighbours, k=5
    )
    pa, pb = neighbour_patterns(p, spec), neighbour_patterns(q, spec)
    pi, pj = np.repeat(np.arange(n), n), np.tile(np.arange(n), n)
    score, m_count, residual = similarity(pa, pb, pi, pj, spec, return_residual=True)
    above = similarity_above(pa, pb, pi, pj, spec, rho)
    rows_a, rows_b = _literal_rows(pa), _literal_rows(pb)
    want = [_literal_similarity(rows_a, rows_b, i, j, spec) for i, j in zip(pi, pj, strict=True)]
    s, m, res = (np.array(column) for column in zip(*want, strict=True))
    np.testing.assert_array_equal(m_count, m)
    assert np.all(np.abs(score - s) <= 1e-12), np.abs(score - s).max()
    assert np.all(np.abs(residual - res) <= np.maximum(1e-12 * np.abs(res), 1e-12))
    kept = s > rho
    np.testing.assert_array_equal(above[0][kept], score[kept])
    np.testing.assert_array_equal(above[2][kept], residual[kept])


def test_frame_patterns_reuse_the_same_points_reordered_and_only_those():
    rng = np.random.default_rng(7)
    pts = rng.uniform(0.0, 200.0, (60, 2))
    spec = PatternSpec(radius_px=50.0)
    first = frame_patterns(pts, spec)
    order = rng.permutation(60)
    again = frame_patterns(pts[order], spec, previous=first)
    fresh = neighbour_patterns(pts[order], spec)
    assert again.pairs is not None and first.pairs is not None
    assert not np.array_equal(again.pairs[0], first.pairs[0])  # renumbered, not the old pairs
    for got, want in zip(again.pattern, fresh, strict=True):
        assert got.shape == want.shape and np.array_equal(got, want)
    moved = pts[order].copy()
    moved[3, 0] += 1e-9  # one point moved: searched again, not re-used
    for got, want in zip(
        frame_patterns(moved, spec, previous=first).pattern, neighbour_patterns(moved, spec), strict=True
    ):
        assert np.array_equal(got, want)
