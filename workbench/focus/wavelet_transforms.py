"""Wavelet transforms of the wavelet focus measures: a fast Haar path and the PyWavelets reference.

* Images are float64 in [0, 1] (:mod:`workbench.focus.wavelet` says why the scale matters).
* Transforms are orthonormal with ``mode="periodization"`` in the PyWavelets
  reference path, so every level exactly halves each side and energy is preserved.
* The fast path is Haar only. A Haar level is a sum and a difference of pixel
  pairs: level 1 is strided sums and differences of even/odd columns, then rows
  (:func:`haar_dwt2`); every level-2 subband the paper's measures need is a fixed
  +-1 pattern over 4 x 4 pixel blocks, applied as two small matrix products over
  the blocks (:func:`block_bands`), one pass per axis instead of one per subband.
  It equals ``pywt.dwt2(g, "haar", mode="periodization")`` to rounding. Images are
  cropped at the bottom and right to a multiple of ``2**levels`` pixels (one row or
  column at most per level); both paths crop the same way so they agree.
* A ``method`` option chooses the path (:func:`resolve_method`): ``"auto"`` the fast
  one for Haar and PyWavelets otherwise, ``"fast"`` and ``"reference"`` one of them.

Subband names follow PyWavelets: level-1 details ``h`` (horizontal: rows
differenced), ``v`` and ``d``; the paper's HL1, LH1, HH1 are the same set.
"""

from __future__ import annotations

import functools
import warnings

import numpy as np
import pywt

from workbench.errors import ConfigError
from workbench.imaging import FloatImage, as_float_image

PYWT_MODE = "periodization"
METHODS = ("auto", "fast", "reference")


_ONE_BITS = int(np.float64(1.0).view(np.uint64))


def unit_float_image(frame: np.ndarray) -> FloatImage:
    """Return :func:`workbench.imaging.as_float_image` of ``frame``, checked in one pass when it is float64.

    Read as unsigned 64-bit integers, the float64 values in [+0, 1] are exactly the bit
    patterns from 0 to that of 1.0, and every other value (negative, -0.0, above 1,
    infinite, NaN) lies above it; so one integer maximum accepts a float64 frame that
    the minimum and maximum of :func:`~workbench.imaging.as_float_image` would accept,
    in one pass instead of two. Any other frame, and one this does not accept, goes
    through ``as_float_image`` itself (its errors, its conversions, -0.0 accepted).

    Parameters
    ----------
    frame : ndarray, shape (H, W)
        A 2-D grey frame of any dtype :func:`~workbench.imaging.as_float_image` takes.

    Returns
    -------
    ndarray of float64, shape (H, W)
        The frame on [0, 1]: ``frame`` itself when it is float64 (no copy).

    Raises
    ------
    InvalidImageError
        As :func:`~workbench.imaging.as_float_image`: NaN or infinite pixels, floats outside [0, 1].

    Examples
    --------
    >>> import numpy as np
    >>> frame = np.array([[0.0, 0.25], [1.0, 0.5]])
    >>> unit_float_image(frame) is frame
    True
    >>> unit_float_image(np.array([[0, 255]], dtype=np.uint8)).tolist()
    [[0.0, 1.0]]
    """
    if frame.dtype == np.float64 and frame.size and int(frame.view(np.uint64).max()) <= _ONE_BITS:
        return frame
    return as_float_image(frame)


