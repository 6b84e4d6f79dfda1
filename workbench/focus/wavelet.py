"""Wavelet focus measures: the paper's wavelet entropies and the wavelet measures it compares.

The paper's E_THF1 (Eq. 6) and E_PHF2 (Eq. 7), M_w, M1, M2 and M3; Pertuz et al. 2013's
WAVS, WAVV and WAVR; and two ablations of the entropies. The transforms they stand on
are in :mod:`workbench.focus.wavelet_transforms` (a fast Haar path and the PyWavelets
reference), the additive entropy of Eq. 4 in :mod:`workbench.focus.wavelet_entropy`
and the exact path for 8-bit frames in :mod:`workbench.focus.wavelet_uint8`; their
names are also importable from here.

Conventions
-----------
* Images are float64 in [0, 1]. The wavelet entropies are only monotone in
  sharpness on that scale: the additive entropy ``-c^2 ln c^2`` (Chang & Chien 2018,
  Eq. 4) rises with ``|c|`` only for ``c^2 < 1/e``, and on a 0-255 scale the curve inverts.
* ``method="auto"`` (the default) takes the fast Haar path for Haar and PyWavelets
  otherwise, and for a uint8 frame with Haar the exact 8-bit path of E_THF1 and E_PHF2;
  ``method="fast"`` always takes the float Haar path and ``method="reference"``
  PyWavelets, so the paths can be compared on any input.
* Mother wavelet: the paper writes "Haar function, i.e. db2". In PyWavelets Haar
  is ``db1`` (2 taps) and ``db2`` is the 4-tap Daubechies wavelet. The default is
  Haar (the paper's name, and the only one with an exact fast path); ``db2`` is a
  parameter value for a sensitivity run.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable

import numpy as np
import pywt
from numpy.typing import ArrayLike

from workbench.focus.registry import MeasureT, focus_measure
from workbench.focus.wavelet_entropy import additive_shannon_entropy, haar_entropy
from workbench.focus.wavelet_transforms import (
    METHODS,
    PACKET2_PATTERN,
    PYRAMID2_PATTERN,
    PYWT_MODE,
    approximation_reconstruction,
    block_bands,
    checked_wavelet,
    crop_to_levels,
    haar_details,
    haar_dwt2,
    level1_detail_reconstructions,
    level1_details,
    level2_details,
    packet_level2_same_orientation,
    resolve_method,
    unit_float_image,
    wavedec2,
)
from workbench.focus.wavelet_uint8 import (
    coefficient_counts,
    integer_haar_details,
    integer_packet_level2,
    integer_packet_nodes,
    takes_integer_path,
    uint8_band_entropy,
)
from workbench.imaging import FloatImage, as_float_image, checked_image

__all__ = [
    "LEVELS",
    "METHODS",
    "PACKET2_PATTERN",
    "PYRAMID2_PATTERN",
    "PYWT_MODE",
    "additive_shannon_entropy",
    "approximation_reconstruction",
    "block_bands",
    "boundary_notes",
    "checked_wavelet",
    "coefficient_counts",
    "crop_to_levels",
    "e_phf2",
    "e_thf1",
    "haar_details",
    "haar_dwt2",
    "haar_entropy",
    "integer_haar_details",
    "integer_packet_level2",
    "integer_packet_nodes",
    "level1_detail_reconstructions",
    "level1_details",
    "level2_details",
    "m1",
    "m2",
    "m3",
    "m_w",
    "packet_level2_same_orientation",
    "phf2_energy",
    "resolve_method",
    "takes_integer_path",
    "thf1_energy",
    "uint8_band_entropy",
    "wavedec2",
    "wavelet_ratio",
    "wavr",
    "wavs",
    "wavv",
]


# --- the paper's measures -------------------------------------------------------------


@focus_measure(
    "e_thf1", label="E_THF1", family="wavelet", source="Chang & Chien 2018, Eq. 6", takes_uint8=True
)
def e_thf1(image: ArrayLike, *, wavelet: str = "haar", method: str = "auto") -> float:
    """Total-high-frequency wavelet entropy at level 1 (Chang & Chien 2018, Eq. 6).

    ``E(HL1) + E(LH1) + E(HH1)`` with ``E`` the additive entropy of Eq. 4; LL1 is dropped.

    Parameters
    ----------
    image : array_like, shape (H, W)
        Grey image, uint8, uint16 or float in [0, 1]; cropped to even sides for the one
        DWT level. With Haar and ``method="auto"`` a uint8 frame is scored on its own 256
        levels (exact integer sums).
    wavelet : str, optional
        Mother wavelet, a PyWavelets name. Default ``"haar"``, the paper's "Haar function";
        ``"db2"`` (4 taps) for a sensitivity run.
    method : {"auto", "fast", "reference"}, optional
        ``"auto"`` (default): the exact 8-bit path for a uint8 frame with Haar, the float
        Haar path for other Haar input, PyWavelets for any other wavelet. ``"fast"`` forces
        the float Haar path, ``"reference"`` PyWavelets; all agree to rounding.

    Returns
    -------
    float
        ``-sum c^2 ln c^2`` over HL1, LH1 and HH1 (nats, coefficients in [0, 1] grey
        units), >= 0; 0 for a flat image.

    References
    ----------
    .. [1] R.-J. Chang and Y.-C. Chien, "Polymer Microgripper with Autofocusing and
       Visual Tracking Operations to Grip Particle Moving in Liquid", Actuators 7(2):27,
       2018, Eq. 6, with the additive entropy of Eq. 4.

    Examples
    --------
    A random 8-bit frame; the same value from its float copy on [0, 1]:

    >>> import numpy as np
    >>> from workbench.focus import e_thf1
    >>> frame = np.random.default_rng(0).integers(0, 256, (32, 32), dtype=np.uint8)
    >>> print(f"{e_thf1(frame):.4g} {e_thf1(frame / 255.0):.4g}")  # the same on 0-255 and [0, 1]
    121.2 121.2
    """
    frame = checked_image(image)
    if takes_integer_path(frame, wavelet, method):  # integer level-1 sums and a table of terms
        return uint8_band_entropy(integer_haar_details(crop_to_levels(frame, 1)), level=1)
    g = unit_float_image(frame)  # the entry check, one pass for a float64 frame
    if resolve_method(method, wavelet) == "fast":
        return haar_entropy(crop_to_levels(g, 1), level=1)
    return sum(additive_shannon_entropy(b) for b in level1_details(g, wavelet=wavelet, method=method))


@focus_measure(
    "e_phf2", label="E_PHF2", family="wavelet", source="Chang & Chien 2018, Eq. 7", takes_uint8=True
)
def e_phf2(image: ArrayLike, *, wavelet: str = "haar", method: str = "auto") -> float:
    """Partial-high-frequency wavelet-packet entropy at level 2 (Chang & Chien 2018, Eq. 7).

    ``E(HLHL) + E(LHLH) + E(HHHH)``: each level-1 detail band decomposed once more,
    keeping the child of the same orientation (PyWavelets packet nodes ``hh``,
    ``vv``, ``dd``).

    Parameters
    ----------
    image : array_like, shape (H, W)
        Grey image, uint8, uint16 or float in [0, 1], cropped to sides that are multiples
        of 4 (two levels); with Haar and ``method="auto"`` a uint8 frame takes integer packet
        sums on its own levels.
    wavelet : str, optional
        Mother wavelet of both packet levels (PyWavelets name); default ``"haar"``.
    method : {"auto", "fast", "reference"}, optional
        Which transform computes the three level-2 nodes: ``"fast"`` Haar sums of 4 x 4
        blocks, ``"reference"`` ``pywt.dwt2`` on each level-1 band; ``"auto"`` (default) the
        8-bit table for uint8 with Haar, else the fast path for Haar, else PyWavelets.

    Returns
    -------
    float
        Additive entropy of HLHL, LHLH and HHHH (nats); 0 for a flat image. A level-2
        coefficient above 1 in size, which a [0, 1] image can reach, adds a negative term.

    References
    ----------
    .. [1] R.-J. Chang and Y.-C. Chien, "Polymer Microgripper with Autofocusing and
       Visual Tracking Operations to Grip Particle Moving in Liquid", Actuators 7(2):27,
       2018, Eq. 7.

    Examples
    --------
    Bars two pixels wide have no level-1 detail, so no level-2 packet of it; texture has both:

    >>> import numpy as np
    >>> from workbench.focus import e_phf2
    >>> stripes = np.tile(np.uint8([0, 0, 255, 255]), (16, 4))  # vertical bars 2 px wide
    >>> texture = np.random.default_rng(0).random((32, 32))
    >>> print(f"{e_phf2(stripes):.4g}, texture {e_phf2(texture):.4g}")
    0, texture 26
    """
    frame = checked_image(image)
    if takes_integer_path(frame, wavelet, method):  # integer packet sums and a table of terms
        nodes = integer_packet_nodes(crop_to_levels(frame, 2))
        return uint8_band_entropy((nodes.reshape(-1, nodes.shape[2]),), level=2)  # one histogram of the three
    g = unit_float_image(frame)  # the entry check, one pass for a float64 frame
    if resolve_method(method, wavelet) == "fast":
        return haar_entropy(crop_to_levels(g, 2), level=2)
    bands = packet_level2_same_orientation(g, wavelet=wavelet, method=method)
    return sum(additive_shannon_entropy(b) for b in bands)


# --- ablations of the paper's entropies ---------------------------------------------


def _band_energy(bands: Iterable[FloatImage]) -> float:
    """``sum c^2`` over the coefficients of ``bands`` (the energy the ablations keep)."""
    return float(sum(np.vdot(b, b) for b in bands))


def _band_abs_sum(bands: Iterable[FloatImage]) -> float:
    """``sum |c|`` over the coefficients of ``bands`` (M1, and WAVS before its mean)."""
    return float(sum(np.sum(np.abs(b)) for b in bands))


def _entropy_ablation(name: str, *, label: str, equation: str) -> Callable[[MeasureT], MeasureT]:
    """Register an ablation of the paper's entropy of ``equation``: its subbands summed as energy."""
    source = f"ablation of Chang & Chien 2018, {equation} (sum of c^2, not of -c^2 ln c^2)"
    return focus_measure(name, label=label, family="wavelet", source=source)


