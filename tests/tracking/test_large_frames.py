"""Large frames: more edge points than one OpenCV map holds, the large-bead search on a central window."""

from __future__ import annotations

import numpy as np
import pytest

import workbench as wb
from workbench.synth import Camera, NoiseSpec
from workbench.synth.bright_field import BrightFieldBeadSpec, bead_with_distractor
from workbench.synth.tracking_sequence import SequenceSpec, synth_sequence
from workbench.tracking.circle_fit import edge_points
from workbench.tracking.detect import DetectorSpec
from workbench.tracking.spots import PROBE_SIDE_PX, resolve


def test_edge_points_beyond_one_remap_map_are_those_of_a_smaller_crop():
    rng = np.random.default_rng(5)
    big = rng.integers(0, 256, (700, 700), dtype=np.uint8)  # noise: edges nearly everywhere
    whole = edge_points(big, 60.0)
    assert whole.xy.shape[0] > 2 * 32767  # the points go to remap as rows, not as one column
    crop = edge_points(big[:120, :120], 60.0)  # few points: one column, as always
    assert crop.xy.shape[0] < 32767

    def inner(points):  # away from the crop's border, where Canny and Sobel read the same pixels
        x, y = points.xy[:, 0], points.xy[:, 1]
        keep = (x > 8) & (x < 110) & (y > 8) & (y < 110)
        return points.xy[keep], points.magnitude[keep]

    (xy_whole, m_whole), (xy_crop, m_crop) = inner(whole), inner(crop)
    assert xy_crop.shape[0] > 1000
    np.testing.assert_array_equal(xy_whole, xy_crop)
    np.testing.assert_array_equal(m_whole, m_crop)


def _canvas(frame: np.ndarray, side: int, at: tuple[int, int]) -> np.ndarray:
    """``frame`` (H, W) pasted at (row, col) of a ``side`` x ``side`` canvas of its own median level."""
    out = np.full((side, side), np.median(frame), dtype=frame.dtype)
    out[at[0] : at[0] + frame.shape[0], at[1] : at[1] + frame.shape[1]] = frame
    return out


@pytest.fixture(scope="module")
def large_bead():
    frames, truth = bead_with_distractor(
        BrightFieldBeadSpec(radius_px=40.0, distractor="debris", n_frames=1), seed=40
    )
    return frames[0], truth


@pytest.mark.slow
def test_the_large_bead_search_of_a_large_frame_reads_its_central_window(large_bead):
    frame, _ = large_bead
    side = PROBE_SIDE_PX + 2 * frame.shape[0] + 20  # a corner's bead lies wholly outside the window
    centre = (side - frame.shape[0]) // 2
    spec, line = resolve(DetectorSpec(kind="auto"), _canvas(frame, side, (centre, centre))[None])
    assert spec.refine == "circle" and "circle fits" in line
    assert 0.8 * 40.0 <= 0.5 * (spec.radius_px[0] + spec.radius_px[1]) / 1.025 <= 1.2 * 40.0
    # in a corner, outside the central window, the search does not see it
    corner, _ = resolve(DetectorSpec(kind="auto"), _canvas(frame, side, (0, 0))[None])
    assert corner.refine != "circle"


def test_a_frame_within_the_window_is_searched_whole(large_bead):
    frame, _ = large_bead
    corner, _ = resolve(DetectorSpec(kind="auto"), _canvas(frame, PROBE_SIDE_PX, (0, 0))[None])
    assert corner.refine == "circle"


@pytest.mark.slow
def test_one_2048_frame_of_the_paper_s_beads_is_tracked_whole():
    side = 2048
    seq = synth_sequence(
        SequenceSpec(n_frames=1, n_beads=round(25 * side * side / (640 * 480))),
        rng=np.random.default_rng([0, side]),
        noise=NoiseSpec(),
        noise_rng=np.random.default_rng([1, side]),
        camera=Camera(side, side),
    )
    tracks = wb.tracking.track(seq.frames)
    assert tracks.attrs["detector"]["kind"] == "hough"
    truth = seq.truth
    d = np.hypot(
        truth["x"].to_numpy()[:, None] - tracks["x_px"].to_numpy()[None, :],
        truth["y"].to_numpy()[:, None] - tracks["y_px"].to_numpy()[None, :],
    )
    assert (d.min(axis=1) < 1.0).mean() > 0.9 and abs(len(tracks) - len(truth)) <= 0.05 * len(truth)