def crop_to_levels(g: FloatImage, levels: int) -> FloatImage:
    """Crop ``g`` at the bottom/right so both sides are multiples of ``2**levels``.

    Raises
    ------
    ConfigError
        If the image is smaller than ``2**levels`` on a side.
    """
    block = 2**levels
    h, w = (g.shape[0] // block) * block, (g.shape[1] // block) * block
    if h == 0 or w == 0:
        raise ConfigError(f"image {g.shape} is too small for a {levels}-level wavelet decomposition")
    return g[:h, :w]


def haar_dwt2(g: FloatImage) -> tuple[FloatImage, tuple[FloatImage, FloatImage, FloatImage]]:
    """One level of the orthonormal 2-D Haar DWT by strided slices.

    Parameters
    ----------
    g : ndarray, shape (H, W), H and W even
        Float image.

    Returns
    -------
    (cA, (cH, cV, cD)) : as ``pywt.dwt2(g, "haar")``.
    """
    low, high = _column_pairs(g)
    return (low[0::2] + low[1::2]) * 0.5, _details(low, high)


def haar_details(g: FloatImage) -> tuple[FloatImage, FloatImage, FloatImage]:
    """Return the level-1 detail bands (cH, cV, cD) of :func:`haar_dwt2`, without the approximation."""
    return _details(*_column_pairs(g))


def _column_pairs(g: FloatImage) -> tuple[FloatImage, FloatImage]:
    """Return the sums and differences of even and odd columns."""
    even, odd = g[:, 0::2], g[:, 1::2]
    return even + odd, even - odd


def _details(low: FloatImage, high: FloatImage) -> tuple[FloatImage, FloatImage, FloatImage]:
    """h, v, d from the column sums and differences: differences of row pairs, scaled by 1/2."""
    h = low[0::2] - low[1::2]
    v = high[0::2] + high[1::2]
    d = high[0::2] - high[1::2]
    for band in (h, v, d):
        band *= 0.5
    return h, v, d


# Row/column patterns of the level-2 Haar subbands over 4 x 4 pixel blocks: column 0 is
# the low-pass (sum) pattern, column 1 the high-pass one. They are kept +-1 and the
# orthonormal scale (1/2 per 2-D level) is applied after: with exact +-1 weights a flat
# block gives exact zeros even where the matrix product uses fused multiply-adds.
#: Level 2 of the wavelet packet, same orientation twice: high-pass of the high-pass.
PACKET2_PATTERN = (np.array([[1.0, 1.0], [1.0, -1.0], [1.0, -1.0], [1.0, 1.0]]), 0.25)
#: Level 2 of the pyramid: high-pass of the level-1 low-pass.
PYRAMID2_PATTERN = (np.array([[1.0, 1.0], [1.0, 1.0], [1.0, -1.0], [1.0, -1.0]]), 0.25)


def block_bands(
    g: FloatImage, pattern: tuple[np.ndarray, float]
) -> tuple[FloatImage, FloatImage, FloatImage]:
    """Return the h, v and d bands of a separable Haar block transform of ``g``.

    Parameters
    ----------
    g : ndarray, shape (H, W)
        Float image; H and W multiples of the block size ``B = len(weights)``.
    pattern : (weights, scale)
        ``weights``, shape (B, 2): column 0 the low-pass signs over B pixels, column 1
        the high-pass ones; ``scale`` the orthonormal factor of the 2-D transform.

    Returns
    -------
    (h, v, d) : ndarrays, shape (H / B, W / B)
        High-pass across rows and low-pass along them (``h``), the transpose (``v``),
        high-pass both ways (``d``): PyWavelets' orientation names.
    """
    weights, scale = pattern
    b = weights.shape[0]
    h, w = g.shape
    cols = (np.ascontiguousarray(g).reshape(h * w // b, b) @ weights).reshape(h // b, b, (w // b) * 2)
    both = np.einsum("iaj,ab->ibj", cols, weights).reshape(h // b, 2, w // b, 2)
    both *= scale
    return both[:, 1, :, 0], both[:, 0, :, 1], both[:, 1, :, 1]


@functools.cache  # pywt.wavelist and pywt.Wavelet cost 35 us a call, more than a small frame
def resolve_method(method: str, wavelet: str) -> str:
    """Return the path a ``method`` option takes for ``wavelet``: ``"fast"`` (Haar) or ``"reference"``.

    ``"auto"`` takes the fast path for Haar and PyWavelets otherwise.

    Raises
    ------
    ConfigError
        An unknown method or wavelet, or ``"fast"`` with a wavelet other than Haar.
    """
    if method not in METHODS:
        raise ConfigError(f"unknown wavelet method {method!r}; expected one of {METHODS}")
    is_haar = pywt.Wavelet(checked_wavelet(wavelet)).name == "haar"
    if method == "auto":
        return "fast" if is_haar else "reference"
    if method == "fast" and not is_haar:
        raise ConfigError(f"the fast wavelet path is Haar only; wavelet {wavelet!r} needs method='reference'")
    return method


def checked_wavelet(wavelet: str) -> str:
    """Return ``wavelet`` after checking it is a PyWavelets discrete wavelet name.

    Raises
    ------
    ConfigError
        Not a discrete wavelet of PyWavelets.
    """
    if wavelet not in pywt.wavelist(kind="discrete"):
        raise ConfigError(f"unknown discrete wavelet {wavelet!r}; e.g. 'haar', 'db2', 'sym4'")
    return wavelet


def level1_details(g: FloatImage, *, wavelet: str = "haar", method: str = "auto") -> tuple[FloatImage, ...]:
    """Level-1 detail subbands (h, v, d) of ``g`` (cropped to even size)."""
    g = crop_to_levels(g, 1)
    if resolve_method(method, wavelet) == "fast":
        return haar_details(g)
    return pywt.dwt2(g, wavelet, mode=PYWT_MODE)[1]


def packet_level2_same_orientation(
    g: FloatImage, *, wavelet: str = "haar", method: str = "auto"
) -> tuple[FloatImage, FloatImage, FloatImage]:
    """Return the wavelet-packet level-2 nodes ``hh``, ``vv``, ``dd`` (the paper's HLHL, LHLH, HHHH).

    Each level-1 detail band is decomposed once more and only the child with the
    parent's orientation is kept (Eq. 7). The fast path computes just those three
    children, as 4 x 4 block patterns; the reference path uses ``pywt.dwt2`` on each
    level-1 band.
    """
    g = crop_to_levels(g, 2)
    if resolve_method(method, wavelet) == "fast":
        return block_bands(g, PACKET2_PATTERN)
    h1, v1, d1 = pywt.dwt2(g, wavelet, mode=PYWT_MODE)[1]
    return (
        pywt.dwt2(h1, wavelet, mode=PYWT_MODE)[1][0],
        pywt.dwt2(v1, wavelet, mode=PYWT_MODE)[1][1],
        pywt.dwt2(d1, wavelet, mode=PYWT_MODE)[1][2],
    )


def level2_details(g: FloatImage, *, wavelet: str = "haar", method: str = "auto") -> tuple[FloatImage, ...]:
    """Level-2 detail subbands of the standard (pyramid) DWT: details of LL1."""
    g = crop_to_levels(g, 2)
    if resolve_method(method, wavelet) == "fast":
        return block_bands(g, PYRAMID2_PATTERN)
    return wavedec2(g, wavelet, 2)[1]


def wavedec2(g: FloatImage, wavelet: str, levels: int) -> list:
    """``pywt.wavedec2`` in periodization mode, without its warning for frames too small for ``levels``.

    Below ``(filter length - 1) * 2**levels`` px a side (``pywt.dwt_max_level``) every
    coefficient mixes in the periodised border. The value is still defined, and an
    experiment says so once in its record (:func:`workbench.focus.wavelet.boundary_notes`) rather than a
    warning per frame.
    """
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message="Level value of .* is too high", category=UserWarning)
        return pywt.wavedec2(g, wavelet, mode=PYWT_MODE, level=levels)


def _zeros_like_coeffs(coeffs: list) -> list:
    """Return the coefficients of ``pywt.wavedec2`` with every band set to zero."""
    return [np.zeros_like(coeffs[0])] + [tuple(np.zeros_like(b) for b in lvl) for lvl in coeffs[1:]]


def level1_detail_reconstructions(coeffs: list, wavelet: str) -> list[FloatImage]:
    """Single-branch reconstructions of the three level-1 detail bands (MATLAB ``wrcoef2``)."""
    out = []
    for orientation in range(3):
        z = _zeros_like_coeffs(coeffs)
        finest = list(z[-1])
        finest[orientation] = coeffs[-1][orientation]
        z[-1] = tuple(finest)
        out.append(pywt.waverec2(z, wavelet, mode=PYWT_MODE))
    return out


def approximation_reconstruction(coeffs: list, wavelet: str, level: int) -> FloatImage:
    """Reconstruction of the level-``level`` approximation: details at levels <= level zeroed."""
    n_levels = len(coeffs) - 1
    kept = [coeffs[0]]
    for i, details in enumerate(coeffs[1:], start=1):
        detail_level = n_levels - i + 1
        kept.append(tuple(np.zeros_like(b) for b in details) if detail_level <= level else details)
    return pywt.waverec2(kept, wavelet, mode=PYWT_MODE)
