"""Every config group builds the library's objects with the library's own defaults.

The schemas are derived from the library's dataclasses and signatures
(:mod:`workbench.params`); these tests compose every option of every group through
Hydra, as the command line does, and compare each node with the library's
definition, independently of the derivation: every parameter is present, and every
value the option's YAML file does not set is the library's default.
"""

from __future__ import annotations

import dataclasses
import inspect
from pathlib import Path
from typing import Any

import pytest
from hydra import compose, initialize_config_dir
from omegaconf import OmegaConf

from workbench.cli import CONFIG_DIR
from workbench.focus.depth import estimate_depth
from workbench.focus.search import DriveSpec
from workbench.io.sequences import open_sequence
from workbench.io.stacks import read_stack
from workbench.params import build
from workbench.rig.grasp import GraspSpec
from workbench.rig.mmcore import MMCoreSpec
from workbench.rig.plugin import CONDITION_FIELDS
from workbench.rig.sim.world import WorldSpec
from workbench.synth import Camera, NoiseSpec, Optics, SequenceSpec
from workbench.synth.stack import default_scene, synth_focus_stack
from workbench.synth.tracking_sequence import synth_sequence
from workbench.synth.two_plane import synth_two_plane_stack
from workbench.tracking.detect import DetectorSpec
from workbench.tracking.linking import TrackerSpec
from workbench.tracking.motion import TrackSpec

CONFIGS = Path(CONFIG_DIR)


def _compose(overrides: list[str]) -> Any:
    with initialize_config_dir(config_dir=CONFIG_DIR, version_base="1.3"):
        return compose(config_name="config", overrides=overrides)


def _as_config(value: Any) -> Any:
    """A library default in config form, computed apart from workbench.params: tuples as lists."""
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return {f.name: _as_config(getattr(value, f.name)) for f in dataclasses.fields(value) if f.init}
    if isinstance(value, tuple | list):
        return [_as_config(v) for v in value]
    return value


def _library_defaults(source: Any, exclude: tuple[str, ...] = ()) -> dict[str, Any]:
    if dataclasses.is_dataclass(source):
        return {k: v for k, v in _as_config(source()).items() if k not in exclude}
    return {
        name: _as_config(p.default)
        for name, p in inspect.signature(source).parameters.items()
        if p.default is not p.empty and name not in exclude
    }


def _set_by_file(path: Path, *keys: str) -> dict[str, Any]:
    """The values an option's YAML file sets itself (under ``keys``), without its defaults list."""
    raw = OmegaConf.to_container(OmegaConf.load(path))
    raw.pop("defaults", None)
    for key in keys:
        raw = raw.get(key, {})
    return raw


def _check(node: Any, source: Any, set_by_file: dict[str, Any], *, exclude: tuple[str, ...] = ()) -> None:
    """Every parameter of ``source`` is in ``node``; each one the file does not set has its default."""
    values = OmegaConf.to_container(node, resolve=True)
    defaults = _library_defaults(source, exclude)
    missing = sorted(set(defaults) - set(values))
    assert not missing, f"{getattr(source, '__name__', source)} parameters missing from the config: {missing}"
    for name, default in defaults.items():
        given = set_by_file.get(name, None)
        if isinstance(default, dict):  # a nested parameter set
            nested = type(getattr(source(), name)) if dataclasses.is_dataclass(source) else None
            if nested is not None:
                _check(node[name], nested, given or {})
            continue
        expected = given if name in set_by_file else default
        assert values[name] == expected, f"{name}: config {values[name]!r}, expected {expected!r}"


def _options(group: str) -> list[str]:
    return sorted(p.stem for p in (CONFIGS / group).glob("*.yaml"))


# ------------------------------------------------------------------------------------------ dataset


def test_synth_stack_is_the_library_stack_scene_optics_and_camera():
    cfg = _compose(["dataset=synth_stack"])
    ds = cfg.dataset
    _check(ds, synth_focus_stack, {}, exclude=("scene", "optics", "camera"))
    _check(ds.scene, default_scene, {}, exclude=("rng", "camera", "optics"))
    _check(ds.optics, Optics, {})
    _check(ds.camera, Camera, {})
    assert build(Optics, ds.optics) == Optics() and build(Camera, ds.camera) == Camera()


def test_synth_two_plane_is_the_library_two_plane_stack():
    ds = _compose(["experiment=depth_estimation", "dataset=synth_two_plane"]).dataset
    _check(ds, synth_two_plane_stack, {}, exclude=("rng", "optics", "camera"))
    _check(ds.optics, Optics, {})


