"""Helpers of the rig tests: simulated rigs and the demo-device settings of Micro-Manager."""

from __future__ import annotations

import importlib
import importlib.util

import numpy as np

from workbench.rig.sim import WorldSpec, make_sim_rig

#: The command line's module (``workbench.cli``, or ``workbench.app`` where it has been renamed).
CLI = importlib.import_module(
    "workbench.cli" if importlib.util.find_spec("workbench.cli") is not None else "workbench.app"
)
CONFIG_DIR, run_experiment = CLI.CONFIG_DIR, CLI.run_experiment

HAVE_MMCORE = importlib.util.find_spec("pymmcore_plus") is not None and (
    importlib.util.find_spec("mm_test_adapters") is not None
)
NO_MMCORE = "pymmcore-plus and mm-test-adapters (the mmcore extra) are not installed"

#: The demo Z stages of mm-test-adapters accept about +-300 um (checked by hand: 300 ok, 400 refused).
DEMO = dict(
    stage_travel_um=(-15_000.0, 15_000.0, -15_000.0, 15_000.0, -300.0, 300.0),
    focus_travel_um=(-300.0, 300.0),
    z_reference_um=-250.0,
    safe_raise_um=100.0,
    clock="virtual",
)


def sim_rig(seed: int = 0, **spec):
    """A fresh simulated rig and its world."""
    return make_sim_rig(WorldSpec(**spec), seed=np.random.SeedSequence([seed, 1]))


def mm_rig(core):
    """A rig on the demo devices, stage and focus back at the origin."""
    from workbench.rig.mmcore import MMCoreSpec, make_mmcore_rig

    rig, _ = make_mmcore_rig(MMCoreSpec(**DEMO), core)
    core.setPosition("ManipZ", 0.0)
    core.setPosition("Focus", 0.0)
    core.setXYPosition("ManipXY", 0.0, 0.0)
    core.setXYPosition("PlatformXY", 0.0, 0.0)
    core.waitForSystem()
    core.setProperty("Amplifier", "Voltage", 0.0)
    return rig