@_entropy_ablation("thf1_energy", label="THF1 energy", equation="Eq. 6")
def thf1_energy(image: ArrayLike, *, wavelet: str = "haar", method: str = "auto") -> float:
    """Energy of the level-1 detail bands, ``sum c^2`` over HL1, LH1 and HH1.

    E_THF1 (Eq. 6) without the entropy's weight: each ``c^2`` counts as itself rather
    than as ``-c^2 ln c^2``. Scored beside E_THF1 (``focus=ablation``) it shows what the
    entropy does to the focus curve.

    Parameters
    ----------
    image : array_like, shape (H, W)
        Grey image (uint8, uint16 or float in [0, 1]), as float64 on [0, 1].
    wavelet : str, optional
        PyWavelets name of the level-1 wavelet, as for :func:`e_thf1`; default ``"haar"``.
    method : {"auto", "fast", "reference"}, optional
        The level-1 DWT's path: float Haar (``"fast"``), PyWavelets (``"reference"``) or,
        by default, the first for Haar; no exact 8-bit path here.

    Returns
    -------
    float
        ``sum c^2`` of the three level-1 detail bands (squared [0, 1] grey units);
        larger is sharper, 0 for a flat image.

    References
    ----------
    .. [1] R.-J. Chang and Y.-C. Chien, "Polymer Microgripper with Autofocusing and
       Visual Tracking Operations to Grip Particle Moving in Liquid", Actuators 7(2):27,
       2018, Eq. 6 (the measure this ablates).

    Examples
    --------
    A one-pixel checkerboard has all its detail in HH1:

    >>> import numpy as np
    >>> from workbench.focus import thf1_energy
    >>> board = np.indices((8, 8)).sum(axis=0) % 2 * 1.0  # a one-pixel checkerboard
    >>> print(thf1_energy(board))  # all its energy in HH1: 16 coefficients of 1
    16.0
    """
    g = as_float_image(image)
    return _band_energy(level1_details(g, wavelet=wavelet, method=method))


