"""The camera: a 640 x 480 px, 8-bit grey sensor (REFERENCE.md section 1)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from workbench import constants as K
from workbench.errors import ConfigError


@dataclass(frozen=True)
class Camera:
    """Frame size and quantisation.

    Attributes
    ----------
    width_px, height_px : int
        Frame size (default 640 x 480).
    bit_depth : int
        8 (uint8, default) or 16 (uint16).
    """

    width_px: int = K.FRAME_WIDTH_PX
    height_px: int = K.FRAME_HEIGHT_PX
    bit_depth: int = K.BIT_DEPTH

    def __post_init__(self) -> None:
        if self.bit_depth not in (8, 16):
            raise ConfigError(f"camera bit depth {self.bit_depth} must be 8 or 16")
        if self.width_px < 8 or self.height_px < 8:
            raise ConfigError(f"camera frame {self.width_px}x{self.height_px} px is below 8 px on a side")

    @property
    def shape(self) -> tuple[int, int]:
        """Frame shape (rows, columns)."""
        return self.height_px, self.width_px

    @property
    def dtype(self) -> type[np.unsignedinteger]:
        """Pixel dtype for the bit depth."""
        return np.uint8 if self.bit_depth == 8 else np.uint16

    def quantise(self, irradiance: np.ndarray) -> np.ndarray:
        """Clip a float image to [0, 1] and round it to the camera's integer levels."""
        top = np.iinfo(self.dtype).max
        return np.rint(np.clip(irradiance, 0.0, 1.0) * top).astype(self.dtype)
