"""Structured configs: the schema of every Hydra config group.

Each group's YAML files start from the schema stored here (``*_schema`` in
Hydra's ConfigStore), so a mistyped key or a value of the wrong type fails at
start with Hydra's own message. Physical units are in the field names.
"""

from __future__ import annotations

import importlib
import math
import warnings
from dataclasses import dataclass, field
from importlib.metadata import entry_points
from typing import Any

from hydra.core.config_store import ConfigStore
from omegaconf import MISSING, OmegaConf

from workbench.focus.registry import PAPER_MEASURES


@dataclass
class OpticsConfig:
    """Objective and calibration (REFERENCE.md section 1)."""

    na: float = 0.10
    wavelength_um: float = 0.55
    pixel_um_x: float = 2.494
    pixel_um_y: float = 2.491
    defocus_model: str = "pillbox"


@dataclass
class CameraConfig:
    """Sensor size and bit depth."""

    width_px: int = 640
    height_px: int = 480
    bit_depth: int = 8


@dataclass
class SceneConfig:
    """What lies under the objective (see :mod:`workbench.synth.scene`)."""

    n_beads: int = 25
    diameter_um: list[float] = field(default_factory=lambda: [30.0, 50.0])
    with_tips: bool = True
    tips_z_um: float = 10.0
    background: float = 0.595
    vignetting: float = 0.06
    floor_texture: float = 0.02
    #: correlation length of the floor texture (Gaussian sigma, px)
    floor_texture_px: float = 1.0


@dataclass
class SynthStackConfig:
    """``dataset=synth_stack``: a generated focus stack (Figure 4 geometry by default)."""

    kind: str = "synth_stack"
    name: str = "synth"
    n_frames: int = 29
    step_um: float = 22.2
    best_frame: int = 12
    focus_um: float = 10.0
    scene_seed: int | None = None
    scene: SceneConfig = field(default_factory=SceneConfig)
    optics: OpticsConfig = field(default_factory=OpticsConfig)
    camera: CameraConfig = field(default_factory=CameraConfig)


@dataclass
class TiffStackConfig:
    """``dataset=tiff_stack``: a recorded stack (multi-page TIFF or a folder of images)."""

    kind: str = "tiff_stack"
    path: str = MISSING
    name: str | None = None
    z_step_um: float | None = None
    true_frame: float | None = None
    #: plane of each axis other than the frames' (OME-TIFF, ImageJ hyperstack), e.g. {C: 1}; Any,
    #: so that ``dataset.select={C:1}`` replaces it (Hydra merges an override into a typed dict)
    select: Any = None
    #: bits the camera digitised when fewer than the file's type holds (12 for 12-bit data in a
    #: 16-bit TIFF); null = the file's OME SignificantBits, else the type's own range
    bit_depth: int | None = None
    #: which image series of a TIFF holding several (a multi-position acquisition: 0, 1, ...)
    series: int | None = None


@dataclass
class NoiseConfig:
    """Additive Gaussian noise (REFERENCE.md section 2)."""

    kind: str = "variance"
    variance: float = 0.0008
    snr_db: float = 26.0
    clip: bool = True


@dataclass
class FocusConfig:
    """Which focus measures to score, and their options."""

    name: str = "paper"
    measures: list[str] = field(default_factory=lambda: list(PAPER_MEASURES))
    wavelet: str = "haar"
    method: str = "auto"
    tenenbaum_threshold: float = 0.0


@dataclass
class FocusCompareConfig:
    """``experiment=focus_compare``: the paper's Section 3.2 comparison."""

    name: str = "focus_compare"
    save_stack: bool = False
    print_table: bool = True
    #: score only this region of each frame: [x, y, width, height] (px, x = column, y = row)
    roi_px: list[int] | None = None


@dataclass
class PaperConfig:
    """``experiment=paper``: the paper's set, step name -> command-line overrides."""

    name: str = "paper"
    steps: dict[str, list[str]] = field(
        default_factory=lambda: {
            "focus_compare": ["experiment=focus_compare", "experiment.print_table=false"]
        }
    )


@dataclass
class PathsConfig:
    """Where results go (relative to the working directory)."""

    results: str = "results"


@dataclass
class WorkbenchConfig:
    """Top level: defaults list in ``configs/config.yaml``."""

    seed: int = 0
    dataset: Any = MISSING
    noise: NoiseConfig = field(default_factory=NoiseConfig)
    focus: FocusConfig = field(default_factory=FocusConfig)
    experiment: Any = MISSING
    paths: PathsConfig = field(default_factory=PathsConfig)
    #: The rig group (``rig=sim``, ``rig=mmcore``), set by experiments that drive one (a plugin's schema).
    rig: Any = None


#: Modules that hold the schemas of further config groups; each defines
#: ``register(cs: ConfigStore) -> None``. Add a line here when a stage adds a group.
SCHEMA_MODULES: tuple[str, ...] = ("workbench.focus.config", "workbench.tracking.config")

#: Entry-point group of plugins: packages outside ``workbench`` (the ``rig``, for
#: one) that add config groups and experiments. Each entry point names a
#: ``register(cs: ConfigStore) -> None``; ``workbench`` itself never imports them.
PLUGIN_GROUP = "workbench.plugins"


#: ``configs/hydra/launcher/joblib.yaml`` has the name of the joblib plugin's own schema, so
#: Hydra validates it against that schema (which is what it should do) and warns that matching
#: a schema by name is deprecated. The warning is about Hydra's mechanism, not about the
#: user's config; this is the message it starts with.
JOBLIB_SCHEMA_MATCH = r"\s*'hydra/launcher/joblib' is validated against ConfigStore schema with the same name"


def register_configs() -> None:
    """Store the schemas in Hydra's ConfigStore, then let each installed plugin register (idempotent)."""
    warnings.filterwarnings("ignore", message=JOBLIB_SCHEMA_MATCH, category=UserWarning)
    cs = ConfigStore.instance()
    for module in SCHEMA_MODULES:
        importlib.import_module(module).register(cs)
    for plugin in entry_points(group=PLUGIN_GROUP):
        plugin.load()(cs)
    cs.store(name="workbench_schema", node=WorkbenchConfig)
    cs.store(group="dataset", name="synth_stack_schema", node=SynthStackConfig)
    cs.store(group="dataset", name="tiff_stack_schema", node=TiffStackConfig)
    cs.store(group="noise", name="noise_schema", node=NoiseConfig)
    cs.store(group="focus", name="focus_schema", node=FocusConfig)
    cs.store(group="experiment", name="focus_compare_schema", node=FocusCompareConfig)
    cs.store(group="experiment", name="paper_schema", node=PaperConfig)


def non_finite_value(cfg: Any) -> str | None:
    """The first ``key = value`` of the resolved config whose value is a NaN or infinite float, else None.

    No option of the workbench takes NaN or infinity (an unset value is ``null``), and a
    NaN that reaches the simulation or the scores ends in a traceback or a NaN figure,
    so the command line refuses one by its key.
    """

    def walk(node: Any, path: str) -> str | None:
        if isinstance(node, float) and not math.isfinite(node):
            return f"{path} = {node}"
        items = node.items() if isinstance(node, dict) else enumerate(node) if isinstance(node, list) else ()
        for key, value in items:
            found = walk(value, f"{path}.{key}" if path else str(key))
            if found:
                return found
        return None

    return walk(OmegaConf.to_container(cfg, resolve=True), "")
