"""Structured configs: the schema of every Hydra config group.

Each group's YAML files start from the schema stored here (``schema/...`` in
Hydra's ConfigStore, see :data:`SCHEMAS`), so a mistyped key or a value of the wrong type fails at
start with Hydra's own message. Physical units are in the field names.

The schemas of library parameter sets are derived from the library's dataclasses
and function signatures by :func:`workbench.params.schema`, never written out
again here; only options that exist for the command line alone (which experiment,
which measures, where results go) are dataclasses of their own. The rig's groups
are in :mod:`workbench.rig.plugin`.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field
from typing import Any

from hydra.core.config_store import ConfigStore
from omegaconf import MISSING, OmegaConf

from workbench import constants as K
from workbench.experiments.datasets import (
    DatasetSource,
    SynthSequenceSource,
    SynthStackSource,
    SynthTwoPlaneSource,
    TiffSequenceSource,
    TiffStackSource,
)
from workbench.focus.depth import estimate_depth
from workbench.focus.registry import PAPER_MEASURES, get_measure
from workbench.focus.search import DriveSpec, coarse_to_fine, global_scan, hill_climb
from workbench.io.sequences import open_sequence
from workbench.io.stacks import open_stack
from workbench.params import Extra, default_of, keyword_defaults, schema
from workbench.synth.camera import Camera
from workbench.synth.noise import NoiseSpec
from workbench.synth.optics import Optics
from workbench.synth.scene import BeadAppearance
from workbench.synth.stack import default_scene, synth_focus_stack
from workbench.synth.tracking_sequence import SequenceSpec, synth_sequence
from workbench.synth.two_plane import synth_two_plane_stack
from workbench.tracking.chunks import ChunkSpec
from workbench.tracking.detect import DetectorSpec
from workbench.tracking.linking import TrackerSpec
from workbench.tracking.motion import TrackSpec
from workbench.tracking.pcss import PatternSpec

# ------------------------------------------------------------- imaging, focus stacks and noise

#: ``dataset.optics`` and ``dataset.camera``: the library's :class:`Optics` and :class:`Camera` (the
#: nodes of these parameter sets wherever they are nested, the rig's too).
OpticsConfig = schema(Optics, name="OpticsConfig", module=__name__)
CameraConfig = schema(Camera, name="CameraConfig", module=__name__)

#: ``dataset.scene`` of ``synth_stack``: the keyword parameters of :func:`default_scene`.
SceneConfig = schema(default_scene, name="SceneConfig", module=__name__, exclude=("rng", "camera", "optics"))

#: The ``optics`` and ``camera`` nodes of every synthetic dataset, for a schema's ``extra``.
IMAGING: tuple[Extra, ...] = (
    ("optics", OpticsConfig, OpticsConfig()),
    ("camera", CameraConfig, CameraConfig()),
)


def source(cls: type[DatasetSource]) -> tuple[Extra, ...]:
    """Return the first keys of a dataset option: ``_target_`` (its class, to instantiate) and ``kind``."""
    return (("_target_", str, f"{cls.__module__}.{cls.__qualname__}"), ("kind", str, cls.kind))


def synthetic(cls: type[DatasetSource]) -> tuple[Extra, ...]:
    """Return the config-only keys of a synthetic dataset: :func:`source`'s, ``scene_seed`` (null: run's)."""
    return (*source(cls), ("scene_seed", int | None, None))


#: ``dataset=synth_stack``: a generated focus stack (the paper's Figure 4 geometry by default), the
#: parameters of :func:`synth_focus_stack` with the scene, optics and camera as nested nodes;
#: ``scene_seed`` null = the run's seed.
SynthStackConfig = schema(
    synth_focus_stack,
    name="SynthStackConfig",
    module=__name__,
    exclude=("scene", "optics", "camera"),
    extra=(*synthetic(SynthStackSource), ("scene", SceneConfig, SceneConfig()), *IMAGING),
)

#: ``dataset=tiff_stack``: a recorded stack (multi-page TIFF or a folder of images), the keyword
#: parameters of :func:`workbench.io.open_stack` (and so of :func:`~workbench.io.read_stack`).
#: ``select`` is the plane of each axis other than the frames' (OME-TIFF, ImageJ hyperstack), e.g.
#: ``{C: 1}``; typed Any so that ``dataset.select={C:1}`` replaces it (Hydra merges an override into
#: a typed dict). ``z_table`` is a CSV of each frame's Z (file,z_um or frame,z_um), for planes at
#: uneven Z; ``true_z_um`` the known focus in um.
TiffStackConfig = schema(
    open_stack,
    name="TiffStackConfig",
    module=__name__,
    exclude=("min_frames", "select"),
    extra=(*source(TiffStackSource), ("path", str, MISSING), ("select", Any, None)),
)

#: ``noise``: additive Gaussian noise, the library's :class:`NoiseSpec` (Eq. 8).
NoiseConfig = schema(NoiseSpec, name="NoiseConfig", module=__name__)


# ---------------------------------------------------------- two planes, depth and focus search

#: ``dataset=synth_two_plane``: tips and particles in focus at different frames (Section 3.3), the
#: keyword parameters of :func:`synth_two_plane_stack` (the paper's 20 frames, tips at 3, beads at
#: 16) with the optics and camera as nested nodes; ``scene_seed`` null = the run's seed.
SynthTwoPlaneConfig = schema(
    synth_two_plane_stack,
    name="SynthTwoPlaneConfig",
    module=__name__,
    exclude=("rng", "optics", "camera"),
    extra=(*synthetic(SynthTwoPlaneSource), *IMAGING),
)


#: ``experiment=depth_estimation``: two-plane identification and depth (Eq. 9, Figures 7-8); the
#: identification's parameters are those of :func:`workbench.focus.depth.estimate_depth`.
#:
#: The tips template is, in order of precedence: the image file ``template`` (a TIFF or image; same
#: dtype as the frames), a crop ``template_box_px`` = [x0, y0, width, height] of frame
#: ``template_frame`` of the (noisy) stack, or, for ``synth_two_plane``, a separate noisy capture at
#: the tips' plane cropped around the jaws. ``step_um`` null = the stack's own z step.
DepthEstimationConfig = schema(
    estimate_depth,
    name="DepthEstimationConfig",
    module=__name__,
    exclude=("step_um",),
    extra=(
        ("name", str, "depth_estimation"),
        ("measure", str, "e_phf2"),
        ("template", str | None, None),
        ("template_frame", int | None, None),
        ("template_box_px", list[int] | None, None),
        ("step_um", float | None, None),
        ("pyramid_levels", int, 2),
        ("save_stack", bool, False),
    ),
)


#: ``experiment.drive`` of ``focus_search``: the library's :class:`DriveSpec` (a stepper behind a
#: gear on the fine focus; positions are focal-plane heights above the well floor, um), and the
#: start position (``start_um`` null = mid-travel).
DriveConfig = schema(
    DriveSpec, name="DriveConfig", module=__name__, extra=(("start_um", float | None, None),)
)


@dataclass
class FocusSearchConfig:
    """``experiment=focus_search``: peak-search strategies on the virtual focus drive.

    Every strategy, with every refinement, runs for each measure at each SNR
    (``snr_db``; null = no noise) on the single-plane scene of the ``dataset`` group
    (true focus at ``dataset.focus_um``) and, with ``two_peak``, on the same scene with
    the tips ``two_peak_offset_um`` above the beads (two maxima) to see which strategies
    survive. [range_min_um, range_max_um] is the search range (focal-plane heights, um;
    it must lie inside the drive's travel). ``found_within_um``: a two-peak search
    "survives" when it ends this close to either plane.

    The strategies' own parameters have the defaults of :mod:`workbench.focus.search`:
    ``scan_step_um`` (:func:`~workbench.focus.search.global_scan`), ``coarse_step_um``
    (:func:`~workbench.focus.search.coarse_to_fine`), ``tol_um`` (hill climbing,
    Fibonacci, golden section and Brent alike), and the hill climb's ``start_um`` and
    ``step_um`` as ``hill_start_um`` (null = mid-range) and ``hill_step_um``: every
    strategy reads the same node, where ``step_um`` alone would not say whose step it is.
    """

    name: str = "focus_search"
    strategies: list[str] = field(
        default_factory=lambda: ["global", "coarse_to_fine", "hill_climb", "fibonacci", "golden", "brent"]
    )
    measures: list[str] = field(default_factory=lambda: ["e_phf2", "normalized_variance", "lapm", "teng"])
    snr_db: list[float | None] = field(default_factory=lambda: [None, 26.0, 15.0])
    refine: list[str] = field(default_factory=lambda: ["none", "parabolic"])
    range_min_um: float = -234.2
    range_max_um: float = 454.2
    scan_step_um: float = default_of(global_scan, "scan_step_um")
    coarse_step_um: float = default_of(coarse_to_fine, "coarse_step_um")
    tol_um: float = default_of(hill_climb, "tol_um")
    hill_start_um: float | None = default_of(hill_climb, "start_um")
    hill_step_um: float = default_of(hill_climb, "step_um")
    two_peak: bool = True
    two_peak_offset_um: float = 288.6
    found_within_um: float = 11.1
    drive: DriveConfig = field(default_factory=DriveConfig)  # type: ignore[valid-type]  # a schema made at import


@dataclass
class FocusNoiseSweepConfig:
    """``experiment=focus_noise_sweep``: measures x SNR x scenes, for one seed or many.

    The SNR comes from the ``noise`` group (``noise=snr noise.snr_db=...``, or
    ``noise=none``), one level per run, so that Hydra's multirun sweeps it with ``seed``;
    or from ``snr_levels`` (a list; ``null`` in it = no noise). The seeds: ``seeds`` (a
    list; null = the run's ``seed``). One run scores every (level, seed) point, with
    the rows the multirun's job ``noise.snr_db=<level> seed=<seed>`` gives, rendering
    each seed's clean scene stacks once for every level: the way to run a big sweep on
    one machine, with ``n_jobs`` joblib workers running the seeds in parallel
    (``prefer``: ``processes`` or ``threads``; -1 = every core; the rows are the same
    whatever ``n_jobs``). ``python -m workbench.collect DIR`` joins the runs of a
    multirun into one table.

    ``scenes``: ``beads`` (beads only), ``tips`` (tips only), ``both`` (tips in the
    beads' plane, ``n_beads`` beads), ``sparse`` and ``dense`` (both, with
    ``sparse_beads`` / ``dense_beads`` beads). ``crop_px`` = [height, width] renders a
    smaller frame (same optics and scene density) for quick sweeps.
    """

    name: str = "focus_noise_sweep"
    scenes: list[str] = field(default_factory=lambda: ["beads", "tips", "both", "sparse", "dense"])
    snr_levels: list[float | None] | None = None
    seeds: list[int] | None = None
    n_jobs: int = 1
    prefer: str = "processes"
    n_beads: int = 25
    sparse_beads: int = 8
    dense_beads: int = 80
    crop_px: list[int] | None = None
    write_curves: bool = True
    figures: bool = True


# ---------------------------------------------------------------------------------- tracking

#: ``dataset.appearance`` of ``synth_sequence``: the library's :class:`BeadAppearance`.
BeadAppearanceConfig = schema(BeadAppearance, name="BeadAppearanceConfig", module=__name__)

#: ``dataset=synth_sequence``: a generated tracking sequence, the library's :class:`SequenceSpec`
#: and the scene options of :func:`synth_sequence`, with the optics and camera as nested nodes.
#: ``scene_seed`` null = the run's seed; ``target`` is the truth particle whose track the
#: grasp question follows (null = the one nearest the centre).
SynthSequenceConfig = schema(
    SequenceSpec,
    name="SynthSequenceConfig",
    module=__name__,
    extra=(
        *synthetic(SynthSequenceSource),
        ("name", str, "synth_sequence"),
        ("target", int | None, None),
        *keyword_defaults(synth_sequence, ("background", "vignetting", "floor_texture")),
        *IMAGING,
    ),
)

#: ``dataset=tiff_sequence``: a recorded sequence (TIFF, image folder or video) and its truth, the
#: keyword parameters of :func:`workbench.io.open_sequence`, with the calibration as two keys.
#:
#: * ``dt_s``, ``pixel_um_x``, ``pixel_um_y``: frame interval (s) and calibration (um/px); null:
#:   the file's metadata (OME PhysicalSizeX/Y, TimeIncrement or the planes' DeltaT; ImageJ
#:   resolution and unit, finterval; Micro-Manager PixelSize_um, Interval_ms; a video's frame
#:   rate), else none: the motion stays in px and frames (no default camera is assumed).
#: * ``select``: the plane of each axis other than the frames' (OME-TIFF, ImageJ hyperstack), e.g.
#:   ``{C: 0}``; typed Any so that ``dataset.select={C:1}`` replaces it.
#: * ``bead_diameter_um``: the particles' diameters [low, high] (um), to check the detector's sizes
#:   (px) against; null: unknown.
#: * ``drift_mm_s``: the fastest drift the recording may hold (mm/s), to check the trackers' search
#:   radii (px per frame) against; null (default): the step measured on the recording's own
#:   detections; 0 checks nothing.
TiffSequenceConfig = schema(
    open_sequence,
    name="TiffSequenceConfig",
    module=__name__,
    exclude=("min_frames", "select", "pixel_um"),
    extra=(
        *source(TiffSequenceSource),
        ("path", str, MISSING),
        ("pixel_um_x", float | None, None),
        ("pixel_um_y", float | None, None),
        ("target", int | None, None),
        ("select", Any, None),
        ("bead_diameter_um", list[float] | None, list(K.BEAD_DIAMETER_UM)),
        ("drift_mm_s", float | None, None),
    ),
)

#: ``experiment.detector``: the library's :class:`DetectorSpec`.
DetectorConfig = schema(DetectorSpec, name="DetectorConfig", module=__name__)

#: The PCSS pattern options of a tracker (``pattern``): the library's :class:`PatternSpec`.
PatternConfig = schema(PatternSpec, name="PatternConfig", module=__name__)

#: ``tracker`` (``configs/tracker/*.yaml``): the library's :class:`TrackerSpec`, PCSS pattern
#: options nested under ``pattern``.
TrackerConfig = schema(TrackerSpec, name="TrackerConfig", module=__name__)


@dataclass
class TrackingCompareConfig:
    """``experiment=tracking_compare``: trackers x sequences with Chenouard scores.

    ``trackers`` is filled from the ``tracker`` group by the experiment's
    defaults list; ``only`` picks a subset by name. ``sequences`` maps a
    sequence name to overrides of the ``dataset`` (a synth_sequence), plus two
    keys of its own: ``sweep`` (a list naming the figures it belongs to:
    ``drift``, ``density``), ``snr_db`` (target SNR, replacing the noise group)
    and ``drop_detections`` (fraction of detections removed at random before
    linking, seeded: a detector that misses beads). ``save_sequences`` also
    writes each generated sequence as ``sequence_<name>.tif`` with
    ``truth_<name>.csv``, readable back with ``dataset=tiff_sequence``.
    """

    name: str = "tracking_compare"
    trackers: dict[str, TrackerConfig] = field(default_factory=dict)  # type: ignore[valid-type]  # made at import
    only: list[str] = field(default_factory=list)
    sequences: dict[str, Any] = field(default_factory=dict)
    only_sequences: list[str] = field(default_factory=list)
    detector: DetectorConfig = field(default_factory=DetectorConfig)  # type: ignore[valid-type]  # made at import
    eps_px: float = 5.0
    #: detectors compared in detection_metrics.csv (with truth); [] skips the comparison
    detector_variants: list[str] = field(
        default_factory=lambda: ["hough_raw", "hough_centroid", "hough_edges", "edges", "zncc"]
    )
    overlay_sequence: str = "paper_drift"
    overlay_tracker: str = "enhanced_pcss"
    overlay_frame: int = 10
    save_sequences: bool = False
    print_table: bool = True
    #: frames detected at once (-1: one per core); the detections are the same whatever it is
    workers: int = 1
    #: where the workers detect: "threads" or "processes" (no shared GIL; a pool to start)
    pool: str = "threads"


#: ``experiment=track``: one recording's tracks, drift and ensemble MSD, the library's
#: :class:`TrackSpec` (linker choice, memory, long-track length, MSD lags), with the detector
#: (``detector`` group: ``auto`` by default) under ``experiment.detector``; ``overlay_frame`` is the
#: frame (from 1) the tracks are drawn over, ``overlay_tail_frames`` the recent path drawn behind
#: each particle in the movie of the tracks; ``workers`` the frames detected at once (-1: one
#: per core; the detections are the same whatever it is), on ``pool`` (``threads`` or ``processes``).
#: What ``experiment=track`` shows beside its tables: the frame of the overlay figure, the summary.
_TRACK_OUTPUT: tuple[Extra, ...] = (
    ("overlay_frame", int, 1),
    ("overlay_tail_frames", int, 10),
    ("print_summary", bool, True),
)
TrackConfig = schema(
    TrackSpec,
    name="TrackConfig",
    module=__name__,
    extra=(
        ("name", str, "track"),
        ("detector", DetectorConfig, DetectorConfig()),
        *_TRACK_OUTPUT,
        ("workers", int, 1),
        ("pool", str, "threads"),
    ),
)

#: ``experiment=track_long``: a long recording tracked in chunks of time, the library's
#: :class:`ChunkSpec` (``chunk_frames``, ``overlap_frames``, ``workers``, ``backend``), with the
#: detector under ``experiment.detector``, the linker's choice as ``experiment=track``'s
#: (``linker``, ``memory_frames``, ``lap_memory_frames``, ``reach_sigmas`` of :class:`TrackSpec`), or a
#: tracker given whole
#: (``experiment.tracker``, a node of the ``tracker`` group; null: chosen).
_TRACK_LONG_EXTRA: tuple[Extra, ...] = (
    ("name", str, "track_long"),
    ("detector", DetectorConfig, DetectorConfig()),
    *(
        (key, type(getattr(TrackSpec, key)), getattr(TrackSpec, key))
        for key in ("linker", "memory_frames", "lap_memory_frames", "reach_sigmas")
    ),
    ("tracker", TrackerConfig | None, None),
)
TrackLongConfig = schema(ChunkSpec, name="TrackLongConfig", module=__name__, extra=_TRACK_LONG_EXTRA)


# ------------------------------------------------------- measures, experiments and the top level


@dataclass
class FocusConfig:
    """Which focus measures to score, and their options.

    ``wavelet`` and ``method`` go to every wavelet measure, ``tenenbaum_threshold`` to
    ``threshold`` of the Tenenbaum gradient; their defaults are the measures' own.
    """

    name: str = "paper"
    measures: list[str] = field(default_factory=lambda: list(PAPER_MEASURES))
    wavelet: str = default_of(get_measure("e_phf2").function, "wavelet")
    method: str = default_of(get_measure("e_phf2").function, "method")
    tenenbaum_threshold: float = default_of(get_measure("tenenbaum").function, "threshold")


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
    #: Progress bars on long work (a sweep's jobs, grasp trials, long recordings) when the output is a
    #: terminal; ``progress=false`` turns them off (they are always off when it is not a terminal).
    progress: bool = True


#: The schema of each option file, stored in Hydra's ConfigStore under ``schema/<key>``, outside
#: the option groups (so a schema is never an option to pick): ``configs/dataset/synth_stack.yaml``
#: starts from ``/schema/dataset/synth_stack@_here_``; every option of the ``noise``, ``focus`` and
#: ``tracker`` groups from that group's one schema (``/schema/noise@_here_``).
SCHEMAS: dict[str, type] = {
    "dataset/synth_stack": SynthStackConfig,
    "dataset/tiff_stack": TiffStackConfig,
    "dataset/synth_two_plane": SynthTwoPlaneConfig,
    "dataset/synth_sequence": SynthSequenceConfig,
    "dataset/tiff_sequence": TiffSequenceConfig,
    "noise": NoiseConfig,
    "focus": FocusConfig,
    "tracker": TrackerConfig,
    "experiment/focus_compare": FocusCompareConfig,
    "experiment/paper": PaperConfig,
    "experiment/depth_estimation": DepthEstimationConfig,
    "experiment/focus_search": FocusSearchConfig,
    "experiment/focus_noise_sweep": FocusNoiseSweepConfig,
    "experiment/tracking_compare": TrackingCompareConfig,
    "experiment/track": TrackConfig,
    "experiment/track_long": TrackLongConfig,
    "detector": DetectorConfig,
}

#: ``configs/hydra/launcher/joblib.yaml`` has the name of the joblib plugin's own schema, so
#: Hydra validates it against that schema (which is what it should do) and warns that matching
#: a schema by name is deprecated. The warning is about Hydra's mechanism, not about the
#: user's config; this is the message it starts with.
JOBLIB_SCHEMA_MATCH = r"\s*'hydra/launcher/joblib' is validated against ConfigStore schema with the same name"


def register_configs() -> None:
    """Store the schemas, the rig's (:data:`workbench.rig.plugin.RIG_SCHEMAS`) too, in Hydra's ConfigStore.

    Idempotent: storing a schema again replaces it with itself.
    """
    from workbench.rig.plugin import RIG_SCHEMAS  # the rig's schemas nest the workbench's

    warnings.filterwarnings("ignore", message=JOBLIB_SCHEMA_MATCH, category=UserWarning)
    cs = ConfigStore.instance()
    cs.store(name="workbench_schema", node=WorkbenchConfig)
    store_schemas(cs, {**SCHEMAS, **RIG_SCHEMAS})


def store_schemas(cs: ConfigStore, schemas: dict[str, type]) -> None:
    """Store ``schemas`` (``"group/option"`` or ``"group"`` -> schema) under ``schema/`` in ``cs``."""
    for key, node in schemas.items():
        group, _, name = key.rpartition("/")
        cs.store(group=f"schema/{group}".rstrip("/"), name=name, node=node)


def non_finite_value(cfg: Any) -> str | None:
    """Return the first ``key = value`` of the resolved config whose value is NaN or infinite, else None.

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
