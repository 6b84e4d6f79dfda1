"""Structured configs of the tracking stage: sequences, detector, trackers, ``tracking_compare``.

Registered through :data:`workbench.config.SCHEMA_MODULES`; YAML files in
``configs/dataset/{synth_sequence,tiff_sequence}.yaml``, ``configs/tracker/*.yaml``
and ``configs/experiment/tracking_compare.yaml`` start from these schemas.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from hydra.core.config_store import ConfigStore
from omegaconf import MISSING

from workbench.config import CameraConfig, OpticsConfig
from workbench.errors import ConfigError, require_range
from workbench.synth.sequence import SequenceSpec
from workbench.tracking.detect import DetectorSpec
from workbench.tracking.linking import TrackerSpec
from workbench.tracking.pcss import PatternSpec


@dataclass
class SynthSequenceConfig:
    """``dataset=synth_sequence``: a generated tracking sequence (see :class:`SequenceSpec`)."""

    kind: str = "synth_sequence"
    name: str = "synth_sequence"
    n_frames: int = 30
    n_beads: int = 25
    n_pairs: int = 0
    n_clusters: int = 0
    cluster_size: int = 3
    diameter_um: list[float] = field(default_factory=lambda: [30.0, 50.0])
    drift_mm_s: float = 0.6
    drift_angle_deg: float = 0.0
    dt_s: float = 0.1
    rotation_deg_per_frame: float = 0.0
    shear_per_frame: float = 0.0
    jitter_px: float = 0.5
    vibration_px: float = 0.0
    defocus_sd_um: float = 3.0
    focus_um: float = 20.0
    with_tips: bool = False
    tips_z_um: float = 20.0
    scene_seed: int | None = None
    target: int | None = None
    background: float = 0.595
    vignetting: float = 0.06
    floor_texture: float = 0.02
    optics: OpticsConfig = field(default_factory=OpticsConfig)
    camera: CameraConfig = field(default_factory=CameraConfig)


@dataclass
class TiffSequenceConfig:
    """``dataset=tiff_sequence``: a recorded sequence (TIFF, image folder or video) and its truth."""

    kind: str = "tiff_sequence"
    path: str = MISSING
    truth: str | None = None
    name: str | None = None
    #: frame interval (s) and calibration (um/px); null: the file's metadata (OME TimeIncrement,
    #: PhysicalSizeX/Y; ImageJ finterval, resolution), else the paper's 0.1 s and 2.494 x 2.491
    dt_s: float | None = None
    pixel_um_x: float | None = None
    pixel_um_y: float | None = None
    target: int | None = None
    #: plane of each axis other than the frames' (OME-TIFF, ImageJ hyperstack), e.g. {C: 0}; Any,
    #: so that ``dataset.select={C:1}`` replaces it (Hydra merges an override into a typed dict)
    select: Any = None
    #: bits the camera digitised when fewer than the file's type holds (12 for 12-bit data in a
    #: 16-bit TIFF); null = the file's OME SignificantBits, else the type's own range
    bit_depth: int | None = None
    #: which image series of a TIFF holding several (a multi-position acquisition: 0, 1, ...)
    series: int | None = None
    #: the particles' diameters [low, high] (um), to check the detector's sizes (px) against; null: unknown
    bead_diameter_um: list[float] | None = field(default_factory=lambda: [30.0, 50.0])
    #: the fastest drift the recording may hold (mm/s), to check the trackers' search radii (px per
    #: frame) against; default the paper's platform speed; 0 checks nothing
    drift_mm_s: float = 0.6


@dataclass
class DetectorConfig:
    """Bead detector (see :class:`workbench.tracking.detect.DetectorSpec`)."""

    kind: str = "hough"
    radius_px: list[float] = field(default_factory=lambda: [5.0, 11.0])
    min_dist_px: float = 9.0
    canny_high: float = 60.0
    accumulator: float = 14.0
    blur_sigma_px: float = 1.5
    refine: str = "edges"
    refine_iterations: int = 3
    snap_edges_px: float = 1.5
    min_zncc: float = 0.3
    template_half_px: int = 12


@dataclass
class TrackerConfig:
    """One tracker (see :class:`workbench.tracking.linking.TrackerSpec`); ``configs/tracker/*.yaml``."""

    kind: str = "enhanced_pcss"
    search_radius_px: float = 70.0
    predict: str = "none"
    neighbours: str = "radius"
    radius_px: float = 150.0
    k: int = 8
    eps_r_px: float = 5.0
    eps_theta_deg: float = 5.0
    normalisation: str = "s_over_m"
    rho: float = 0.7
    min_neighbours: int = 3
    fallback_radius_px: float = 12.0
    template_half_px: int = 13
    template_update: str = "first"
    pyramid_levels: int = 2
    min_zncc: float = 0.5
    snap_px: float = 5.0
    trackpy_predictor: str = "none"
    trackpy_memory: int = 0
    trackpy_adaptive_stop: float = 2.0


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
    trackers: dict[str, TrackerConfig] = field(default_factory=dict)
    only: list[str] = field(default_factory=list)
    sequences: dict[str, Any] = field(default_factory=dict)
    only_sequences: list[str] = field(default_factory=list)
    detector: DetectorConfig = field(default_factory=DetectorConfig)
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


def register(cs: ConfigStore) -> None:
    """Store the tracking schemas in Hydra's ConfigStore."""
    cs.store(group="dataset", name="synth_sequence_schema", node=SynthSequenceConfig)
    cs.store(group="dataset", name="tiff_sequence_schema", node=TiffSequenceConfig)
    cs.store(group="tracker", name="tracker_schema", node=TrackerConfig)
    cs.store(group="experiment", name="tracking_compare_schema", node=TrackingCompareConfig)


def sequence_spec(cfg: Any) -> SequenceSpec:
    """A :class:`SequenceSpec` from a ``synth_sequence`` config node."""
    require_range(cfg.diameter_um, "dataset.diameter_um")
    return SequenceSpec(
        n_frames=int(cfg.n_frames),
        n_beads=int(cfg.n_beads),
        n_pairs=int(cfg.n_pairs),
        n_clusters=int(cfg.n_clusters),
        cluster_size=int(cfg.cluster_size),
        diameter_um=(float(cfg.diameter_um[0]), float(cfg.diameter_um[1])),
        drift_mm_s=float(cfg.drift_mm_s),
        drift_angle_deg=float(cfg.drift_angle_deg),
        dt_s=float(cfg.dt_s),
        rotation_deg_per_frame=float(cfg.rotation_deg_per_frame),
        shear_per_frame=float(cfg.shear_per_frame),
        jitter_px=float(cfg.jitter_px),
        vibration_px=float(cfg.vibration_px),
        defocus_sd_um=float(cfg.defocus_sd_um),
        focus_um=float(cfg.focus_um),
        with_tips=bool(cfg.with_tips),
        tips_z_um=float(cfg.tips_z_um),
    )


def detector_spec(cfg: Any) -> DetectorSpec:
    """A :class:`DetectorSpec` from a detector config node."""
    if len(cfg.radius_px) != 2:
        raise ConfigError(f"detector radius_px must be [low, high] (px); got {list(cfg.radius_px)}")
    return DetectorSpec(
        kind=str(cfg.kind),
        radius_px=(float(cfg.radius_px[0]), float(cfg.radius_px[1])),
        min_dist_px=float(cfg.min_dist_px),
        canny_high=float(cfg.canny_high),
        accumulator=float(cfg.accumulator),
        blur_sigma_px=float(cfg.blur_sigma_px),
        refine=str(cfg.refine),
        refine_iterations=int(cfg.refine_iterations),
        snap_edges_px=float(cfg.snap_edges_px),
        min_zncc=float(cfg.min_zncc),
        template_half_px=int(cfg.template_half_px),
    )


def tracker_spec(cfg: Any) -> TrackerSpec:
    """A :class:`TrackerSpec` from a tracker config node."""
    return TrackerSpec(
        kind=str(cfg.kind),
        search_radius_px=float(cfg.search_radius_px),
        predict=str(cfg.predict),
        pattern=PatternSpec(
            neighbours=str(cfg.neighbours),
            radius_px=float(cfg.radius_px),
            k=int(cfg.k),
            eps_r_px=float(cfg.eps_r_px),
            eps_theta_deg=float(cfg.eps_theta_deg),
            normalisation=str(cfg.normalisation),
        ),
        rho=float(cfg.rho),
        min_neighbours=int(cfg.min_neighbours),
        fallback_radius_px=float(cfg.fallback_radius_px),
        template_half_px=int(cfg.template_half_px),
        template_update=str(cfg.template_update),
        pyramid_levels=int(cfg.pyramid_levels),
        min_zncc=float(cfg.min_zncc),
        snap_px=float(cfg.snap_px),
        trackpy_predictor=str(cfg.trackpy_predictor),
        trackpy_memory=int(cfg.trackpy_memory),
        trackpy_adaptive_stop=float(cfg.trackpy_adaptive_stop),
    )
