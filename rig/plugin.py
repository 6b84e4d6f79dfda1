"""The rig's plugin: config schemas of the ``rig`` group and the ``grasp_trials`` experiment.

Registered through the ``workbench.plugins`` entry point (``workbench`` never
imports ``rig``). The rig group's files (``configs/rig/sim.yaml``,
``mmcore.yaml``, ``mmcore_demo.yaml``) sit at the top-level ``rig`` key, so
``rig=sim`` / ``rig=mmcore`` pick the backend and ``rig.<key>=`` sets its
options; experiments without a rig leave ``rig`` null.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from hydra.core.config_store import ConfigStore

__all__ = ["GraspTrialsConfig", "MMCoreRigConfig", "SimRigConfig", "register"]


@dataclass
class FaultsConfig:
    """Fault switches of the simulated devices (see :class:`workbench.rig.sim.world.FaultSpec`)."""

    drop_frame_p: float = 0.0
    timeout_p: float = 0.0
    stage_error_p: float = 0.0
    uneven_illumination: float = 0.0


@dataclass
class SimRigConfig:
    """``rig=sim``: the world's physics beyond the trial condition (WorldSpec)."""

    kind: str = "sim"
    pair_fraction: float = 0.04
    jitter_px_per_mm_s: float = 1.0
    leak: float = 0.1
    bead_z_sd_um: float = 4.0
    diameter_um: list[float] = field(default_factory=lambda: [30.0, 50.0])
    grip_z_tolerance_um: float = 15.0
    jaw_adhesion: float = 0.05
    noise_variance: float = 0.0008
    focus_speed_um_s: float = 44.4
    faults: FaultsConfig = field(default_factory=FaultsConfig)


@dataclass
class MMCoreRigConfig:
    """``rig=mmcore``: Micro-Manager devices (MMCoreSpec); no file = the demo devices."""

    kind: str = "mmcore"
    config_file: str | None = None
    adapter_path: str | None = None
    camera: str = "Camera"
    focus: str = "Focus"
    stage_xy: str = "ManipXY"
    stage_z: str = "ManipZ"
    platform_xy: str = "PlatformXY"
    amplifier: str = "Amplifier"
    amplifier_property: str = "Voltage"
    amplifier_gain: float = 10.0
    pixel_um: list[float] = field(default_factory=lambda: [2.494, 2.491])
    stage_travel_um: list[float] = field(
        default_factory=lambda: [-15000.0, 15000.0, -15000.0, 15000.0, -1000.0, 15000.0]
    )
    platform_travel_um: list[float] = field(default_factory=lambda: [-15000.0, 15000.0])
    focus_travel_um: list[float] = field(default_factory=lambda: [-1000.0, 5000.0])
    z_reference_um: float = 0.0
    start_z_um: float | None = None
    start_focus_um: float | None = None
    stage_speed_property: str | None = None
    stage_speed_scale: float = 1.0
    camera_mode: str | None = "Fluorescent Beads"
    exposure_ms: float = 10.0
    timeout_s: float = 10.0
    clock: str = "wall"
    safe_raise_um: float = 200.0


@dataclass
class GraspTrialsConfig:
    """``experiment=grasp_trials``: N trials per condition, logged, summarised with Wilson intervals."""

    name: str = "grasp_trials"
    n_trials: int = 10
    speeds_mm_s: list[float] = field(default_factory=lambda: [0.6])
    concentrations_per_mm2: list[float] = field(default_factory=lambda: [13.0])
    adhesions: list[float] = field(default_factory=lambda: [0.2])
    jitters_px: list[float] = field(default_factory=lambda: [0.3])
    seeds: list[int] | None = None
    trial_log: str = "${paths.results}/trials.sqlite"
    stop_file: str | None = "${paths.results}/STOP"
    progress: bool = True
    print_table: bool = True
    # the grasp procedure (rig.grasp.GraspSpec)
    target: str = "nearest_tips"
    target_px: list[float] = field(default_factory=lambda: [320.0, 230.0])
    target_index: int = 0
    tips_px: list[float] = field(default_factory=lambda: [320.0, 150.0])
    tracker: str = "enhanced_pcss"
    delta: float = 0.2
    r_max_px: float = 20.0
    servo_speed_mm_s: float = 1.0
    max_time_s: float = 120.0


def register(cs: ConfigStore) -> None:
    """Store the schemas and register the experiment (the ``workbench.plugins`` entry point)."""
    from workbench.experiments import register_experiment

    cs.store(group="rig", name="sim_schema", node=SimRigConfig, package="rig")
    cs.store(group="rig", name="mmcore_schema", node=MMCoreRigConfig, package="rig")
    cs.store(group="experiment", name="grasp_trials_schema", node=GraspTrialsConfig)

    def run(cfg: Any, out: Any) -> dict[str, Any]:
        from workbench.rig.experiment import run as run_grasp_trials

        return run_grasp_trials(cfg, out)

    register_experiment("grasp_trials", run)