def test_synth_sequence_is_the_library_sequence_spec():
    ds = _compose(["experiment=tracking_compare"]).dataset
    _check(ds, SequenceSpec, {})
    assert build(SequenceSpec, ds) == SequenceSpec()
    for name in ("background", "vignetting", "floor_texture"):
        assert ds[name] == inspect.signature(synth_sequence).parameters[name].default


@pytest.mark.parametrize(("option", "reader"), [("tiff_stack", read_stack), ("tiff_sequence", open_sequence)])
def test_recorded_datasets_carry_the_readers_parameters(option, reader):
    ds = _compose([f"dataset={option}", "dataset.path=x.tif"]).dataset
    _check(ds, reader, {}, exclude=("min_frames", "select", "pixel_um"))
    assert ds.path == "x.tif"


# -------------------------------------------------------------------------------------------- noise


@pytest.mark.parametrize("option", _options("noise"))
def test_noise_options_build_the_library_noise(option):
    cfg = _compose([f"noise={option}"])
    set_by_file = _set_by_file(CONFIGS / "noise" / f"{option}.yaml")
    _check(cfg.noise, NoiseSpec, set_by_file)
    assert build(NoiseSpec, cfg.noise) == dataclasses.replace(NoiseSpec(), **set_by_file)


# ---------------------------------------------------------------------------------------- trackers


@pytest.mark.parametrize("option", _options("tracker"))
def test_tracker_options_build_the_library_tracker(option):
    cfg = _compose(["experiment=tracking_compare"])
    if option not in cfg.experiment.trackers:  # an option the comparison does not run (lap)
        cfg = _compose(["experiment=tracking_compare", f"+tracker@experiment.trackers.{option}={option}"])
    node = cfg.experiment.trackers[option]
    set_by_file = _set_by_file(CONFIGS / "tracker" / f"{option}.yaml")
    _check(node, TrackerSpec, set_by_file)
    spec = build(TrackerSpec, node)
    pattern = dataclasses.replace(TrackerSpec().pattern, **set_by_file.pop("pattern", {}))
    assert spec == dataclasses.replace(TrackerSpec(), pattern=pattern, **set_by_file)


def test_detector_is_the_library_detector():
    cfg = _compose(["experiment=tracking_compare"])
    _check(cfg.experiment.detector, DetectorSpec, {})
    assert build(DetectorSpec, cfg.experiment.detector) == DetectorSpec()


@pytest.mark.parametrize("option", _options("detector"))
def test_detector_options_build_the_library_detector(option):
    cfg = _compose(["experiment=track", f"detector={option}"])
    set_by_file = _set_by_file(CONFIGS / "detector" / f"{option}.yaml", "experiment", "detector")
    _check(cfg.experiment.detector, DetectorSpec, set_by_file)
    spec = build(DetectorSpec, cfg.experiment.detector)
    set_by_file = {k: tuple(v) if isinstance(v, list) else v for k, v in set_by_file.items()}
    assert spec == dataclasses.replace(DetectorSpec(), **set_by_file)


def test_track_experiment_is_the_library_track_spec():
    cfg = _compose(["experiment=track"])
    _check(cfg.experiment, TrackSpec, _set_by_file(CONFIGS / "experiment" / "track.yaml", "experiment"))
    assert build(TrackSpec, cfg.experiment) == TrackSpec()
    assert build(DetectorSpec, cfg.experiment.detector).kind == "auto"
    assert cfg.dataset.kind == "tiff_sequence"


# ------------------------------------------------------------------------------------- experiments


def test_focus_search_drive_is_the_library_drive_and_holds_the_range():
    exp = _compose(["experiment=focus_search"]).experiment
    _check(exp.drive, DriveSpec, {})
    drive = build(DriveSpec, exp.drive)
    assert drive == DriveSpec()
    # the experiment's default range lies inside the library's own default travel
    assert drive.travel_min_um <= exp.range_min_um < exp.range_max_um <= drive.travel_max_um


def test_depth_estimation_is_the_library_rule():
    exp = _compose(["experiment=depth_estimation", "dataset=synth_two_plane"]).experiment
    _check(exp, estimate_depth, {}, exclude=("step_um",))


# --------------------------------------------------------------------------------------------- rig


