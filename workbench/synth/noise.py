"""Additive Gaussian white noise and the SNR of Eq. 8 (Chang & Chien 2018, Section 3.2).

The paper adds Gaussian white noise of variance 0.0008 to images scaled to
[0, 1], as MATLAB's ``imnoise`` does: add, clip to [0, 1], and for an integer
image convert back to its integer type (rounding). It reports
``SNR = 10 log10(mean(IM^2) / mean((IM - IMZ)^2))``: the mean of the squared
clean image over the mean squared noise, not the image variance.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from workbench import constants as K
from workbench.errors import InvalidNoiseError
from workbench.imaging import as_float_image, as_float_stack

NOISE_KINDS = ("none", "variance", "snr")

#: The paper's noise variance on [0, 1] images (Section 3.2).
PAPER_VARIANCE = K.NOISE_VARIANCE


@dataclass(frozen=True)
class NoiseSpec:
    """What noise to add: Gaussian white noise of a variance or a target SNR (Eq. 8).

    Parameters
    ----------
    kind : str
        ``"none"``, ``"variance"`` (fixed variance on the [0, 1] scale) or ``"snr"``
        (the variance of each frame set from its clean image power to reach
        ``snr_db`` by Eq. 8 before clipping).
    variance : float
        Noise variance for ``kind="variance"`` ([0, 1] grey units squared).
    snr_db : float
        Target SNR for ``kind="snr"`` (dB).
    clip : bool
        Clip to [0, 1] after adding noise (as ``imnoise``).

    Raises
    ------
    InvalidNoiseError
        An unknown kind, a negative or non-finite variance, a non-finite SNR.

    References
    ----------
    R.-J. Chang and Y.-C. Chien, Actuators 7(2):27, 2018, Section 3.2: variance
    0.0008 on [0, 1] images gave SNR = 26 +/- 0.2 dB by Eq. 8.

    Examples
    --------
    >>> from workbench.synth import NoiseSpec
    >>> NoiseSpec().variance, NoiseSpec(kind="snr", snr_db=20.0).kind
    (0.0008, 'snr')
    """

    kind: str = "variance"
    variance: float = PAPER_VARIANCE
    snr_db: float = K.SNR_DB
    clip: bool = True

    def __post_init__(self) -> None:
        if self.kind not in NOISE_KINDS:
            raise InvalidNoiseError(f"unknown noise kind {self.kind!r}; expected one of {NOISE_KINDS}")
        if self.kind == "variance" and not (math.isfinite(self.variance) and self.variance >= 0.0):
            raise InvalidNoiseError(f"noise variance {self.variance} must be a finite number >= 0")
        if self.kind == "snr" and not math.isfinite(self.snr_db):
            raise InvalidNoiseError(f"target SNR {self.snr_db} dB must be finite")


def snr_db(clean: ArrayLike, noisy: ArrayLike) -> float:
    """Eq. 8: ``10 log10(mean(IM^2) / mean((IM - IMZ)^2))`` with both images on [0, 1].

    Parameters
    ----------
    clean : array_like
        Clean 2-D image IM (uint8, uint16 or float in [0, 1]).
    noisy : array_like
        Noisy image IMZ of the same shape (integers scaled by their range; floats as given).

    Returns
    -------
    float
        SNR in dB; ``inf`` when the images are identical, ``-inf`` for a black clean image.

    Raises
    ------
    InvalidNoiseError
        Images of different shapes.

    References
    ----------
    R.-J. Chang and Y.-C. Chien, Actuators 7(2):27, 2018, Eq. 8 (the mean of the
    squared clean image over the mean squared noise, not the image variance).

    Examples
    --------
    >>> import numpy as np
    >>> from workbench.synth import snr_db
    >>> clean = np.full((4, 4), 0.5)
    >>> round(snr_db(clean, clean + 0.05), 2)
    20.0
    >>> snr_db(clean, clean)
    inf
    """
    im = as_float_image(clean, name="clean image")
    imz = as_float_image(noisy, name="noisy image", check_range=False)
    if im.shape != imz.shape:
        raise InvalidNoiseError(f"clean {im.shape} and noisy {imz.shape} images differ in size")
    noise_power = float(np.mean(np.square(im - imz)))
    signal_power = float(np.mean(np.square(im)))
    if noise_power == 0.0:
        return math.inf
    if signal_power == 0.0:
        return -math.inf
    return 10.0 * math.log10(signal_power / noise_power)


def variance_for_snr(clean: ArrayLike, target_snr_db: float) -> float:
    """Noise variance that gives ``clean`` the SNR ``target_snr_db`` by Eq. 8 (before clipping).

    Parameters
    ----------
    clean : array_like
        Clean 2-D image (uint8, uint16 or float in [0, 1]).
    target_snr_db : float
        Wanted SNR (dB).

    Returns
    -------
    float
        ``mean(IM^2) / 10^(SNR / 10)``, in squared [0, 1] grey units.

    References
    ----------
    R.-J. Chang and Y.-C. Chien, Actuators 7(2):27, 2018, Eq. 8.

    Examples
    --------
    >>> import numpy as np
    >>> from workbench.synth import variance_for_snr
    >>> round(variance_for_snr(np.full((4, 4), 0.5657), 26.0), 5)
    0.0008
    """
    im = as_float_image(clean, name="clean image")
    return float(np.mean(np.square(im))) / 10.0 ** (target_snr_db / 10.0)


def add_gaussian_noise(
    image: ArrayLike, *, variance: float, rng: np.random.Generator, clip: bool = True
) -> np.ndarray:
    """Add zero-mean Gaussian white noise of ``variance`` to an image on [0, 1].

    Parameters
    ----------
    image : array_like
        2-D image (uint8, uint16 or float in [0, 1]); integers are scaled by their range first.
    variance : float
        Noise variance in squared [0, 1] grey units (the paper: 0.0008).
    rng : numpy.random.Generator
        Draws the noise.
    clip : bool
        Clip to [0, 1] after adding (as MATLAB's ``imnoise``).

    Returns
    -------
    ndarray of float64
        The noisy image, same shape.

    Raises
    ------
    InvalidNoiseError
        A negative or non-finite variance.

    References
    ----------
    R.-J. Chang and Y.-C. Chien, Actuators 7(2):27, 2018, Section 3.2.

    Examples
    --------
    >>> import numpy as np
    >>> from workbench.synth import add_gaussian_noise
    >>> noisy = add_gaussian_noise(np.full((200, 200), 0.5), variance=0.0008, rng=np.random.default_rng(0))
    >>> noisy.dtype, round(float(noisy.var()), 4)
    (dtype('float64'), 0.0008)
    """
    if not (math.isfinite(variance) and variance >= 0.0):
        raise InvalidNoiseError(f"noise variance {variance} must be a finite number >= 0")
    g = as_float_image(image)
    noisy = g + rng.normal(0.0, math.sqrt(variance), size=g.shape)
    return np.clip(noisy, 0.0, 1.0) if clip else noisy


def apply_noise(stack: ArrayLike, spec: NoiseSpec, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """Add noise to every frame of a stack, keeping the stack's dtype (``imnoise`` semantics).

    Parameters
    ----------
    stack : array_like, shape (n, H, W)
        Clean frames (uint8, uint16 or float in [0, 1]); integer stacks are returned
        re-quantised to their dtype.
    spec : NoiseSpec
        What noise to add.
    rng : numpy.random.Generator
        Draws the noise, frame by frame.

    Returns
    -------
    noisy : ndarray, shape (n, H, W)
        The noisy stack, of the input's dtype.
    snr_db_per_frame : ndarray of float, shape (n,)
        Eq. 8 measured on each frame against its clean frame (dB; ``inf`` for ``kind="none"``).

    References
    ----------
    R.-J. Chang and Y.-C. Chien, Actuators 7(2):27, 2018, Section 3.2 and Eq. 8.

    Examples
    --------
    >>> import numpy as np
    >>> from workbench.synth import NoiseSpec, apply_noise
    >>> clean = np.full((2, 100, 100), 144, dtype=np.uint8)
    >>> noisy, snr = apply_noise(clean, NoiseSpec(), np.random.default_rng(0))
    >>> noisy.dtype, snr.round(0).tolist()
    (dtype('uint8'), [26.0, 26.0])
    """
    clean = np.asarray(stack)
    g = as_float_stack(clean, min_frames=1)
    if spec.kind == "none":
        return clean.copy(), np.full(g.shape[0], math.inf)
    noisy = np.empty_like(g)
    for k in range(g.shape[0]):
        var = spec.variance if spec.kind == "variance" else variance_for_snr(g[k], spec.snr_db)
        noisy[k] = add_gaussian_noise(g[k], variance=var, rng=rng, clip=spec.clip)
    if np.issubdtype(clean.dtype, np.integer):
        top = np.iinfo(clean.dtype).max
        out = np.rint(np.clip(noisy, 0.0, 1.0) * top).astype(clean.dtype)
    else:
        out = noisy.astype(clean.dtype)
    snrs = np.array([snr_db(clean[k], out[k]) for k in range(g.shape[0])])
    return out, snrs
