"""The exact path of the wavelet entropies for 8-bit frames: integer Haar sums and a table of terms.

A Haar detail coefficient of an 8-bit frame is a +-1 sum of pixel levels over a block,
scaled: level 1 is ``k / (2 * 255)`` with an integer ``|k| <= 2 * 255``, and a level-2
packet coefficient ``k / (4 * 255)`` with ``|k| <= 8 * 255``. So ``E(S) = -sum c^2 ln c^2``
over a band is ``sum_k n_k T(k)``, with ``n_k`` how often ``|k|`` occurs and ``T(k)`` the
entropy term of the value ``k`` stands for: integer sums, a histogram and a dot product,
no logarithm per coefficient. The terms are the same numbers the float paths
(:mod:`workbench.focus.wavelet_entropy`) add up, in another order. E_THF1 and E_PHF2
take this path for a uint8 frame under ``method="auto"`` with Haar
(:func:`takes_integer_path`).
"""

from __future__ import annotations

import functools

import numpy as np

from workbench.focus import histogram
from workbench.focus.wavelet_transforms import resolve_method

_UINT8_TOP = 255


@functools.cache
def _entropy_terms(level: int) -> np.ndarray:
    """``T(k) = -c^2 ln c^2`` for ``c = k / (2**level * 255)``, ``k = 0 .. 4**level * 255 / 2``; T(0) = 0."""
    k_max = 2 ** (2 * level - 1) * _UINT8_TOP
    c = np.arange(k_max + 1, dtype=np.float64) / (2**level * _UINT8_TOP)
    square = np.square(c)
    terms = np.zeros_like(c)
    terms[1:] = -square[1:] * np.log(square[1:])
    terms.flags.writeable = False  # shared by every call (cached)
    return terms


def integer_haar_details(x: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Unscaled level-1 Haar details (h, v, d) of an integer image, as int16 +-1 block sums.

    ``haar_details(x / s)`` equals these divided by ``2 s``. ``x`` is uint8 (sums up to
    4 * 255) or int16 whose sums stay in range (level-1 sums of 8-bit levels, up to
    4 * 510). The integers are exact, so the order of the sums does not matter.
    """
    if x.dtype == np.uint8:
        pairs = _uint8_column_pairs(x)
        if pairs is not None:  # columns first, on contiguous rows; then rows
            col_sum, col_diff = pairs
            return (
                col_sum[0::2] - col_sum[1::2],
                col_diff[0::2] + col_diff[1::2],
                col_diff[0::2] - col_diff[1::2],
            )
    s = np.add(x[0::2], x[1::2], dtype=np.int16)  # rows first (whole contiguous rows), then columns
    d = np.subtract(x[0::2], x[1::2], dtype=np.int16)
    return d[:, 0::2] + d[:, 1::2], s[:, 0::2] - s[:, 1::2], d[:, 0::2] - d[:, 1::2]


def _uint8_column_pairs(x: np.ndarray) -> tuple[np.ndarray, np.ndarray] | None:
    """Return the sums and differences of a uint8 image's column pairs (int16), or None where no view serves.

    Each pair of neighbouring bytes is read as one uint16 (a view, no copy), so both
    columns come out of contiguous masks and shifts instead of stride-2 slices, which
    numpy adds without SIMD (measured 94 against 144 us for the level-1 details of a
    640 x 480 frame).
    """
    try:
        packed = x.view(np.uint16)
    except ValueError:  # a last axis that is not contiguous
        return None
    low = np.bitwise_and(packed, 0xFF, dtype=np.uint16).view(np.int16)
    high = np.right_shift(packed, 8).view(np.int16)
    even, odd = (low, high) if np.little_endian else (high, low)
    return even + odd, even - odd


def integer_packet_level2(x: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Unscaled wavelet-packet nodes hh, vv, dd of a uint8 image (``4 * 255`` times the coefficients).

    The three planes of :func:`integer_packet_nodes`, as int16 arrays of shape (H / 4, W / 4).
    """
    nodes = integer_packet_nodes(x)
    return nodes[0], nodes[1], nodes[2]


def integer_packet_nodes(x: np.ndarray) -> np.ndarray:
    """Return the nodes hh, vv, dd of :func:`integer_packet_level2` stacked: int16, (3, H / 4, W / 4).

    Each node is a +-1 pattern over the 4 x 4 pixel blocks: ``hh`` the pattern
    ``+ - - +`` down the rows and ``+ + + +`` along them, ``vv`` the transpose, ``dd``
    ``+ - - +`` both ways (the level-1 sums of :func:`integer_haar_details` taken once
    more, in another order: integers, so the same numbers). Down the rows first, on whole
    contiguous rows (the outer two rows of each block and the inner two added in int16),
    then along the rows on arrays a quarter the size of the frame.

    Parameters
    ----------
    x : ndarray of uint8, shape (H, W)
        An 8-bit frame whose sides are multiples of 4
        (:func:`~workbench.focus.wavelet_transforms.crop_to_levels` at 2 levels).

    Returns
    -------
    ndarray of int16, shape (3, H / 4, W / 4)
        hh, vv and dd, each ``4 * 255`` times the packet coefficients of ``x / 255``
        (``|k| <= 8 * 255``).

    Examples
    --------
    One bright pixel at the corner of a 4 x 4 block is in every node once, with its level:

    >>> import numpy as np
    >>> frame = np.zeros((4, 4), dtype=np.uint8)
    >>> frame[0, 0] = 255
    >>> integer_packet_nodes(frame).ravel().tolist()
    [255, 255, 255]
    """
    h, w = x.shape
    rows = x.reshape(h // 4, 4, w)
    outer = np.add(rows[:, 0], rows[:, 3], dtype=np.int16)
    inner = np.add(rows[:, 1], rows[:, 2], dtype=np.int16)
    row_low = outer + inner  # + + + + down the rows
    np.subtract(outer, inner, out=outer)  # + - - + down the rows
    row_high = outer
    nodes = np.empty((3, h // 4, w // 4), dtype=np.int16)
    outer_cols = row_high[:, 0::4] + row_high[:, 3::4]
    inner_cols = row_high[:, 1::4] + row_high[:, 2::4]
    np.add(outer_cols, inner_cols, out=nodes[0])  # hh
    np.subtract(outer_cols, inner_cols, out=nodes[2])  # dd
    np.add(row_low[:, 0::4], row_low[:, 3::4], out=outer_cols)
    np.add(row_low[:, 1::4], row_low[:, 2::4], out=inner_cols)
    np.subtract(outer_cols, inner_cols, out=nodes[1])  # vv
    return nodes


def coefficient_counts(bands: tuple[np.ndarray, ...], level: int) -> np.ndarray:
    """How often each ``|k| = 0 .. k_max`` occurs over unscaled integer Haar bands at ``level``."""
    n = _entropy_terms(level).size
    counts = np.zeros(n)
    for band in bands:  # |k| >= 0 fits uint16: a view, no copy
        counts += histogram.level_counts(np.abs(band).view(np.uint16), n)
    return counts


def uint8_band_entropy(bands: tuple[np.ndarray, ...], level: int) -> float:
    """``E(b1) + E(b2) + ...`` (Eq. 4) of unscaled integer Haar bands of an 8-bit frame at ``level``."""
    return float(coefficient_counts(bands, level) @ _entropy_terms(level))


def takes_integer_path(frame: np.ndarray, wavelet: str, method: str) -> bool:
    """Whether E_THF1 and E_PHF2 take the integer path: a uint8 frame, ``method="auto"`` and Haar."""
    return frame.dtype == np.uint8 and method == "auto" and resolve_method(method, wavelet) == "fast"
