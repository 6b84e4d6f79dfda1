"""The additive Shannon entropy of wavelet coefficients (Chang & Chien 2018, Eqs. 3-4).

``E(S) = -sum c^2 ln c^2`` over the coefficients ``c`` of a subband, the entropy the
paper's E_THF1 and E_PHF2 add up over three subbands: of whole bands
(:func:`additive_shannon_entropy`, the reference), and the fast Haar paths that compute
the coefficients and their entropy a block of image rows at a time
(:func:`haar_entropy`).
"""

from __future__ import annotations

import threading

import cv2
import numpy as np
from numpy.typing import DTypeLike

from workbench.errors import ConfigError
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


def haar_entropy(g: FloatImage, *, level: int) -> float:
    """Return the entropy of E_THF1's (``level=1``) or E_PHF2's (``level=2``) bands, the fast Haar way.

    Level 1: ``E(h) + E(v) + E(d)`` over the level-1 detail bands, the same coefficients
    as :func:`workbench.focus.wavelet_transforms.haar_details` (the same sums in the same
    order). Level 2: ``E(hh) + E(vv) + E(dd)`` over the level-2 packet nodes of the
    parent's orientation, each a +-1 pattern over 4 x 4 pixel blocks scaled by 1/4
    (``hh`` high-pass twice down the rows and low-pass twice along them, ``vv`` the
    transpose, ``dd`` high-pass twice both ways), PyWavelets' ``WaveletPacket2D`` nodes
    to rounding.

    Neither is ever held whole. A block of rows at a time, each pair of neighbouring
    pixels ``(a, b)`` is read as one complex number ``a + ib``: one complex product by
    ``(1 + i) s`` (``s`` the orthonormal scale) gives ``s (a - b)`` and ``s (a + b)``
    side by side, so the pairs along a row come out of one contiguous operation instead
    of two stride-2 ones, and one complex difference with a conjugate takes the pairs of
    pairs. Level 1 takes the pairs along the rows first, then combines rows; level 2
    combines each group of 4 rows first (whole rows added by OpenCV: ``+ + + +`` and
    ``+ - - +`` down the rows, a quarter of the frame each), then takes the groups of 4
    along those two, so its complex products run on half the pixels. The terms take
    OpenCV's logarithm (within an ulp of numpy's, several times faster). The score
    agrees with :func:`additive_shannon_entropy` of the bands to rounding (1.2e-15
    relative measured, 1e-12 tested).

    Parameters
    ----------
    g : ndarray of float64, shape (H, W)
        Image on [0, 1], its sides multiples of ``2**level``.
    level : {1, 2}
        1 for E_THF1's detail bands, 2 for E_PHF2's packet nodes.

    Returns
    -------
    float
        ``-sum c^2 ln c^2`` over the three bands (nats).

    Raises
    ------
    ConfigError
        A level other than 1 or 2.

    Examples
    --------
    The same sums as the entropy of the bands PyWavelets gives:

    >>> import numpy as np
    >>> import pywt
    >>> g = np.random.default_rng(0).random((32, 48))
    >>> details = pywt.dwt2(g, "haar", mode="periodization")[1]
    >>> packet = pywt.WaveletPacket2D(g, "haar", mode="periodization", maxlevel=2)
    >>> nodes = [packet[node].data for node in ("hh", "vv", "dd")]
    >>> print([round(haar_entropy(g, level=k), 6) for k in (1, 2)])
    [174.654191, 46.199369]
    >>> print([round(sum(additive_shannon_entropy(b) for b in bands), 6) for bands in (details, nodes)])
    [174.654191, 46.199369]
    """
    if level not in _SUM_DIFF:
        raise ConfigError(f"the fast Haar entropy has levels 1 and 2, not level={level!r}")
    g = _pairs_readable(g)
    h, w = g.shape
    block = 2**level
    rows = min(h, max(block, (_BLOCK_PX[level] // max(w, 1)) // block * block))
    # One row of coefficients per ``block`` rows: two bands interleaved, then the third.
    coeffs = workspace(f"level{level} coefficients", (rows // block, 3 * w // block))
    scratch = workspace(f"level{level} scratch", coeffs.shape)
    total = 0.0
    for start in range(0, h, rows):
        rows_in = g[start : start + rows]
        c = coeffs[: rows_in.shape[0] // block]
        if level == 1:
            _level1_coefficients(rows_in, c)
        else:
            _level2_coefficients(rows_in, c)
        total += _term_sum(c, scratch[: c.shape[0]])
    return -total


def _level1_coefficients(rows: np.ndarray, c: np.ndarray) -> None:
    """Fill ``c`` with (d, h) interleaved, then v, from a block of image ``rows`` (an even count)."""
    y = workspace("level1 pairs", (rows.shape[0], rows.shape[1] // 2), np.complex128)
    np.multiply(rows.view(np.complex128), _SUM_DIFF[1], out=y)  # (a - b) / 2 + i (a + b) / 2
    half = y.shape[1]
    pairs_f = y.view(np.float64)  # OpenCV's row operations: twice numpy's speed on these views
    cv2.subtract(pairs_f[0::2], pairs_f[1::2], dst=c[:, : 2 * half])  # d + i h
    np.add(y[0::2].real, y[1::2].real, out=c[:, 2 * half :])  # v


def _level2_coefficients(rows: np.ndarray, c: np.ndarray) -> None:
    """Fill ``c`` with (dd, hh) interleaved, then vv, from a block of image ``rows`` (a multiple of 4).

    Down the rows first: per group of 4 rows r0..r3, ``low = r0 + r1 + r2 + r3`` and
    ``high = r0 - r1 - r2 + r3``; then along each, per 4 pixels a..d, the complex pair
    products give ``(a - b - c + d) / 4 + i (a + b + c + d) / 4``: of ``high``, dd and hh;
    of ``low``, vv (its real part).
    """
    n, w = rows.shape[0] // 4, rows.shape[1]
    groups = rows.reshape(n, 4, w)  # rows r0..r3 of each group as 2-D views (OpenCV reads them as they are)
    outer, low, high = (workspace(f"level2 {name}", (n, w)) for name in ("outer", "low", "high"))
    cv2.add(groups[:, 0], groups[:, 3], dst=outer)
    cv2.add(groups[:, 1], groups[:, 2], dst=high)
    cv2.add(outer, high, dst=low)  # + + + + down the rows
    cv2.subtract(outer, high, dst=high)  # + - - + down the rows
    quarter = w // 4
    c[:, : 2 * quarter] = _quads(high).view(np.float64)  # dd + i hh, interleaved
    c[:, 2 * quarter :] = _quads(low).real  # vv


def _quads(lines: np.ndarray) -> np.ndarray:
    """Return, per 4 pixels a..d along each row of ``lines``, ``(a - b - c + d) / 4 + i (a + b + c + d) / 4``.

    A view of this thread's workspace, overwritten by the next call.
    """
    n, w = lines.shape
    pairs = workspace("level2 pairs", (n, w // 2), np.complex128)
    np.multiply(lines.view(np.complex128), _SUM_DIFF[2], out=pairs)  # (a - b) / 4 + i (a + b) / 4
    quads = workspace("level2 quads", (n, w // 4), np.complex128)
    np.conjugate(pairs[:, 1::2], out=quads)
    np.subtract(pairs[:, 0::2], quads, out=quads)
    return quads


# Each pixel pair (a, b) read as a + ib, times these: the pair's difference and sum at once,
# with the orthonormal scale of the transform (1/2 per 2-D level), exact as a power of two.
_SUM_DIFF = {1: 0.5 + 0.5j, 2: 0.25 + 0.25j}
# Pixels per block of rows of the fast paths, by level. Fewer, larger blocks cost fewer
# numpy calls (several microseconds each); these keep a block's temporaries within the
# 512 KB L2 cache of a small core (measured on a 640 x 480 frame: 3 to 5 blocks ran fastest).
_BLOCK_PX = {1: 65536, 2: 131072}


_WORKSPACE = threading.local()


def workspace(name: str, shape: tuple[int, ...], dtype: DTypeLike = np.float64) -> np.ndarray:
    """Return this thread's scratch array ``name`` of ``shape`` and ``dtype``, kept from call to call.

    The fast paths fill scratch arrays a block of rows at a time, so their size is bounded
    (a block is a fixed number of pixels, whatever the frame). Kept between calls, they are
    pages already mapped: a fresh array of more than 128 KB is new pages on every call
    (glibc maps them), and faulting those in cost more than the whole transform (measured
    3.9 against 1.8 ms for E_THF1 of a 640 x 480 frame scored between other work). One
    array per name and thread: the contents do not outlive the call that fills them.

    Parameters
    ----------
    name : str
        Which scratch array (one per use in the fast paths).
    shape : tuple of int
        Its shape; a different shape replaces the kept array.
    dtype : dtype, optional
        Its dtype; default float64.

    Returns
    -------
    ndarray
        Uninitialised contents (whatever the last call left).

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