@_entropy_ablation("phf2_energy", label="PHF2 energy", equation="Eq. 7")
def phf2_energy(image: ArrayLike, *, wavelet: str = "haar", method: str = "auto") -> float:
    """Energy of the wavelet-packet level-2 nodes of E_PHF2, ``sum c^2`` over HLHL, LHLH and HHHH.

    E_PHF2 (Eq. 7) without the entropy's weight (see :func:`thf1_energy`).

    Parameters
    ----------
    image : array_like, shape (H, W)
        Grey image of any of the supported dtypes (uint8, uint16, float in [0, 1]).
    wavelet : str, optional
        Packet wavelet (PyWavelets name); default ``"haar"``.
    method : {"auto", "fast", "reference"}, optional
        Path of the two packet levels, as for :func:`e_phf2` without its uint8 table.

    Returns
    -------
    float
        ``sum c^2`` over the three level-2 packet nodes, squared [0, 1] grey units;
        0 for a flat image.

    References
    ----------
    .. [1] R.-J. Chang and Y.-C. Chien, "Polymer Microgripper with Autofocusing and
       Visual Tracking Operations to Grip Particle Moving in Liquid", Actuators 7(2):27,
       2018, Eq. 7, the entropy of the same three nodes that this ablates.

    Examples
    --------
    Bars whose level-1 detail changes sign every 2 px, which the level-2 nodes keep:

    >>> import numpy as np
    >>> from workbench.focus import phf2_energy
    >>> bars = np.tile([0.0, 1.0, 1.0, 0.0], (16, 4))
    >>> print(phf2_energy(bars))
    64.0
    """
    g = as_float_image(image)
    return _band_energy(packet_level2_same_orientation(g, wavelet=wavelet, method=method))


