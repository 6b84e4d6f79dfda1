"""Synthetic microscope: scenes, defocus optics, camera, noise, focus stacks and tracking sequences.

The two generators most work starts from:

* :func:`focus_stack`: a focus stack of beads (and the gripper tips) stepped through
  z, the paper's Figure 4 by default;
* :func:`sequence`: a tracking sequence of beads on a drifting platform at 10 Hz,
  with its true tracks (Section 4).

Both take their randomness only from ``seed`` (an int or a numpy Generator). Their
parts are public too: :func:`default_scene` and :func:`synth_focus_stack`,
:class:`SequenceSpec` and :func:`synth_sequence`, the :class:`Optics`,
:class:`Camera` and :class:`NoiseSpec` (Eq. 8) they image through. Coordinates
are px with x = column, y = row; heights are um above the well floor.

References
----------
R.-J. Chang and Y.-C. Chien, Actuators 7(2):27, 2018: Section 3.2 and Figure 4 (the
focus stack), Section 3.3 (the two-plane stack), Sections 4-5 (tracking beads on a
platform drifting at 0.6 mm/s) and Eq. 8 (the camera noise).

Examples
--------
>>> import workbench as wb
>>> stack = wb.synth.focus_stack(seed=0, n_frames=3, best_frame=2, n_beads=2,
...                              camera=wb.synth.Camera(width_px=64, height_px=48))
>>> stack.frames.shape
(3, 48, 64)
"""

from workbench.datatypes import FocusStack
from workbench.synth.camera import Camera
from workbench.synth.motion import MotionSpec
from workbench.synth.noise import (
    NoiseSpec,
    NoiseTally,
    add_gaussian_noise,
    apply_noise,
    snr_db,
    variance_for_snr,
)
from workbench.synth.optics import Optics
from workbench.synth.render import render
from workbench.synth.scene import Bead, BeadAppearance, Scene, Tips, random_beads

# The function ``sequence`` takes the package attribute of the submodule of that name;
# ``from workbench.synth.sequence import ...`` still imports the module.
from workbench.synth.sequence import SequenceSpec, sequence, synth_sequence
from workbench.synth.stack import M_OBJECT_LEN_UM, default_scene, focus_stack, synth_focus_stack
from workbench.synth.two_plane import TwoPlaneStack, synth_two_plane_stack

__all__ = [
    "M_OBJECT_LEN_UM",
    "Bead",
    "BeadAppearance",
    "Camera",
    "FocusStack",
    "MotionSpec",
    "NoiseSpec",
    "NoiseTally",
    "Optics",
    "Scene",
    "SequenceSpec",
    "Tips",
    "TwoPlaneStack",
    "add_gaussian_noise",
    "apply_noise",
    "default_scene",
    "focus_stack",
    "random_beads",
    "render",
    "sequence",
    "snr_db",
    "synth_focus_stack",
    "synth_sequence",
    "synth_two_plane_stack",
    "variance_for_snr",
]
