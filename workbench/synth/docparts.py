"""The docstring sections the synth generators share, registered once (see :mod:`workbench.docstrings`).

A synth module imports :func:`fill` from here, so the sections are registered before
its first docstring names one as ``{{name}}``. The names start with ``synth_``: the
registry is the whole workbench's.
"""

from __future__ import annotations

from workbench.docstrings import fill, register

__all__ = ["fill"]

register(
    # every generator images through the paper's objective and camera unless given others
    synth_optics_camera="""\
optics, camera : Optics, Camera, optional
    The paper's 4x objective and 640 x 480 px, 8-bit camera (2.494 x 2.491 um/px)
    by default.""",
    # the focus steps of a stack stepped upward through z (Figure 4)
    synth_focus_steps="""\
n_frames : int
    Frames in the stack (Figure 4: 29).
step_um : float
    Focus travel between frames (um; one focus-drive revolution, 22.2 um).""",
    # the scene's illumination, passed on to Scene
    synth_scene_light="""\
background, vignetting, floor_texture : float
    Illumination and floor texture, see :class:`~workbench.synth.scene.Scene`.""",
    # a small two-plane stack: tips in focus at frame 2, beads at frame 5 (3 frames apart)
    synth_two_plane_example="""\
>>> import numpy as np
>>> from workbench.synth import Camera, synth_two_plane_stack
>>> two = synth_two_plane_stack(np.random.default_rng(0), n_frames=6, tips_frame=2, beads_frame=5,
...                             n_beads=2, camera=Camera(160, 120))""",
)