@focus_measure(
    "m_w", label="M_w", family="wavelet", source="Xie, Rong & Sun 2007; Pertuz et al. 2013 WAVR form"
)
def m_w(image: ArrayLike, *, wavelet: str = "haar", method: str = "auto") -> float:
    """Ratio of high- to low-frequency wavelet content (Xie, Rong, Sun 2007).

    Reading taken: Pertuz et al. 2013's WAVR form on a 3-level decomposition,
    ``mean(H1^2 + V1^2 + D1^2) / mean(|A1| + |A2| + |A3|)`` where ``H1, V1, D1`` are
    the single-branch reconstructions of the level-1 details and ``A_k`` of the
    level-k approximations, all at image size.

    For Haar the fast path uses two exact identities: single-branch reconstruction
    is an isometry, so ``sum(H1^2 + V1^2 + D1^2)`` is the level-1 detail energy;
    and a Haar approximation reconstruction is a 2^k x 2^k block mean, so for
    ``g >= 0`` each ``mean|A_k|`` is the image mean. Black image: 0 (defined).

    Parameters
    ----------
    image : array_like, shape (H, W)
        Grey image (uint8, uint16 or float in [0, 1]; ``g`` on [0, 1]), cropped to multiples of 8 px for the
        three levels.
    wavelet : str, optional
        Mother wavelet of the 3-level decomposition (PyWavelets name); default ``"haar"``.
    method : {"auto", "fast", "reference"}, optional
        ``"fast"``: the two Haar identities above; ``"reference"``: PyWavelets'
        ``wavedec2`` and single-branch ``waverec2`` reconstructions; ``"auto"`` (default) the first for
        Haar.

    Returns
    -------
    float
        High- over low-frequency content ([0, 1] grey units: a mean square over a mean
        absolute value); larger is sharper.

    References
    ----------
    .. [1] H. Xie, W. Rong and L. Sun, "Construction and evaluation of a wavelet-based
       focus measure for microscopy imaging", Microsc. Res. Tech. 70:987, 2007.
    .. [2] S. Pertuz, D. Puig and M. A. Garcia, "Analysis of focus measure operators for
       shape-from-focus", Pattern Recognit. 46:1415, 2013 (the WAVR form).
    .. [3] R.-J. Chang and Y.-C. Chien, "Polymer Microgripper with Autofocusing and
       Visual Tracking Operations to Grip Particle Moving in Liquid", Actuators 7(2):27,
       2018, Section 3.2: M_w, one of the four wavelet measures set against E_THF1 and E_PHF2.

    Examples
    --------
    A flat grey image, and a black one:

    >>> import numpy as np
    >>> from workbench.focus import m_w
    >>> grey = np.full((16, 16), 0.5)
    >>> print(m_w(grey), m_w(np.zeros((16, 16))))  # no detail; a black image is defined as 0
    0.0 0.0
    """
    return wavelet_ratio(as_float_image(image), wavelet, method)


