"""Synthetic focus stacks: a scene imaged while the focus drive steps through z.

The default follows the paper's Figure 4: 29 frames, one focus-drive revolution
(22.2 um, ``M_object_len``) apart, best focus at frame 12, with the gripper tips
already in the beads' focal plane (Section 3.2).
"""

from __future__ import annotations

import math

import numpy as np

from workbench import constants as K
from workbench.datatypes import FocusStack
from workbench.errors import ConfigError
from workbench.synth.camera import Camera
from workbench.synth.optics import Optics
from workbench.synth.render import render
from workbench.synth.scene import Scene, Tips, random_beads

#: Focus travel per motor revolution, um (Section 3.3.2).
M_OBJECT_LEN_UM = K.M_OBJECT_LEN_UM


def focal_planes_um(n_frames: int, step_um: float, best_frame: int, focus_um: float) -> np.ndarray:
    """Focal-plane heights of frames 1..n: ``focus_um + (k - best_frame) * step_um``."""
    if n_frames < 1:
        raise ConfigError(f"a focus stack needs at least 1 frame; got {n_frames}")
    if not (math.isfinite(step_um) and step_um > 0):
        raise ConfigError(f"focus step {step_um} um must be a finite number > 0")
    if not math.isfinite(focus_um):
        raise ConfigError(f"focus height {focus_um} um must be a finite number")
    return focus_um + (np.arange(1, n_frames + 1) - best_frame) * step_um


def default_scene(
    rng: np.random.Generator,
    *,
    n_beads: int = 25,
    with_tips: bool = True,
    tips_z_um: float = 10.0,
    camera: Camera | None = None,
    optics: Optics | None = None,
    diameter_um: tuple[float, float] = K.BEAD_DIAMETER_UM,
    background: float = K.BACKGROUND,
    vignetting: float = K.VIGNETTING,
    floor_texture: float = K.FLOOR_TEXTURE,
    floor_texture_px: float = 1.0,
) -> Scene:
    """The default scene: ``n_beads`` beads on the floor and (optionally) the gripper tips.

    The tips are aligned with the beads (``tips_z_um`` = 10 um, the bead layer's
    mid-plane), as in the paper's focus test (Section 3.2). ``background`` 0.595
    gives the default scene the image power ``mean(I^2)`` = 0.32 of the paper's
    images, so that its noise variance 0.0008 gives its 26 dB (Eq. 8). The floor
    carries a faint fixed texture (2% std, correlated over ``floor_texture_px`` = 1 px)
    as real well floors do.
    """
    camera = camera or Camera()
    optics = optics or Optics()
    tips = (
        Tips(axis_x_px=camera.width_px / 2, tip_y_px=camera.height_px * 0.42, z_um=tips_z_um)
        if with_tips
        else None
    )
    beads = random_beads(
        rng,
        n_beads,
        shape=camera.shape,
        diameter_um=diameter_um,
        pixel_um=optics.pixel_um_x,
        exclude=tips,
    )
    return Scene(
        beads=beads,
        tips=tips,
        shape=camera.shape,
        background=background,
        vignetting=vignetting,
        floor_texture=floor_texture,
        floor_texture_px=floor_texture_px,
    )


def synth_focus_stack(
    scene: Scene,
    *,
    optics: Optics | None = None,
    camera: Camera | None = None,
    n_frames: int = 29,
    step_um: float = M_OBJECT_LEN_UM,
    best_frame: int = 12,
    focus_um: float = 10.0,
    name: str = "synth",
) -> FocusStack:
    """Image ``scene`` at ``n_frames`` focal planes ``step_um`` apart, noise-free.

    Parameters
    ----------
    scene : Scene
    optics, camera : optional
        Defaults of REFERENCE.md section 1.
    n_frames, step_um, best_frame : int, float, int
        Figure 4 by default: 29 frames, 22.2 um apart, best focus at frame 12.
    focus_um : float
        Height (um above the floor) in focus at ``best_frame``. Default 10 um, the
        mid-plane of the bead layer (floor at 0, bead equators at 15-25 um, tips
        aligned with the beads at 10 um), so that floor, beads and tips are all
        within half a step of focus at ``best_frame``.

    Returns
    -------
    FocusStack
        Camera frames (uint8 by default), their focal planes and the true frame.
    """
    optics = optics or Optics()
    camera = camera or Camera()
    if not 1 <= best_frame <= n_frames:
        raise ConfigError(f"best_frame {best_frame} must lie in 1..{n_frames}")
    if scene.shape != camera.shape:
        raise ConfigError(f"scene shape {scene.shape} differs from the camera's {camera.shape}")
    planes = focal_planes_um(n_frames, step_um, best_frame, focus_um)
    frames = np.stack([camera.quantise(render(scene, optics, z)) for z in planes])
    return FocusStack(
        frames=frames,
        z_um=planes - focus_um,
        name=name,
        source=f"synth:{len(scene.beads)} beads, tips={'yes' if scene.tips else 'no'}",
        true_frame=float(best_frame),
    )
