"""Histogram focus measures: the paper's grey-level entropy and Pertuz et al. 2013's HISE and HISR.

Pertuz files these under statistics; they live here beside the paper's histogram entropy.
"""

from __future__ import annotations

import cv2
import numpy as np

from workbench.focus.registry import focus_measure, uint8_path
from workbench.imaging import FloatImage

N_LEVELS = 256
#: Counts above this are not exact in float32, the type of OpenCV's histograms.
EXACT_FLOAT32_COUNT = 2**24


def grey_levels(g: FloatImage, n_levels: int = N_LEVELS) -> np.ndarray:
    """Quantise ``g`` in [0, 1] to integer levels ``rint(g * (n_levels - 1))``.

    For 8-bit input this gives back the original grey levels exactly.
    """
    return np.rint(g * (n_levels - 1)).astype(np.intp)


def level_entropy(counts: np.ndarray) -> float:
    """``-sum p_i log2 p_i`` (bits) of a histogram of grey-level counts; 0 for one occupied level."""
    counts = np.asarray(counts, dtype=np.float64).ravel()
    p = counts[counts > 0] / counts.sum()
    return float(-np.sum(p * np.log2(p)) + 0.0)


def grey_level_entropy(g: FloatImage) -> float:
    """:func:`level_entropy` of the 256 grey levels ``rint(255 g)`` of a float image in [0, 1]."""
    return level_entropy(np.bincount(grey_levels(g).ravel(), minlength=N_LEVELS))


def level_counts(levels: np.ndarray, n_levels: int) -> np.ndarray:
    """How often each integer ``0 .. n_levels - 1`` occurs in a uint8 or uint16 array (float64 counts).

    OpenCV's histogram is the fast one but counts in float32, exact only below 2**24;
    larger arrays are counted by ``np.bincount``.
    """
    if levels.size >= EXACT_FLOAT32_COUNT:
        return np.bincount(levels.ravel(), minlength=n_levels).astype(np.float64)
    counts = cv2.calcHist([np.ascontiguousarray(levels)], [0], None, [n_levels], [0, n_levels])
    return counts.ravel().astype(np.float64)


@focus_measure(
    "histogram_entropy",
    label="Entropy",
    family="histogram",
    source="Firestone et al. 1991",
    paper_set="common",
)
def histogram_entropy(g: FloatImage) -> float:
    """Grey-level histogram entropy ``-sum p_i log2 p_i`` over 256 fixed bins (bits).

    Bins are the 8-bit grey levels (``rint(255 g)``); 16-bit and float images are
    binned onto the same 256 levels. This is not
    ``skimage.measure.shannon_entropy``, which counts unique values. Flat image: 0.

    {{parameters}}

    Returns
    -------
    float
        Entropy in bits, in [0, 8].

    References
    ----------
    {{ref_firestone_1}}
    {{ref_chang_compared_2}}

    {{examples}}
    >>> print(f"{histogram_entropy(sharp):.4g}")
    7.776
    {{example_sharper}}
    {{example_dtypes}}
    """
    return grey_level_entropy(g)


@uint8_path("histogram_entropy")
def _histogram_entropy_uint8(frame: np.ndarray) -> float:
    """Histogram entropy (and HISE) of an 8-bit frame straight from its 256 levels."""
    return level_entropy(level_counts(frame, N_LEVELS))


# --- Pertuz et al. 2013: histogram operators --------------------------------------------


@focus_measure("hise", label="HISE", family="histogram", source="Krotkov 1987; Pertuz et al. 2013")
def hise(g: FloatImage) -> float:
    """Histogram entropy ``-sum p_k log2 p_k`` over the 256 grey levels ``rint(255 g)`` (bits).

    MATLAB's ``entropy`` (used by ``fmeasure.m``) bins ``im2uint8(g)`` into 256 levels: the
    same quantity as the paper's ``histogram_entropy``. Flat image: 0.

    {{parameters}}

    Returns
    -------
    float
        Entropy in bits, in [0, 8].

    References
    ----------
    {{ref_krotkov_1}}
    {{ref_pertuz_2}}

    {{examples}}
    >>> print(f"{hise(sharp):.4g}")
    7.776
    {{example_sharper}}
    """
    return grey_level_entropy(g)


uint8_path("hise")(_histogram_entropy_uint8)  # the same quantity, the same 8-bit path


@focus_measure("hisr", label="HISR", family="histogram", source="Firestone et al. 1991; Pertuz et al. 2013")
def hisr(g: FloatImage) -> float:
    """Histogram range: ``max(g) - min(g)`` in [0, 1] grey units. Flat image: 0.

    {{parameters}}

    Returns
    -------
    float
        Grey range in [0, 1] grey units.

    References
    ----------
    {{ref_firestone_1}}
    {{ref_pertuz_2}}

    {{examples}}
    >>> print(f"{hisr(sharp):.4g}")
    1
    {{example_sharper}}
    """
    return float(np.max(g) - np.min(g))
