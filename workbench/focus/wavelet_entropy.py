"""The additive Shannon entropy of wavelet coefficients (Chang & Chien 2018, Eqs. 3-4).

``E(S) = -sum c^2 ln c^2`` over the coefficients ``c`` of a subband, the entropy the
paper's E_THF1 and E_PHF2 add up over three subbands: of whole bands
(:func:`additive_shannon_entropy`, the reference), and the fast Haar paths that compute
the coefficients and their entropy a block of image rows at a time
(:func:`haar_detail_entropy`, :func:`haar_packet_entropy`).
"""

from __future__ import annotations

import threading

import cv2
import numpy as np
from numpy.typing import DTypeLike

from workbench.imaging import FloatImage

_TINY = np.finfo(np.float64).tiny
# Coefficients per block of the entropy sum: 64 KB of float64, small enough for the
# temporaries to stay in cache and be reused from the allocator's free list. Whole-band
# temporaries (0.6-1.8 MB each) are fresh pages on every call, and faulting them in costs
# more than the logarithm itself (measured 8 ms against 0.7 ms for 230,400 coefficients).
_CHUNK = 8192


def additive_shannon_entropy(coefficients: FloatImage) -> float:
    """Non-normalised additive Shannon entropy, Eq. 3-4: ``-sum c^2 ln(c^2)`` over ``c != 0``.

    ``c^2`` is floored at the smallest normal float64 (2.2e-308) inside the logarithm,
    so zeros contribute 0 without a mask; a subnormal ``c^2`` then contributes at most
    1.6e-305 instead of its own (smaller) term. The sum runs over blocks of rows of
    about 8192 coefficients (see ``_CHUNK``); views need not be contiguous.
    """
    c = np.asarray(coefficients, dtype=np.float64)
    if c.ndim != 2:
        c = c.reshape(1, -1) if c.ndim < 2 else c.reshape(-1, c.shape[-1])
    n_rows, n_cols = c.shape
    if c.size == 0:
        return 0.0
    step = max(1, _CHUNK // max(n_cols, 1))
    square = np.empty((min(step, n_rows), n_cols))
    log = np.empty_like(square)
    total = 0.0
    for start in range(0, n_rows, step):
        block = c[start : start + step]
        sq, lg = square[: block.shape[0]], log[: block.shape[0]]
        np.square(block, out=sq)
        np.maximum(sq, _TINY, out=lg)
        np.log(lg, out=lg)
        total += float(np.vdot(sq, lg))
    return -total


def haar_detail_entropy(g: FloatImage) -> float:
    """E_THF1's sum ``E(h) + E(v) + E(d)`` over the level-1 Haar details of a float image.

    The fast path of E_THF1: the same coefficients as
    :func:`workbench.focus.wavelet_transforms.haar_details` (the same sums in the same
    order), never held whole. A block of rows at a time, each pair of neighbouring pixels
    ``(a, b)`` is read as one complex number ``a + ib``; one complex product by
    ``(1 + i) / 2`` gives ``(a - b) / 2`` and ``(a + b) / 2`` side by side, so the column
    pairs come out of one contiguous operation instead of two stride-2 ones. Row pairs of
    that are then plain contiguous sums and differences. The entropy terms take OpenCV's
    logarithm (within an ulp of numpy's, several times faster); the score agrees with
    :func:`additive_shannon_entropy` of each band to rounding (1e-15 relative measured,
    1e-12 tested).

    Parameters
    ----------
    g : ndarray of float64, shape (H, W), H and W even
        Image on [0, 1].

    Returns
    -------
    float
        ``-sum c^2 ln c^2`` over the three level-1 detail bands (nats).

    Examples
    --------
    The same sum as the entropy of each band PyWavelets gives:

    >>> import numpy as np
    >>> import pywt
    >>> g = np.random.default_rng(0).random((32, 48))
    >>> bands = pywt.dwt2(g, "haar", mode="periodization")[1]
    >>> reference = sum(additive_shannon_entropy(b) for b in bands)
    >>> print(f"{haar_detail_entropy(g):.6f} {reference:.6f}")
    174.654191 174.654191
    """
    g = _pairs_readable(g)
    h, w = g.shape
    rows = _block_rows(h, w, pixels=_LEVEL1_BLOCK_PX, multiple=2)
    half = w // 2
    pairs = workspace("level1 pairs", (rows, half), np.complex128)
    # One row of coefficients per row pair: (d, h) interleaved, then v.
    coeffs = workspace("level1 coefficients", (rows // 2, 3 * half))
    vertical = coeffs[:, 2 * half :]
    scratch = workspace("level1 scratch", coeffs.shape)
    total = 0.0
    for start in range(0, h, rows):
        block = g[start : start + rows]
        n = block.shape[0]
        k = n // 2
        y = pairs[:n]
        np.multiply(block.view(np.complex128), _HALF_SUM_DIFF, out=y)  # (a - b)/2 + i (a + b)/2
        rows_f = y.view(np.float64)  # OpenCV's row operations: twice numpy's speed on these views
        cv2.subtract(rows_f[0::2], rows_f[1::2], dst=coeffs[:k, : 2 * half])  # d + i h
        np.add(y[0::2].real, y[1::2].real, out=vertical[:k])  # v
        total += _term_sum(coeffs[:k], scratch[:k])
    return -total


def haar_packet_entropy(g: FloatImage) -> float:
    """E_PHF2's sum ``E(hh) + E(vv) + E(dd)`` over the level-2 Haar packet nodes of a float image.

    The fast path of E_PHF2. Each node is a +-1 pattern over 4 x 4 pixel blocks, scaled by
    1/4: ``hh`` high-pass twice down the rows and low-pass twice along them, ``vv`` the
    transpose, ``dd`` high-pass twice both ways. A block of rows at a time, the pixel pairs
    are read as complex numbers as in :func:`haar_detail_entropy` (one product gives the
    pair sums and differences), the pairs of pairs along a row come from one complex
    difference with a conjugate, and the four rows of each block are combined with
    contiguous row operations. The coefficients equal
    ``pywt.WaveletPacket2D(g, "haar", mode="periodization")`` nodes ``hh``, ``vv``,
    ``dd`` to rounding, and the score agrees with :func:`additive_shannon_entropy` of
    them to 1e-15 relative (1e-12 tested).

    Parameters
    ----------
    g : ndarray of float64, shape (H, W), H and W multiples of 4
        Image on [0, 1].

    Returns
    -------
    float
        ``-sum c^2 ln c^2`` over the three level-2 packet nodes (nats).

    Examples
    --------
    The same sum as the entropy of the three PyWavelets packet nodes:

    >>> import numpy as np
    >>> import pywt
    >>> g = np.random.default_rng(0).random((32, 48))
    >>> packet = pywt.WaveletPacket2D(g, "haar", mode="periodization", maxlevel=2)
    >>> reference = sum(additive_shannon_entropy(packet[node].data) for node in ("hh", "vv", "dd"))
    >>> print(f"{haar_packet_entropy(g):.6f} {reference:.6f}")
    46.199369 46.199369
    """
    g = _pairs_readable(g)
    h, w = g.shape
    rows = _block_rows(h, w, pixels=_LEVEL2_BLOCK_PX, multiple=4)
    quarter = w // 4
    pairs = workspace("level2 pairs", (rows, w // 2), np.complex128)
    quads = workspace("level2 quads", (rows, quarter), np.complex128)  # per 4 pixels along the row
    # One row of coefficients per 4 rows: (dd, hh) interleaved, then vv.
    coeffs = workspace("level2 coefficients", (rows // 4, 3 * quarter))
    vertical = coeffs[:, 2 * quarter :]
    lower = workspace("level2 lower", (rows // 4, 2 * quarter))
    lower_sum = workspace("level2 lower sum", (rows // 4, quarter))
    scratch = workspace("level2 scratch", coeffs.shape)
    total = 0.0
    for start in range(0, h, rows):
        block = g[start : start + rows]
        n = block.shape[0]
        k = n // 4
        y = pairs[:n]
        np.multiply(block.view(np.complex128), _QUARTER_SUM_DIFF, out=y)  # pair (a - b)/4 + i (a + b)/4
        q = quads[:n]
        np.conjugate(y[:, 1::2], out=q)
        np.subtract(y[:, 0::2], q, out=q)  # per 4 pixels a..d: (a - b - c + d) / 4 + i (a + b + c + d) / 4
        qf, dh, low = q.view(np.float64), coeffs[:k, : 2 * quarter], lower[:k]
        cv2.subtract(qf[0::4], qf[1::4], dst=dh)
        cv2.subtract(qf[2::4], qf[3::4], dst=low)
        cv2.subtract(dh, low, dst=dh)  # the same pattern down the rows: dd + i hh
        v, v_low = vertical[:k], lower_sum[:k]
        np.add(q[0::4].real, q[1::4].real, out=v)
        np.add(q[2::4].real, q[3::4].real, out=v_low)
        v += v_low  # low-pass down the rows of the row-high-pass: vv
        total += _term_sum(coeffs[:k], scratch[:k])
    return -total


# Each pixel pair (a, b) read as a + ib, times these: the pair's difference and sum at once,
# with the orthonormal scale of the transform (1/2 per 2-D level), exact as a power of two.
_HALF_SUM_DIFF = 0.5 + 0.5j
_QUARTER_SUM_DIFF = 0.25 + 0.25j
# Pixels per block of rows of the fast paths. Fewer, larger blocks cost fewer numpy calls
# (several microseconds each); these keep a block's temporaries within the 512 KB L2 cache
# of a small core (measured on a 640 x 480 frame: 3 to 5 blocks ran fastest).
_LEVEL1_BLOCK_PX = 65536
_LEVEL2_BLOCK_PX = 131072


_WORKSPACE = threading.local()


def workspace(name: str, shape: tuple[int, ...], dtype: DTypeLike = np.float64) -> np.ndarray:
    """Return this thread's scratch array ``name`` of ``shape`` and ``dtype``, kept from call to call.

    The fast paths fill scratch arrays a block of rows at a time, so their size is bounded
    (a block is a fixed number of pixels, whatever the frame). Kept between calls, they are
    pages already mapped: a fresh array of more than 128 KB is new pages on every call
    (glibc maps them), and faulting those in cost more than the whole transform (measured
    3.9 against 1.8 ms for E_THF1 of a 640 x 480 frame scored between other work). One
    array per name and thread: the contents do not outlive the call that fills them.

    Examples
    --------
    >>> a = workspace("example", (2, 3))
    >>> a is workspace("example", (2, 3)), a.shape
    (True, (2, 3))
    """
    arrays: dict[str, np.ndarray] = _WORKSPACE.__dict__.setdefault("arrays", {})
    array = arrays.get(name)
    if array is None or array.shape != shape or array.dtype != dtype:
        array = arrays[name] = np.empty(shape, dtype=dtype)
    return array


def _pairs_readable(g: FloatImage) -> FloatImage:
    """Return ``g`` as float64 whose rows can be read as complex pixel pairs (a copy only if they cannot)."""
    if g.dtype != np.float64 or g.strides[1] != g.itemsize:
        return np.ascontiguousarray(g, dtype=np.float64)
    return g


def _block_rows(h: int, w: int, *, pixels: int, multiple: int) -> int:
    """Rows per block: about ``pixels`` pixels of a ``w``-wide image, a multiple of ``multiple``, <= ``h``."""
    rows = max(multiple, (pixels // max(w, 1)) // multiple * multiple)
    return min(rows, h)


def _term_sum(c: np.ndarray, scratch: np.ndarray) -> float:
    """``sum c^2 ln c^2`` over a contiguous block of coefficients; ``scratch`` is as large and is overwritten.

    ``c`` is overwritten with ``c^2``. ``c^2`` is floored at the smallest normal float64
    inside the logarithm, as in :func:`additive_shannon_entropy`.
    """
    np.square(c, out=c)
    np.maximum(c, _TINY, out=scratch)
    cv2.log(scratch, scratch)
    np.multiply(c, scratch, out=scratch)
    return float(scratch.sum())