def wavelet_ratio(g: FloatImage, wavelet: str, method: str) -> float:
    """Return the ratio of :func:`m_w` and :func:`wavr` on a float image in [0, 1] (cropped to 3 levels)."""
    g = crop_to_levels(g, 3)
    if resolve_method(method, wavelet) == "fast":
        high = sum(float(np.sum(np.square(b))) for b in haar_details(g)) / g.size
        low = 3.0 * float(np.mean(g))
    else:
        coeffs = wavedec2(g, wavelet, 3)
        high = float(np.mean(sum(np.square(r) for r in level1_detail_reconstructions(coeffs, wavelet))))
        low = float(np.mean(sum(np.abs(approximation_reconstruction(coeffs, wavelet, k)) for k in (1, 2, 3))))
    return high / low if low > 0.0 else 0.0


#: Decomposition levels of every wavelet measure; each crops a frame's sides to multiples of
#: ``2**levels`` (:func:`crop_to_levels`; :mod:`workbench.focus.crops` says so in a note).
LEVELS = {
    "e_thf1": 1,
    "thf1_energy": 1,
    "m1": 1,
    "m2": 1,
    "wavs": 1,
    "wavv": 1,
    "e_phf2": 2,
    "phf2_energy": 2,
    "m3": 2,
    "m_w": 3,
    "wavr": 3,
}

#: The multi-level measures through PyWavelets whose wavelet is an option: (option, default wavelet).
_MULTILEVEL = {
    "m_w": ("wavelet", "haar"),
    "m3": ("wavelet", "haar"),
    "wavr": ("mother_wavelet", "db6"),
}


def boundary_notes(frame_shape: tuple[int, int], options: dict[str, dict[str, object]]) -> list[str]:
    """One note per measure of ``options`` whose decomposition is deeper than frames of ``frame_shape`` allow.

    ``options`` maps each scored measure to its keyword options (the wavelet chosen).
    Haar never needs one: its filter has length 2.
    """
    notes = []
    for name, opts in options.items():
        if name not in _MULTILEVEL:
            continue
        (key, default), levels = _MULTILEVEL[name], LEVELS[name]
        wavelet = pywt.Wavelet(checked_wavelet(str(opts.get(key, default))))
        deepest = pywt.dwt_max_level(min(frame_shape), wavelet.dec_len)
        if deepest < levels:
            notes.append(
                f"{name}: {levels} {wavelet.name} levels on {frame_shape[0]} x {frame_shape[1]} px frames, "
                f"deeper than the {deepest} they allow: its coefficients mix in the periodised border"
            )
    return notes


@focus_measure("m1", label="M1", family="wavelet", source="Yang & Nelson 2003; W1 of Sun et al. 2004")
def m1(image: ArrayLike, *, wavelet: str = "haar", method: str = "auto") -> float:
    """Sum of absolute level-1 detail coefficients (HL1, LH1, HH1). Flat image: 0.

    Parameters
    ----------
    image : array_like, shape (H, W)
        Grey image: uint8, uint16 or float in [0, 1] (float64 on [0, 1] inside).
    wavelet : str, optional
        Wavelet of the single DWT level (PyWavelets name); default ``"haar"``.
    method : {"auto", "fast", "reference"}, optional
        Float Haar path or PyWavelets for the level-1 details, chosen as in
        :func:`thf1_energy`.

    Returns
    -------
    float
        ``sum |c|`` over HL1, LH1 and HH1, [0, 1] grey units; 0 for a flat image.

    References
    ----------
    .. [1] G. Yang and B. J. Nelson, "Wavelet-based autofocusing and unsupervised
       segmentation of microscopic images", Proc. IEEE/RSJ IROS 2003, p. 2143: the sum of
       absolute detail coefficients.
    .. [2] Y. Sun, S. Duthaler and B. J. Nelson, "Autofocusing in computer microscopy:
       selecting the optimal focus algorithm", Microsc. Res. Tech. 65:139, 2004 (W1).
    .. [3] R.-J. Chang and Y.-C. Chien, "Polymer Microgripper with Autofocusing and
       Visual Tracking Operations to Grip Particle Moving in Liquid", Actuators 7(2):27,
       2018, Section 3.2 (M1).

    Examples
    --------
    A step between two columns:

    >>> import numpy as np
    >>> from workbench.focus import m1
    >>> edge = np.kron([[0.0, 1.0]], np.ones((8, 3)))  # a step between columns 2 and 3
    >>> print(m1(edge))  # four 2 x 2 blocks straddle it, each a detail of 1
    4.0
    """
    g = as_float_image(image)
    return _band_abs_sum(level1_details(g, wavelet=wavelet, method=method))


