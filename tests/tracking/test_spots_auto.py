"""detector=auto pinned: spot sizes by scale space; the paper's beads and bright-field rings go to Hough."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
import pytest
from scipy.spatial import cKDTree

from workbench.synth import Camera, NoiseSpec, Optics, SequenceSpec, synth_sequence
from workbench.synth.bright_field import BrightFieldBeadSpec, bead_with_distractor
from workbench.synth.scene import BeadAppearance
from workbench.tracking import DetectorSpec, locate
from workbench.tracking.spots import choose_detector, resolve, spot_disk_px

BRIGHTFIELD = Path(__file__).resolve().parents[1] / "data" / "brightfield"


def _gaussian_spots(radius_px: float, contrast: float, shape=(240, 320), seed=0):
    """Spots of radius ``radius_px`` (2 sigma) on a grid 6 radii apart, jittered, 1% noise."""
    rng = np.random.default_rng(seed)
    sigma, step = radius_px / 2.0, max(6.0 * radius_px, 14.0)
    gx, gy = np.meshgrid(np.arange(step, shape[1] - step, step), np.arange(step, shape[0] - step, step))
    xy = np.column_stack([gx.ravel(), gy.ravel()]) + rng.uniform(-0.5, 0.5, (gx.size, 2))
    yy, xx = np.mgrid[0 : shape[0], 0 : shape[1]]
    frame = np.full(shape, 0.5)
    for x0, y0 in xy:
        frame += contrast * np.exp(-((xx - x0) ** 2 + (yy - y0) ** 2) / (2 * sigma**2))
    return np.clip(frame + rng.normal(0, 0.01, shape), 0, 1), xy


@pytest.mark.parametrize("radius", [2, 3, 4, 6])
@pytest.mark.parametrize(("contrast", "polarity"), [(0.3, "bright"), (-0.3, "dark")])
def test_spot_radius_is_twice_the_scale_space_scale(radius, contrast, polarity):
    frame, xy = _gaussian_spots(radius, contrast)
    choice = choose_detector(frame)
    assert (choice.kind, choice.polarity) == ("spots", polarity)
    assert choice.radius_px == pytest.approx(radius, rel=0.1)
    found = locate(frame, detector=DetectorSpec(kind="auto"))
    d, _ = cKDTree(found[["x_px", "y_px"]].to_numpy()).query(xy)
    assert len(found) == len(xy) and np.median(d) < 0.2


def test_the_centroid_disk_stays_within_the_spots_visible_extent():
    assert spot_disk_px(4.0) == 5.0 and spot_disk_px(4.9, extent_px=2.0) == 4.0 and spot_disk_px(0.5) == 2.0


@pytest.mark.parametrize("n_beads", [40, 150])
def test_the_papers_beads_go_to_hough(n_beads):
    seq = synth_sequence(SequenceSpec(n_frames=3, n_beads=n_beads), rng=np.random.default_rng([0, n_beads]),
                         noise=NoiseSpec(), noise_rng=np.random.default_rng([1, n_beads]))  # fmt: skip
    choice = choose_detector(seq.frames)
    assert choice.kind == "hough" and 6.0 <= choice.radius_px <= 11.0


def test_brightfield_rings_go_to_hough():
    frames = np.stack([cv2.imread(str(p), cv2.IMREAD_GRAYSCALE) for p in sorted(BRIGHTFIELD.glob("*.png"))])
    choice = choose_detector(frames)
    assert (choice.kind, choice.polarity) == ("hough", "both")


def test_defocused_dense_colloids_are_sized_by_scale_not_by_threshold():
    """The walkthrough-like field: 600 dark 1 um colloids 2 um out of focus on 640 x 424, 26 dB."""
    spec = SequenceSpec(n_frames=1, n_beads=600, diameter_um=(1.0, 1.0), drift_mm_s=0.0, jitter_px=0.0,
                        dt_s=0.04171, brownian=True, min_gap_um=0.5, defocus_sd_um=0.5, focus_um=2.5,
                        appearance=BeadAppearance(-0.8, 0.22, -0.8, -0.8))  # fmt: skip
    seq = synth_sequence(spec, rng=np.random.default_rng(0), optics=Optics(na=0.4, pixel_um_x=0.3509,
                         pixel_um_y=0.3509), camera=Camera(640, 424), noise=NoiseSpec(),
                         noise_rng=np.random.default_rng(1))  # fmt: skip
    choice = choose_detector(seq.frames)
    assert choice.kind == "spots" and 3.0 <= choice.radius_px <= 3.6 and choice.disk_px == 4.0
    assert choice.spot_share >= 0.9  # clearly spots: resolve looks for no large bead
    spec_px, _ = resolve(DetectorSpec(kind="auto"), seq.frames)
    found = locate(seq.frames[0], detector=spec_px)
    truth = seq.truth[seq.truth["frame"] == 1][["x", "y"]].to_numpy()
    d, _ = cKDTree(found[["x_px", "y_px"]].to_numpy()).query(truth)
    assert (d < 1.5).sum() >= 450 and len(found) <= (d < 1.5).sum() + 10


def test_a_bead_rims_contrast_is_no_spots_share():
    """A bright-field bead of 15 px beside a cell: its rim holds the contrast, no blob of spot size."""
    spec = BrightFieldBeadSpec(radius_px=15.0, distractor="body", n_frames=1)
    frames, _ = bead_with_distractor(spec, seed=3)
    assert choose_detector(frames).spot_share <= 0.1
