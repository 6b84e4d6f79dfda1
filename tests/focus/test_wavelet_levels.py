"""Multi-level wavelet decompositions on frames too small for their depth."""

from __future__ import annotations

import numpy as np
import pytest


def test_a_decomposition_deeper_than_the_frame_is_noted_once_not_warned_per_frame():
    from workbench.focus import get_measure
    from workbench.focus.wavelet import boundary_notes

    g = np.random.default_rng(0).random((64, 64))
    value = get_measure("wavr")(g)  # 3 db6 levels on 64 px: PyWavelets would warn (errors under pytest)
    assert np.isfinite(value) and value > 0
    assert get_measure("m_w")(g, wavelet="db6") == pytest.approx(value, rel=1e-12)  # the same computation
    assert boundary_notes((64, 64), {"wavr": {}, "m_w": {"wavelet": "haar"}, "e_phf2": {}}) == [
        "wavr: 3 db6 levels on 64 x 64 px frames, deeper than the 2 they allow: "
        "its coefficients mix in the periodised border"
    ]
    assert boundary_notes((480, 640), {"wavr": {}, "m_w": {"wavelet": "db2"}, "m3": {"wavelet": "db2"}}) == []


def test_every_wavelet_measure_has_its_levels_for_the_crop_note():
    import workbench.focus as focus
    from workbench.focus.wavelet import LEVELS

    assert set(focus.available_measures(family="wavelet")) == set(LEVELS)