def _band_variance_sum(bands: tuple[FloatImage, ...], n_pixels: int) -> float:
    """``(1 / n_pixels) * sum_b sum (|W_b| - mean|W_b|)^2``: the M2/W2 form."""
    total = 0.0
    for b in bands:
        a = np.abs(b)
        total += float(np.sum(np.square(a - a.mean())))
    return total / n_pixels


@focus_measure("m2", label="M2", family="wavelet", source="Yang & Nelson 2003; W2 of Sun et al. 2004")
def m2(image: ArrayLike, *, wavelet: str = "haar", method: str = "auto") -> float:
    """Variance form on level-1 details: ``(1/(H W)) sum_b sum (|W_b| - mean|W_b|)^2``.

    ``H W`` is the size of the (even-cropped) image, not of the band.

    Parameters
    ----------
    image : array_like, shape (H, W)
        Grey image, any of uint8, uint16 or float in [0, 1]; its sides are cropped to even.
    wavelet : str, optional
        The level-1 wavelet, a PyWavelets name (default Haar).
    method : {"auto", "fast", "reference"}, optional
        Path of the level-1 DWT (see :func:`m1`); the paths agree to rounding.

    Returns
    -------
    float
        Summed band variances per image pixel (squared [0, 1] grey units); 0 when flat.

    References
    ----------
    .. [1] G. Yang and B. J. Nelson, "Wavelet-based autofocusing and unsupervised
       segmentation of microscopic images", Proc. IEEE/RSJ IROS 2003, p. 2143 (the variance form).
    .. [2] Y. Sun, S. Duthaler and B. J. Nelson, "Autofocusing in computer microscopy:
       selecting the optimal focus algorithm", Microsc. Res. Tech. 65:139, 2004 (W2).
    .. [3] R.-J. Chang and Y.-C. Chien, "Polymer Microgripper with Autofocusing and
       Visual Tracking Operations to Grip Particle Moving in Liquid", Actuators 7(2):27,
       2018, Section 3.2; compared there as M2.

    Examples
    --------
    Uniform noise:

    >>> import numpy as np
    >>> from workbench.focus import m2
    >>> print(f"{m2(np.random.default_rng(1).random((16, 16))):.4g}")
    0.01915
    """
    g = as_float_image(image)
    g = crop_to_levels(g, 1)
    return _band_variance_sum(level1_details(g, wavelet=wavelet, method=method), g.size)


