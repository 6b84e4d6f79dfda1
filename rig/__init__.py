"""Hardware side of the workbench: device protocols, backends, the grasp procedure, trials and their log.

``import workbench.rig`` is cheap: the names below are imported from their modules on
first use (``workbench.rig.GraspProcedure``), so neither the simulated world, the
trials nor Micro-Manager (pymmcore-plus) load until they are asked for.

* The grasp procedure of Section 5: :class:`GraspProcedure`, its parameters
  :class:`GraspSpec`, its result :class:`GraspOutcome` and the operator's stop
  :class:`OperatorStop` (:mod:`workbench.rig.grasp`).
* The simulated rig (``rig=sim``): :func:`make_sim_rig`, :class:`WorldSpec`,
  :class:`FaultSpec` and :class:`World` (:mod:`workbench.rig.sim`): one physical
  world behind every simulated device, on a virtual clock.
* Trials: :func:`run_trials`, :func:`summarise`, :class:`Condition`,
  :func:`conditions_grid`, :class:`TrialResult` and :func:`wilson_interval`
  (:mod:`workbench.rig.trials`), logged in a :class:`TrialLog` (SQLite, WAL,
  ``synchronous=FULL``; :mod:`workbench.rig.trial_log`).
* The device protocols (:mod:`workbench.rig.protocols`): :class:`Camera`,
  :class:`XYZStage`, :class:`Platform`, :class:`FocusDrive`,
  :class:`GripperAmplifier`, :class:`Clock`, :class:`Rig`, :class:`JawModel` and
  :class:`AxisRange`; their public methods check limits before a backend's
  ``_do_*`` hook.
* The errors (:mod:`workbench.rig.errors`): :class:`RigError` and its subclasses.

The Micro-Manager backend (``rig=mmcore``) is :mod:`workbench.rig.mmcore` (the
``mmcore`` extra); :mod:`workbench.rig.experiment` and :mod:`workbench.rig.plugin`
give ``experiment=grasp_trials``. The rig is a client of :mod:`workbench.focus` and
:mod:`workbench.tracking`; nothing in ``workbench`` imports it.

References
----------
R.-J. Chang and Y.-C. Chien, "Polymer Microgripper with Autofocusing and Visual
Tracking Operations to Grip Particle Moving in Liquid", Actuators 7(2):27, 2018,
Section 5 (the grasp procedure, Eqs. 14-16).

E. B. Wilson, "Probable inference, the law of succession, and statistical
inference", Journal of the American Statistical Association 22(158):209-212, 1927.

Examples
--------
>>> import workbench.rig as rig
>>> rig.wilson_interval(8, 10)
(0.4901..., 0.9433...)
>>> rig.GraspSpec().measure
'e_phf2'
"""

# The folder rig/ is installed as workbench.rig (pyproject.toml's package-dir); importing it under
# the generic top-level name 'rig', as a checkout's working directory would allow, is refused.
if __name__ != "workbench.rig":
    raise ImportError(f"{__name__!r} is not a package of its own; import workbench.rig")

import importlib
from typing import Any

#: Public name -> the module that defines it (imported on first access).
_EXPORTS = {
    # the grasp procedure (Section 5)
    "GraspOutcome": "workbench.rig.grasp",
    "GraspProcedure": "workbench.rig.grasp",
    "GraspSpec": "workbench.rig.grasp",
    "OperatorStop": "workbench.rig.grasp",
    # the simulated rig
    "FaultSpec": "workbench.rig.sim.world",
    "World": "workbench.rig.sim.world",
    "WorldSpec": "workbench.rig.sim.world",
    "make_sim_rig": "workbench.rig.sim.devices",
    # trials and their log
    "Condition": "workbench.rig.trials",
    "TrialResult": "workbench.rig.trials",
    "conditions_grid": "workbench.rig.trials",
    "run_trials": "workbench.rig.trials",
    "summarise": "workbench.rig.trials",
    "wilson_interval": "workbench.rig.trials",
    "TrialLog": "workbench.rig.trial_log",
    # device protocols
    "AxisRange": "workbench.rig.protocols",
    "Camera": "workbench.rig.protocols",
    "Clock": "workbench.rig.protocols",
    "FocusDrive": "workbench.rig.protocols",
    "GripperAmplifier": "workbench.rig.protocols",
    "JawModel": "workbench.rig.protocols",
    "Platform": "workbench.rig.protocols",
    "Rig": "workbench.rig.protocols",
    "XYZStage": "workbench.rig.protocols",
    # errors
    "Aborted": "workbench.rig.errors",
    "DeviceError": "workbench.rig.errors",
    "DeviceTimeout": "workbench.rig.errors",
    "FrameDropped": "workbench.rig.errors",
    "GraspFailure": "workbench.rig.errors",
    "LimitReached": "workbench.rig.errors",
    "NotHomed": "workbench.rig.errors",
    "RigError": "workbench.rig.errors",
}

__all__ = sorted(_EXPORTS)


def __getattr__(name: str) -> Any:
    """Import a public name from its module on first access (PEP 562)."""
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module 'workbench.rig' has no attribute {name!r}")
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value  # later accesses skip this function
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_EXPORTS))
