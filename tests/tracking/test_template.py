"""ZNCC (Eq. 12) and coarse-to-fine template matching (Eq. 13) against a direct evaluation."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from workbench.errors import InvalidImageError
from workbench.tracking.template import Match, match_template, zncc, zncc_direct


def _blob_image(h: int, w: int, x0: float, y0: float, sigma: float, rng: np.random.Generator) -> np.ndarray:
    """Smooth textured background with one Gaussian dark blob at (x0, y0) (px)."""
    y, x = np.mgrid[0:h, 0:w].astype(float)
    bg = 0.55 + 0.01 * np.sin(x / 40.0) * np.cos(y / 30.0)
    blob = 0.35 * np.exp(-((x - x0) ** 2 + (y - y0) ** 2) / (2 * sigma**2))
    return np.clip(bg - blob + 0.01 * rng.standard_normal((h, w)), 0.0, 1.0)


def _gauss_template(size: int, sigma: float) -> np.ndarray:
    c = (size - 1) / 2.0
    y, x = np.mgrid[0:size, 0:size].astype(float)
    return np.clip(0.55 - 0.35 * np.exp(-((x - c) ** 2 + (y - c) ** 2) / (2 * sigma**2)), 0.0, 1.0)


def test_zncc_equals_direct_eq12_at_every_placement(small_image):
    rng = np.random.default_rng(3)
    tmpl = np.clip(0.5 + 0.2 * rng.standard_normal((5, 7)), 0, 1)
    res = zncc(small_image, tmpl)
    assert res.shape == (16 - 5 + 1, 24 - 7 + 1)
    ref = np.array(
        [
            [zncc_direct(small_image[v : v + 5, u : u + 7], tmpl) for u in range(res.shape[1])]
            for v in range(res.shape[0])
        ]
    )
    np.testing.assert_allclose(res, ref, atol=2e-5)


def test_zncc_direct_hand_values():
    t = np.array([[0.0, 1.0], [0.0, 1.0]])
    assert zncc_direct(t, t) == pytest.approx(1.0)
    assert zncc_direct(1.0 - t, t) == pytest.approx(-1.0)
    # affine grey change does not change ZNCC
    assert zncc_direct(0.2 + 0.5 * t, t) == pytest.approx(1.0)
    # orthogonal zero-mean patterns
    assert zncc_direct(np.array([[0.0, 0.0], [1.0, 1.0]]), t) == pytest.approx(0.0)


def test_flat_windows_and_flat_template_give_zero_not_nan():
    img = np.full((20, 30), 0.4)
    img[5:10, 20:28] = np.linspace(0, 1, 8)
    tmpl = np.tile(np.linspace(0, 1, 4), (3, 1))
    res = zncc(img, tmpl)
    assert np.all(np.isfinite(res))
    assert res[0, 0] == 0.0  # a wholly flat window
    assert np.all(zncc(img, np.full((3, 4), 0.7)) == 0.0)
    assert zncc_direct(np.full((3, 4), 0.2), tmpl) == 0.0


def test_zncc_accepts_uint8_like_float():
    rng = np.random.default_rng(5)
    img8 = rng.integers(0, 256, (30, 40), dtype=np.uint8)
    tmpl8 = img8[10:18, 12:22].copy()
    np.testing.assert_allclose(zncc(img8, tmpl8), zncc(img8 / 255.0, tmpl8 / 255.0), atol=1e-6)
    assert zncc(img8, tmpl8)[10, 12] == pytest.approx(1.0, abs=1e-5)


@pytest.mark.parametrize("levels", [1, 2, 3])
def test_match_template_finds_subpixel_centre(levels):
    rng = np.random.default_rng(11)
    x0, y0 = 143.3, 87.7
    img = _blob_image(200, 260, x0, y0, 4.0, rng)
    tmpl = _gauss_template(25, 4.0)
    m = match_template(img, tmpl, levels=levels)
    assert isinstance(m, Match)
    assert abs(m.x - x0) < 0.2 and abs(m.y - y0) < 0.2
    assert m.score > 0.95
    mi = match_template(img, tmpl, levels=levels, subpixel=False)
    assert (mi.x, mi.y) == (143.0, 88.0)


def test_match_template_score_is_the_zncc_at_the_peak():
    rng = np.random.default_rng(12)
    img = _blob_image(120, 160, 60.0, 50.0, 4.0, rng)
    tmpl = _gauss_template(21, 4.0)
    m = match_template(img, tmpl, levels=1, subpixel=False)
    u, v = int(m.x - 10), int(m.y - 10)
    assert m.score == pytest.approx(zncc_direct(img[v : v + 21, u : u + 21], tmpl), abs=2e-5)
    assert m.score == pytest.approx(float(zncc(img, tmpl).max()), abs=2e-5)


def test_search_window_restricts_to_the_nearer_of_two_beads():
    rng = np.random.default_rng(13)
    img = _blob_image(150, 200, 40.0, 40.0, 4.0, rng)
    img = np.minimum(img, _blob_image(150, 200, 150.0, 100.0, 4.0, rng))
    tmpl = _gauss_template(21, 4.0)
    near_second = match_template(img, tmpl, search=(140.0, 95.0, 15.0))
    assert abs(near_second.x - 150.0) < 0.3 and abs(near_second.y - 100.0) < 0.3
    near_first = match_template(img, tmpl, search=(45.0, 35.0, 12.0))
    assert abs(near_first.x - 40.0) < 0.3 and abs(near_first.y - 40.0) < 0.3


def test_a_search_reads_only_its_window():
    rng = np.random.default_rng(15)
    img = _blob_image(150, 200, 150.0, 100.0, 4.0, rng)
    tmpl = _gauss_template(21, 4.0)
    whole = match_template(img, tmpl, search=(140.0, 95.0, 15.0))
    spoiled = img.copy()
    spoiled[:, :60] = np.nan  # outside the window: never read
    assert match_template(spoiled, tmpl, search=(140.0, 95.0, 15.0)) == whole
    with pytest.raises(InvalidImageError, match="NaN"):
        match_template(spoiled, tmpl, search=(45.0, 35.0, 12.0))


def test_search_window_at_the_image_border_is_clipped():
    rng = np.random.default_rng(14)
    img = _blob_image(100, 120, 10.0, 12.0, 3.0, rng)
    tmpl = _gauss_template(19, 3.0)
    m = match_template(img, tmpl, search=(2.0, 3.0, 12.0))
    assert abs(m.x - 10.0) < 0.3 and abs(m.y - 12.0) < 0.3
    with pytest.raises(InvalidImageError, match="no placement"):
        match_template(img, tmpl, search=(-50.0, -50.0, 5.0))


def test_bad_inputs_raise_one_line_errors():
    img = np.zeros((10, 10))
    with pytest.raises(InvalidImageError, match="larger than the image") as exc:
        match_template(img, np.zeros((11, 5)))
    assert "\n" not in str(exc.value)
    with pytest.raises(InvalidImageError, match="dimension"):
        match_template(img, np.zeros((3, 3, 3)))
    with pytest.raises(InvalidImageError, match="dimension"):
        zncc(np.zeros((10, 10, 3)), np.zeros((3, 3)))


@settings(max_examples=25, deadline=None)
@given(
    gain=st.floats(0.2, 1.0),
    offset=st.floats(0.0, 0.5),
    seed=st.integers(0, 2**16),
)
def test_zncc_is_invariant_to_affine_grey_changes(gain, offset, seed):
    rng = np.random.default_rng(seed)
    img = rng.uniform(0.0, 0.5, (24, 30))
    tmpl = img[5:12, 9:18].copy()
    base = zncc(img, tmpl)
    changed = zncc(np.clip(offset + gain * img, 0, 1), tmpl)
    np.testing.assert_allclose(changed, base, atol=1e-4)
    assert np.all(np.abs(base) <= 1.0) and base[5, 9] == pytest.approx(1.0, abs=1e-5)