@focus_measure("m3", label="M3", family="wavelet", source="Yang & Nelson 2003; W3 of Sun et al. 2004")
def m3(image: ArrayLike, *, wavelet: str = "haar", method: str = "auto") -> float:
    """Return the M2 form on the level-2 detail bands of the pyramid DWT (details of LL1).

    Reading taken (not verified against Sun, Duthaler & Nelson 2004, Microsc. Res. Tech.
    65:139):
    the same normalisation ``1/(H W)`` by the image size as M2.

    Parameters
    ----------
    image : array_like, shape (H, W)
        Grey image (uint8, uint16 or float in [0, 1]); sides cropped to multiples of 4.
    wavelet : str, optional
        Wavelet of both pyramid levels (PyWavelets name); default ``"haar"``.
    method : {"auto", "fast", "reference"}, optional
        Haar block sums (``"fast"``) or PyWavelets' ``wavedec2`` (``"reference"``) for
        the two levels; ``"auto"`` (default) the fast one for Haar.

    Returns
    -------
    float
        The M2 form of LL1's details, squared [0, 1] grey units per image pixel.

    References
    ----------
    .. [1] G. Yang and B. J. Nelson, "Wavelet-based autofocusing and unsupervised
       segmentation of microscopic images", Proc. IEEE/RSJ IROS 2003, p. 2143, whose M2 form M3
       applies at level 2.
    .. [2] Y. Sun, S. Duthaler and B. J. Nelson, "Autofocusing in computer microscopy:
       selecting the optimal focus algorithm", Microsc. Res. Tech. 65:139, 2004 (W3).
    .. [3] R.-J. Chang and Y.-C. Chien, "Polymer Microgripper with Autofocusing and
       Visual Tracking Operations to Grip Particle Moving in Liquid", Actuators 7(2):27,
       2018, Section 3.2, which compares M3 with the paper's entropies.

    Examples
    --------
    Noise, and the same noise at twice the scale (each pixel a 2 x 2 block), whose detail is in LL1:

    >>> import numpy as np
    >>> from workbench.focus import m3
    >>> noise = np.random.default_rng(4).random((16, 16))
    >>> coarse = np.kron(noise, np.ones((2, 2)))
    >>> print(f"{m3(noise):.4g} {m3(coarse):.4g}")
    0.005503 0.02332
    """
    g = as_float_image(image)
    g = crop_to_levels(g, 2)
    return _band_variance_sum(level2_details(g, wavelet=wavelet, method=method), g.size)


# --- Pertuz et al. 2013: wavelet-based operators ------------------------------------------
#
# Pertuz's operators use Daubechies-6 (``db6``); so do these, with the same
# ``periodization`` mode as the paper's measures. The option is ``mother_wavelet`` (not
# ``wavelet``) so that the focus config's ``wavelet``, which sets the paper's measures to
# Haar, leaves Pertuz's db6 alone.


def _level1_bands(g: FloatImage, wavelet: str) -> tuple[FloatImage, ...]:
    g = crop_to_levels(g, 1)
    return pywt.dwt2(g, checked_wavelet(wavelet), mode=PYWT_MODE)[1]


@focus_measure("wavs", label="WAVS", family="wavelet", source="Yang & Nelson 2003; Pertuz et al. 2013")
def wavs(image: ArrayLike, *, mother_wavelet: str = "db6") -> float:
    """Sum of wavelet coefficients: ``(1 / N) sum_b sum |W_b|`` over the level-1 details (LH1, HL1, HH1).

    ``N`` is the number of pixels of the (even-cropped) image. This is the published
    coefficient form (the paper's M1 with ``db6`` and a mean); ``fmeasure.m`` instead
    averages the absolute single-branch reconstructions (``wrcoef2``) at image size,
    which for a non-Haar wavelet is not the same sum.

    Parameters
    ----------
    image : array_like, shape (H, W)
        Grey image, uint8, uint16 or float in [0, 1]; the DWT crops it to even sides.
    mother_wavelet : str, optional
        The wavelet (PyWavelets name); default ``"db6"``, Pertuz's.

    Returns
    -------
    float
        Mean absolute detail coefficient per pixel ([0, 1] grey units); 0 when flat.

    References
    ----------
    .. [1] S. Pertuz, D. Puig and M. A. Garcia, "Analysis of focus measure operators for
       shape-from-focus", Pattern Recognit. 46:1415, 2013.
    .. [2] G. Yang and B. J. Nelson, "Wavelet-based autofocusing and unsupervised
       segmentation of microscopic images", Proc. IEEE/RSJ IROS 2003, p. 2143 (their sum of
       coefficients, averaged here over the pixels).

    Examples
    --------
    A grid of dots, with Pertuz's wavelet and with Haar:

    >>> import numpy as np
    >>> from workbench.focus import wavs
    >>> dots = np.zeros((16, 16)); dots[::4, ::4] = 1.0
    >>> print(f"{wavs(dots):.4g} (db6), {wavs(dots, mother_wavelet='haar'):.4g} (Haar)")
    0.1508 (db6), 0.09375 (Haar)
    """
    g = as_float_image(image)
    n = crop_to_levels(g, 1).size
    return _band_abs_sum(_level1_bands(g, mother_wavelet)) / n


