"""The spot locator's fast paths give what the plain computation gives: 8-bit frames, dark spots."""

from __future__ import annotations

import numpy as np

from workbench.tracking.spots import locate_spots


def _dark_spots_u8(seed: int = 0) -> np.ndarray:
    """Dark Gaussian spots (sigma 1.6 px) on 200 x 300 px, 8-bit, with 2 levels of noise."""
    rng = np.random.default_rng(seed)
    xy = np.column_stack([rng.uniform(10, 290, 60), rng.uniform(10, 190, 60)])
    yy, xx = np.mgrid[0:200, 0:300]
    frame = np.full((200, 300), 170.0)
    for x0, y0 in xy:
        frame -= 90.0 * np.exp(-((xx - x0) ** 2 + (yy - y0) ** 2) / (2 * 1.6**2))
    frame += rng.normal(0.0, 2.0, frame.shape)
    return np.clip(np.rint(frame), 0, 255).astype(np.uint8)


def test_an_8bit_frame_gives_the_spots_of_its_float_copy():
    u8 = _dark_spots_u8()
    fast = locate_spots(u8, radius_px=4.0, polarity="dark")
    plain = locate_spots(u8.astype(np.float64) / 255.0, radius_px=4.0, polarity="dark")
    assert len(fast) == len(plain) > 40
    assert np.abs(fast[["x", "y"]].to_numpy() - plain[["x", "y"]].to_numpy()).max() < 1e-4
    np.testing.assert_allclose(fast["mass"], plain["mass"], rtol=1e-4)
    np.testing.assert_allclose(fast["snr"], plain["snr"], rtol=1e-4)


def test_dark_spots_are_the_bright_spots_of_the_inverted_frame():
    u8 = _dark_spots_u8(seed=1)
    dark = locate_spots(u8, radius_px=4.0, polarity="dark")
    bright = locate_spots(255 - u8, radius_px=4.0, polarity="bright")
    assert len(dark) == len(bright) > 40
    assert np.abs(dark[["x", "y"]].to_numpy() - bright[["x", "y"]].to_numpy()).max() < 1e-4
    assert list(dark.columns) == ["x", "y", "r", "mass", "snr"]
    assert dark["y"].is_monotonic_increasing  # sorted by y, then x


def test_a_frame_without_spots_gives_an_empty_table():
    empty = locate_spots(np.full((50, 60), 128, np.uint8), radius_px=3.0)
    assert len(empty) == 0 and list(empty.columns) == ["x", "y", "r", "mass", "snr"]
