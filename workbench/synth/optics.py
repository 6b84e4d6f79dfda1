"""Defocus of a brightfield microscope: the point-spread function as a function of z.

Default model (``pillbox``), from geometric optics: an object a distance ``dz``
from the focal plane is imaged as a disk of radius ``r = |dz| tan(asin(NA))``
(REFERENCE.md section 1: about 1 px per 22.2 um step for NA 0.1 at 2.49 um/px),
convolved with the in-focus diffraction PSF, a Gaussian of standard deviation
``0.21 lambda / NA`` (the Gaussian approximation of the Airy core; Zhang et al.
2007, Appl. Opt. 46:1819). The ``gaussian`` model replaces the disk by a Gaussian
of the same second moment (``sigma = r / 2`` per axis). All parameters are in um;
pixels enter only through the camera's calibration.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np
from scipy.signal import convolve2d

from workbench.errors import ConfigError

DEFOCUS_MODELS = ("pillbox", "gaussian")


@dataclass(frozen=True)
class Optics:
    """Objective and camera calibration.

    Attributes
    ----------
    na : float
        Numerical aperture (4x objective: 0.10-0.13; default 0.10).
    wavelength_um : float
        Mean illumination wavelength (white light: 0.55 um).
    pixel_um_x, pixel_um_y : float
        Calibration in um per pixel (the paper: 2.494 and 2.491).
    defocus_model : str
        ``"pillbox"`` (default) or ``"gaussian"``.
    """

    na: float = 0.10
    wavelength_um: float = 0.55
    pixel_um_x: float = 2.494
    pixel_um_y: float = 2.491
    defocus_model: str = "pillbox"

    def __post_init__(self) -> None:
        if not 0.0 < self.na < 1.0:
            raise ConfigError(f"numerical aperture {self.na} must lie in (0, 1) in air")
        if self.wavelength_um <= 0 or self.pixel_um_x <= 0 or self.pixel_um_y <= 0:
            raise ConfigError("wavelength and pixel calibration must be positive (um)")
        if self.defocus_model not in DEFOCUS_MODELS:
            raise ConfigError(
                f"unknown defocus model {self.defocus_model!r}; expected one of {DEFOCUS_MODELS}"
            )

    @property
    def diffraction_sigma_um(self) -> float:
        """Standard deviation of the in-focus Gaussian PSF, ``0.21 lambda / NA`` (um)."""
        return 0.21 * self.wavelength_um / self.na

    def blur_radius_um(self, dz_um: float) -> float:
        """Geometric blur-disk radius ``|dz| tan(asin(NA))`` for a defocus ``dz_um`` (um)."""
        return abs(dz_um) * math.tan(math.asin(self.na))

    def psf(self, dz_um: float) -> np.ndarray:
        """Normalised 2-D PSF kernel (odd size, sums to 1) at defocus ``dz_um``.

        Raises
        ------
        ConfigError
            A defocus that is not a finite number (a height or plane given as NaN).
        """
        if not math.isfinite(dz_um):
            raise ConfigError(
                f"defocus {dz_um} um is not a finite number: a height or focal plane is NaN or inf"
            )
        sigma_px = (
            self.diffraction_sigma_um / self.pixel_um_x,
            self.diffraction_sigma_um / self.pixel_um_y,
        )
        radius_um = self.blur_radius_um(dz_um)
        if self.defocus_model == "gaussian":
            s = [
                math.hypot(sp, radius_um / 2.0 / pu) for sp, pu in zip(sigma_px, self._pixels(), strict=True)
            ]
            return _gaussian_kernel(s[0], s[1])
        disk = _disk_kernel(radius_um / self.pixel_um_x, radius_um / self.pixel_um_y)
        out = convolve2d(disk, _gaussian_kernel(*sigma_px), mode="full")
        return out / out.sum()

    def _pixels(self) -> tuple[float, float]:
        return self.pixel_um_x, self.pixel_um_y


def _gaussian_kernel(sigma_x_px: float, sigma_y_px: float) -> np.ndarray:
    half = max(1, math.ceil(3.5 * max(sigma_x_px, sigma_y_px)))
    u = np.arange(-half, half + 1, dtype=np.float64)
    kx = np.exp(-0.5 * (u / sigma_x_px) ** 2)
    ky = np.exp(-0.5 * (u / sigma_y_px) ** 2)
    k = np.outer(ky, kx)
    return k / k.sum()


def _disk_kernel(radius_x_px: float, radius_y_px: float, supersample: int = 8) -> np.ndarray:
    """Uniform elliptical disk, anti-aliased by supersampling each pixel ``supersample**2`` times."""
    half = math.ceil(max(radius_x_px, radius_y_px)) + 1
    n = 2 * half + 1
    offsets = (np.arange(supersample) + 0.5) / supersample - 0.5
    u = (np.arange(n) - half)[:, None] + offsets[None, :]  # (n, s)
    ux = u.reshape(-1) / max(radius_x_px, 1e-9)
    uy = u.reshape(-1) / max(radius_y_px, 1e-9)
    inside = (uy[:, None] ** 2 + ux[None, :] ** 2) <= 1.0
    k = inside.reshape(n, supersample, n, supersample).mean(axis=(1, 3))
    if k.sum() == 0.0:  # radius below the supersampling grid: a point
        k[half, half] = 1.0
    return k / k.sum()


def convolve(layer: np.ndarray, kernel: np.ndarray) -> np.ndarray:
    """Convolve a float layer with a PSF kernel (edges reflected; OpenCV picks a DFT for large kernels)."""
    return cv2.filter2D(layer, cv2.CV_64F, kernel, borderType=cv2.BORDER_REFLECT)


def defocus(layer: np.ndarray, dz_um: float, optics: Optics) -> np.ndarray:
    """Blur a float layer by the PSF at defocus ``dz_um``."""
    return convolve(layer, optics.psf(dz_um))
