"""The integer Haar details of 8-bit frames: the same integers whichever way the pairs are read."""

from __future__ import annotations

import numpy as np
import pytest

from workbench.focus import get_measure
from workbench.focus.wavelet import crop_to_levels, haar_details, integer_haar_details


@pytest.mark.parametrize("shape", [(480, 640), (480, 641), (481, 639), (6, 10), (2, 2)])
def test_integer_details_are_the_haar_details_times_twice_the_scale(shape):
    frame = (np.random.default_rng(shape[1]).random(shape) * 256).astype(np.uint8)
    cropped = crop_to_levels(frame, 1)  # a view with rows of odd stride where the width was odd
    for ints, ref in zip(integer_haar_details(cropped), haar_details(cropped / 255.0), strict=True):
        assert ints.dtype == np.int16
        np.testing.assert_allclose(ints / (2 * 255.0), ref, rtol=0, atol=1e-15)
    strided = frame[:, ::2][:, : 2 * (frame.shape[1] // 4)]  # no uint16 view of this one
    strided = strided[: 2 * (strided.shape[0] // 2)]
    for ints, ref in zip(integer_haar_details(strided), haar_details(strided / 255.0), strict=True):
        np.testing.assert_allclose(ints / (2 * 255.0), ref, rtol=0, atol=1e-15)


@pytest.mark.parametrize("name", ["e_thf1", "e_phf2"])
def test_the_8_bit_path_equals_the_float_path_on_an_odd_frame(name):
    frame = (np.random.default_rng(5).random((97, 131)) * 256).astype(np.uint8)
    measure = get_measure(name)
    assert measure(frame) == pytest.approx(measure(frame / 255.0), rel=1e-12)
