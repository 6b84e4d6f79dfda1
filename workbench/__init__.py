"""Micromanipulation workbench: autofocus, depth estimation, particle tracking and grasp trials.

``import workbench as wb`` gives the library by stage, each submodule imported on
first use:

* ``wb.focus``: focus measures (the paper's E_PHF2 and 40 others), focus curves of
  stacks, curve criteria, peak search and two-plane depth (Eq. 9);
* ``wb.io``: reading and writing stacks and sequences (TIFF, image folders, video);
* ``wb.synth``: synthetic microscope data, focus stacks and tracking sequences;
* ``wb.tracking``: detection, linking (PCSS, enhanced PCSS, peers) and scores;
* ``wb.rig``: device protocols, the simulated and Micro-Manager rigs, the grasp
  procedure, trials and their log;
* ``wb.constants``: the paper's constants.

References
----------
R.-J. Chang and Y.-C. Chien, "Polymer Microgripper with Autofocusing and Visual
Tracking Operations to Grip Particle Moving in Liquid", Actuators 7(2):27, 2018.

Examples
--------
>>> import workbench as wb
>>> "e_phf2" in wb.focus.available()
True
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

__version__ = "0.1.0"

#: The public submodules, imported on first attribute access (``wb.focus``).
_SUBMODULES = ("constants", "focus", "io", "rig", "synth", "tracking")

__all__ = ["__version__", *_SUBMODULES]

if TYPE_CHECKING:  # pragma: no cover - names for type checkers and editors
    from workbench import constants, focus, io, rig, synth, tracking  # noqa: F401


def __getattr__(name: str) -> Any:
    if name in _SUBMODULES:
        module = importlib.import_module(f"workbench.{name}")
        globals()[name] = module
        return module
    raise AttributeError(f"module 'workbench' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_SUBMODULES))
