"""The shared checks of config values in ``workbench.errors``."""

from __future__ import annotations

import math

import pytest

from workbench.errors import ConfigError, require_range


def test_a_range_is_returned_as_two_floats():
    assert require_range([30, 50], "bead diameter_um") == (30.0, 50.0)
    assert require_range((40.0, 40.0), "bead diameter_um") == (40.0, 40.0)


@pytest.mark.parametrize(
    ("value", "message"),
    [
        ([50, 30], r"d_um = \[50, 30\] must be \[low, high\] with 0 < low <= high"),
        ([0, 30], r"d_um = \[0, 30\] must be \[low, high\] with 0 < low <= high"),
        ([30, math.inf], r"d_um = \[30, inf\] must be"),
        ([math.nan, 30], r"d_um = \[nan, 30\] must be"),
        ([30], r"d_um = \[30\] must be \[low, high\], two numbers"),
        ([30, 40, 50], r"d_um = \[30, 40, 50\] must be \[low, high\], two numbers"),
        (["a", 40], r"d_um = \['a', 40\] must be \[low, high\], two numbers"),
        (40, r"d_um = 40 must be \[low, high\], two numbers"),
    ],
)
def test_a_range_that_is_not_0_lt_low_le_high_is_refused_by_name(value, message):
    with pytest.raises(ConfigError, match=message):
        require_range(value, "d_um")
