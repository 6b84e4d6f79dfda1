"""Structured configs of the focus-evaluation stage , registered through ``SCHEMA_MODULES``.

* ``dataset=synth_two_plane``: a downward scan through the gripper tips and the beads
  (:mod:`workbench.synth.two_plane`; the paper's 20 frames, tips at 3, beads at 16).
* ``experiment=depth_estimation``, ``experiment=focus_search``,
  ``experiment=focus_noise_sweep``: the schemas of those experiments.

Physical units are in the field names; frames are numbered from 1.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from hydra.core.config_store import ConfigStore

from workbench import constants as K
from workbench.config import IMAGING, synthetic
from workbench.focus.depth import estimate_depth
from workbench.focus.search import DriveSpec
from workbench.params import schema
from workbench.synth.two_plane import synth_two_plane_stack

#: ``dataset=synth_two_plane``: tips and particles in focus at different frames (Section 3.3), the
#: keyword parameters of :func:`synth_two_plane_stack` (the paper's 20 frames, tips at 3, beads at
#: 16) with the optics and camera as nested nodes; ``scene_seed`` null = the run's seed.
SynthTwoPlaneConfig = schema(
    synth_two_plane_stack,
    name="SynthTwoPlaneConfig",
    exclude=("rng", "optics", "camera"),
    extra=(*synthetic("synth_two_plane"), *IMAGING),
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
DriveConfig = schema(DriveSpec, name="DriveConfig", extra=(("start_um", float | None, None),))


@dataclass
class FocusSearchConfig:
    """``experiment=focus_search``: peak-search strategies on the virtual focus drive.

    Every strategy, with every refinement, runs for each measure at each SNR
    (``snr_db``; null = no noise) on the single-plane scene of the ``dataset`` group
    (true focus at ``dataset.focus_um``) and, with ``two_peak``, on the same scene with
    the tips ``two_peak_offset_um`` above the beads (two maxima) to see which strategies
    survive. [range_min_um, range_max_um] is the search range (focal-plane heights, um;
    it must lie inside the drive's travel). ``hill_start_um`` null = mid-range.
    ``found_within_um``: a two-peak search "survives" when it ends this close to either plane.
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
    scan_step_um: float = K.M_OBJECT_LEN_UM
    coarse_step_um: float = 88.8
    tol_um: float = 2.0
    hill_start_um: float | None = None
    hill_step_um: float = 44.4
    two_peak: bool = True
    two_peak_offset_um: float = 288.6
    found_within_um: float = 11.1
    drive: DriveConfig = field(default_factory=DriveConfig)


@dataclass
class FocusNoiseSweepConfig:
    """``experiment=focus_noise_sweep``: measures x SNR x scenes for one seed.

    The SNR comes from the ``noise`` group (``noise=snr noise.snr_db=...``, or
    ``noise=none``), one level per run, so that Hydra's multirun sweeps it with ``seed``;
    or, faster, from ``snr_levels`` (a list; ``null`` in it = no noise): then one run
    renders each clean scene stack once and reuses it for every level.
    ``python -m workbench.collect DIR`` joins the runs of a sweep into one table.

    ``scenes``: ``beads`` (beads only), ``tips`` (tips only), ``both`` (tips in the
    beads' plane, ``n_beads`` beads), ``sparse`` and ``dense`` (both, with
    ``sparse_beads`` / ``dense_beads`` beads). ``crop_px`` = [height, width] renders a
    smaller frame (same optics and scene density) for quick sweeps.
    """

    name: str = "focus_noise_sweep"
    scenes: list[str] = field(default_factory=lambda: ["beads", "tips", "both", "sparse", "dense"])
    snr_levels: list[float | None] | None = None
    n_beads: int = 25
    sparse_beads: int = 8
    dense_beads: int = 80
    crop_px: list[int] | None = None
    write_curves: bool = True
    figures: bool = True


def register(cs: ConfigStore) -> None:
    """Store this stage's schemas (called by :func:`workbench.config.register_configs`)."""
    cs.store(group="dataset", name="synth_two_plane_schema", node=SynthTwoPlaneConfig)
    cs.store(group="experiment", name="depth_estimation_schema", node=DepthEstimationConfig)
    cs.store(group="experiment", name="focus_search_schema", node=FocusSearchConfig)
    cs.store(group="experiment", name="focus_noise_sweep_schema", node=FocusNoiseSweepConfig)
