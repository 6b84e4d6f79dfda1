"""Structured configs: the schema of every Hydra config group.

Each group's YAML files start from the schema stored here (``*_schema`` in
Hydra's ConfigStore), so a mistyped key or a value of the wrong type fails at
start with Hydra's own message. Physical units are in the field names.

The schemas of library parameter sets are derived from the library's dataclasses
and function signatures by :func:`workbench.params.schema`, never written out
again here; only options that exist for the command line alone (which experiment,
which measures, where results go) are dataclasses of their own.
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
from workbench.io.stacks import read_stack
from workbench.params import Extra, schema
from workbench.synth.camera import Camera
from workbench.synth.noise import NoiseSpec
from workbench.synth.optics import Optics
from workbench.synth.stack import default_scene, synth_focus_stack

#: ``dataset.optics`` and ``dataset.camera``: the library's :class:`Optics` and :class:`Camera`.
OpticsConfig = schema(Optics, name="OpticsConfig")
CameraConfig = schema(Camera, name="CameraConfig")

#: ``dataset.scene`` of ``synth_stack``: the keyword parameters of :func:`default_scene`.
SceneConfig = schema(default_scene, name="SceneConfig", exclude=("rng", "camera", "optics"))

#: The ``optics`` and ``camera`` nodes of every synthetic dataset, for a schema's ``extra``.
IMAGING: tuple[Extra, ...] = (
    ("optics", OpticsConfig, OpticsConfig()),
    ("camera", CameraConfig, CameraConfig()),
)


def synthetic(kind: str) -> tuple[Extra, ...]:
    """The config-only keys of a synthetic dataset: its ``kind`` and ``scene_seed`` (null = the run's)."""
    return (("kind", str, kind), ("scene_seed", int | None, None))


#: ``dataset=synth_stack``: a generated focus stack (the paper's Figure 4 geometry by default), the
#: parameters of :func:`synth_focus_stack` with the scene, optics and camera as nested nodes;
#: ``scene_seed`` null = the run's seed.
SynthStackConfig = schema(
    synth_focus_stack,
    name="SynthStackConfig",
    exclude=("scene", "optics", "camera"),
    extra=(*synthetic("synth_stack"), ("scene", SceneConfig, SceneConfig()), *IMAGING),
)

#: ``dataset=tiff_stack``: a recorded stack (multi-page TIFF or a folder of images), the keyword
#: parameters of :func:`workbench.io.read_stack`. ``select`` is the plane of each axis other than
#: the frames' (OME-TIFF, ImageJ hyperstack), e.g. ``{C: 1}``; typed Any so that
#: ``dataset.select={C:1}`` replaces it (Hydra merges an override into a typed dict).
TiffStackConfig = schema(
    read_stack,
    name="TiffStackConfig",
    exclude=("min_frames", "select"),
    extra=(("kind", str, "tiff_stack"), ("path", str, MISSING), ("select", Any, None)),
)

#: ``noise``: additive Gaussian noise, the library's :class:`NoiseSpec` (Eq. 8).
NoiseConfig = schema(NoiseSpec, name="NoiseConfig")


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
    noise: Any = field(default_factory=NoiseConfig)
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