@focus_measure("wavv", label="WAVV", family="wavelet", source="Yang & Nelson 2003; Pertuz et al. 2013")
def wavv(image: ArrayLike, *, mother_wavelet: str = "db6") -> float:
    """Variance of wavelet coefficients: ``sum_b var(|W_b|)`` over the level-1 details (population).

    Departure from ``fmeasure.m``: it adds ``std2(H)^2 + std2(V) + std2(D)``, a variance
    and two standard deviations; the published sum of three variances is used. Flat: 0.

    Parameters
    ----------
    image : array_like, shape (H, W)
        Grey image in one of the supported dtypes (uint8, uint16, float in [0, 1]).
    mother_wavelet : str, optional
        PyWavelets name of the level-1 wavelet; ``"db6"`` (default) as in ``fmeasure.m``.

    Returns
    -------
    float
        ``var|LH1| + var|HL1| + var|HH1|``, squared [0, 1] grey units.

    References
    ----------
    .. [1] S. Pertuz, D. Puig and M. A. Garcia, "Analysis of focus measure operators for
       shape-from-focus", Pattern Recognit. 46:1415, 2013.
    .. [2] G. Yang and B. J. Nelson, "Wavelet-based autofocusing and unsupervised
       segmentation of microscopic images", Proc. IEEE/RSJ IROS 2003, p. 2143: WAVV.

    Examples
    --------
    Noise, and the same noise at twice the scale, with less level-1 detail:

    >>> import numpy as np
    >>> from workbench.focus import wavv
    >>> noise = np.random.default_rng(5).random((16, 16))
    >>> print(round(wavv(noise), 5), round(wavv(np.kron(noise, np.ones((2, 2)))), 5))
    0.08008 0.03939
    """
    g = as_float_image(image)
    return float(sum(np.var(np.abs(b)) for b in _level1_bands(g, mother_wavelet)))


@focus_measure("wavr", label="WAVR", family="wavelet", source="Xie, Rong & Sun 2007; Pertuz et al. 2013")
def wavr(image: ArrayLike, *, mother_wavelet: str = "db6") -> float:
    """Ratio of wavelet coefficients, Pertuz's form with ``db6`` by default.

    ``mean(H1^2 + V1^2 + D1^2) / mean(|A1| + |A2| + |A3|)`` of a 3-level decomposition
    (single-branch reconstructions at image size): the paper's ``m_w`` computed with
    Pertuz's wavelet, through the same code (reference path). Black image: 0.

    Parameters
    ----------
    image : array_like, shape (H, W)
        Grey image (uint8, uint16 or float in [0, 1]), cropped to multiples of 8 px a side.
    mother_wavelet : str, optional
        Wavelet of the three levels, a PyWavelets name; default Pertuz's ``"db6"``.
        With ``"haar"`` WAVR equals :func:`m_w`.

    Returns
    -------
    float
        Ratio of reconstructed detail energy to approximation magnitude, [0, 1] grey units.

    References
    ----------
    .. [1] S. Pertuz, D. Puig and M. A. Garcia, "Analysis of focus measure operators for
       shape-from-focus", Pattern Recognit. 46:1415, 2013.
    .. [2] H. Xie, W. Rong and L. Sun, "Construction and evaluation of a wavelet-based
       focus measure for microscopy imaging", Microsc. Res. Tech. 70:987, 2007.

    Examples
    --------
    With Haar, WAVR and M_w are the same computation:

    >>> import numpy as np
    >>> from workbench.focus import m_w, wavr
    >>> texture = np.random.default_rng(2).random((32, 32))
    >>> bool(wavr(texture, mother_wavelet="haar") == m_w(texture))
    True
    """
    g = as_float_image(image)
    method = "fast" if pywt.Wavelet(checked_wavelet(mother_wavelet)).name == "haar" else "reference"
    return wavelet_ratio(g, mother_wavelet, method)