@pytest.mark.parametrize("option", _options("rig"))
def test_rig_options_build_the_library_rig(option):
    cfg = _compose(["experiment=grasp_trials", f"rig={option}"])
    set_by_file = _set_by_file(CONFIGS / "rig" / f"{option}.yaml")
    if cfg.rig.kind == "sim":
        _check(cfg.rig, WorldSpec, set_by_file, exclude=CONDITION_FIELDS)
        assert build(WorldSpec, cfg.rig) == WorldSpec()
    elif cfg.rig.kind == "mmcore_sim":  # the world of rig=sim, and the Micro-Manager backend's settings
        _check(cfg.rig, WorldSpec, set_by_file, exclude=CONDITION_FIELDS)
        assert build(WorldSpec, cfg.rig) == WorldSpec()
        _check(cfg.rig.core, MMCoreSpec, set_by_file.get("core", {}))
        assert build(MMCoreSpec, cfg.rig.core) == MMCoreSpec()
    elif cfg.rig.kind == "mmcore_replay":  # a recording (rig.replay) and the backend's settings, no file
        from workbench.rig.replay import ReplaySpec

        _check(cfg.rig, MMCoreSpec, set_by_file, exclude=("config_file", "adapter_path"))
        _check(cfg.rig.replay, ReplaySpec, set_by_file.get("replay", {}))
        assert build(ReplaySpec, cfg.rig.replay) == ReplaySpec()
    else:
        set_by_file.pop("config_file", None)  # an interpolation of the environment
        _check(cfg.rig, MMCoreSpec, set_by_file, exclude=("config_file",))


def test_grasp_procedure_is_the_library_procedure_and_conditions_the_worlds():
    exp = _compose(["experiment=grasp_trials"]).experiment
    _check(exp.grasp, GraspSpec, {})
    assert build(GraspSpec, exp.grasp) == GraspSpec()
    world = WorldSpec()
    assert list(exp.speeds_mm_s) == [world.speed_mm_s]
    assert list(exp.concentrations_per_mm2) == [world.concentration_per_mm2]
    assert list(exp.adhesions) == [world.adhesion] and list(exp.jitters_px) == [world.jitter_px]


def test_a_nested_override_reaches_the_library_object():
    cfg = _compose(["experiment=tracking_compare", "experiment.trackers.pcss.pattern.radius_px=90"])
    assert build(TrackerSpec, cfg.experiment.trackers.pcss).pattern.radius_px == 90.0
    cfg = _compose(["experiment=grasp_trials", "experiment.grasp.tracker.kind=pcss", "rig.optics.na=0.13"])
    assert build(GraspSpec, cfg.experiment.grasp).tracker.kind == "pcss"
    assert build(WorldSpec, cfg.rig).optics.na == 0.13


# ------------------------------------------------------------------------- defaults in one place


def test_focus_search_strategies_take_the_librarys_defaults():
    from workbench.focus import search

    exp = _compose(["experiment=focus_search"]).experiment
    signature = {fn: inspect.signature(fn).parameters for fn in (search.global_scan, search.coarse_to_fine)}
    assert exp.scan_step_um == signature[search.global_scan]["scan_step_um"].default
    assert exp.coarse_step_um == signature[search.coarse_to_fine]["coarse_step_um"].default
    hill = inspect.signature(search.hill_climb).parameters
    assert (exp.hill_step_um, exp.hill_start_um) == (hill["step_um"].default, hill["start_um"].default)
    for strategy in (search.hill_climb, search.fibonacci_search, search.golden_section, search.brent):
        assert exp.tol_um == inspect.signature(strategy).parameters["tol_um"].default


def test_focus_group_options_are_every_measures_own_defaults():
    from workbench.focus import available_measures, get_measure

    focus = _compose(["focus=all"]).focus
    keys = {"wavelet": "wavelet", "method": "method", "threshold": "tenenbaum_threshold"}
    seen = set()
    for name in available_measures():
        params = inspect.signature(get_measure(name).function).parameters
        for option, key in keys.items():
            if option in params:
                assert focus[key] == params[option].default, (name, option)
                seen.add(option)
    assert seen == set(keys)


def test_the_papers_speed_and_sampling_are_one_constant_each():
    from workbench import constants as K
    from workbench.rig.trials import Condition
    from workbench.tracking.linking import PAPER_DRIFT_MM_S

    world, sequence = WorldSpec(), SequenceSpec()
    assert world.speed_mm_s == sequence.drift_mm_s == PAPER_DRIFT_MM_S == K.PLATFORM_SPEED_MM_S
    assert GraspSpec().sampling_s == world.sampling_s == sequence.dt_s == K.SAMPLING_S
    condition = Condition()
    for name in CONDITION_FIELDS:
        assert getattr(condition, name) == getattr(world, name), name
    # the two jitter models (constants.py says why): fixed in the sequences, speed-dependent in the world
    assert sequence.jitter_px == K.SEQUENCE_JITTER_PX
    assert (world.jitter_px, world.jitter_px_per_mm_s) == (K.REST_JITTER_PX, K.JITTER_PX_PER_MM_S)
