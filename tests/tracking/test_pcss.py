"""PCSS patterns and similarity (Eqs. 10-11) on hand-built point sets."""

from __future__ import annotations

import numpy as np
import pytest

from workbench.errors import ConfigError
from workbench.tracking.pcss import PatternSpec, neighbour_patterns, similarity, similarity_above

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
