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

from workbench import constants as K
from workbench.config import IMAGING, synthetic
from workbench.io.sequences import open_sequence
from workbench.params import keyword_defaults, schema
from workbench.synth.sequence import SequenceSpec, synth_sequence
from workbench.tracking.detect import DetectorSpec
from workbench.tracking.linking import TrackerSpec

#: ``dataset=synth_sequence``: a generated tracking sequence, the library's :class:`SequenceSpec`
#: and the scene options of :func:`synth_sequence`, with the optics and camera as nested nodes.
#: ``scene_seed`` null = the run's seed; ``target`` is the truth particle whose track the
#: grasp question follows (null = the one nearest the centre).
SynthSequenceConfig = schema(
    SequenceSpec,
    name="SynthSequenceConfig",
    extra=(
        *synthetic("synth_sequence"),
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
#:   the file's metadata (OME TimeIncrement, PhysicalSizeX/Y; ImageJ finterval, resolution), else
#:   the paper's 0.1 s and 2.494 x 2.491 um/px.
#: * ``select``: the plane of each axis other than the frames' (OME-TIFF, ImageJ hyperstack), e.g.
#:   ``{C: 0}``; typed Any so that ``dataset.select={C:1}`` replaces it.
#: * ``bead_diameter_um``: the particles' diameters [low, high] (um), to check the detector's sizes
#:   (px) against; null: unknown.
#: * ``drift_mm_s``: the fastest drift the recording may hold (mm/s), to check the trackers' search
#:   radii (px per frame) against; default the paper's platform speed; 0 checks nothing.
TiffSequenceConfig = schema(
    open_sequence,
    name="TiffSequenceConfig",
    exclude=("min_frames", "select", "pixel_um"),
    extra=(
        ("kind", str, "tiff_sequence"),
        ("path", str, MISSING),
        ("pixel_um_x", float | None, None),
        ("pixel_um_y", float | None, None),
        ("target", int | None, None),
        ("select", Any, None),
        ("bead_diameter_um", list[float] | None, list(K.BEAD_DIAMETER_UM)),
        ("drift_mm_s", float, K.PLATFORM_SPEED_MM_S),
    ),
)

#: ``experiment.detector``: the library's :class:`DetectorSpec`.
DetectorConfig = schema(DetectorSpec, name="DetectorConfig")

#: ``tracker`` (``configs/tracker/*.yaml``): the library's :class:`TrackerSpec`, PCSS pattern
#: options nested under ``pattern``.
TrackerConfig = schema(TrackerSpec, name="TrackerConfig")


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
