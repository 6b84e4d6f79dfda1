"""The sim rig's renderer: cached, piecewise blurs give the frames a direct rendering gives."""

from __future__ import annotations

import numpy as np
import pytest

from workbench.rig.sim import WorldSpec, make_sim_rig
from workbench.rig.sim.render import PAD_PX, Renderer


def _direct_gripper(r: Renderer, opening_um: float, dz_tips: float, dz_arms: float, ox: int, oy: int):
    """``(1 + jaws) * (1 + arms)`` by blurring the frame's whole crop of each canvas (the direct way)."""
    rows, cols = r.spec.shape
    m = r.margin
    jaws = r.jaw_pieces(opening_um)[0].canvas
    arms = r.arm_pieces[0].canvas
    r0, c0 = max(m - oy - PAD_PX, 0), max(m - ox - PAD_PX, 0)
    r1, c1 = m - oy + rows + PAD_PX, m - ox + cols + PAD_PX
    i0, j0 = (m - oy) - r0, (m - ox) - c0
    out = np.ones((rows, cols))
    for canvas, dz in ((jaws, dz_tips), (arms, dz_arms)):
        blurred = r.blur(canvas[r0:r1, c0:c1].astype(np.float64), dz)
        out *= 1.0 + blurred[i0 : i0 + rows, j0 : j0 + cols]
    return out


def _pieces_gripper(r: Renderer, opening_um: float, dz_tips: float, dz_arms: float, ox: int, oy: int):
    rows, cols = r.spec.shape
    window = r.gripper_window(np.array([ox * r.px[0], oy * r.px[1]]))
    out = np.ones((rows, cols))
    layers = [(p, dz_tips) for p in r.jaw_pieces(opening_um)] + [(p, dz_arms) for p in r.arm_pieces]
    for piece, dz in layers:
        got = r.blurred_piece(piece, dz, window)
        if got is not None:
            values, i, j = got
            out[i : i + values.shape[0], j : j + values.shape[1]] *= 1.0 + values
    return out


@pytest.mark.parametrize(
    ("dz_tips", "dz_arms"),
    [(0.0, 0.0), (3.3, 23.3), (-60.0, -20.0), (290.0, 330.0), (-355.0, -315.0)],
    ids=["in focus", "fine", "mid", "wide (half resolution)", "widest"],
)
def test_blurred_gripper_pieces_match_blurring_the_whole_crop(dz_tips, dz_arms):
    r = Renderer(WorldSpec())
    # a servo-like walk of the stage (cache hits within REUSE_PX, odd and even offsets), then a jump
    for ox, oy in [(0, 0), (3, -2), (17, 9), (40, 31), (41, 30), (-55, 64), (120, -80)]:
        direct = _direct_gripper(r, 90.0, dz_tips, dz_arms, ox, oy)
        pieces = _pieces_gripper(r, 90.0, dz_tips, dz_arms, ox, oy)
        assert np.max(np.abs(pieces - direct)) < 1e-12, (ox, oy)
        assert np.any(direct != 1.0)  # the gripper shows


def test_frames_do_not_depend_on_what_the_shared_caches_saw_before():
    spec = WorldSpec()
    # another world of the same spec fills the shared caches at nearby focus and stage positions
    rig_b, world_b = make_sim_rig(spec, seed=5)
    rig_b.stage.home()
    for z in (250.0, 120.0, 20.0):
        rig_b.focus.move_to_um(z)
        rig_b.stage.move_by_um(37.0, -21.0)
        world_b.frame()
    frames = []
    for fresh in (False, True):
        rig, world = make_sim_rig(spec, seed=4)
        if fresh:
            world._render = Renderer(spec)  # caches of its own, empty
        rig.stage.home()
        rig.focus.move_to_um(120.0)
        rig.stage.move_by_um(99.8, -27.4)  # 10 and 6 px from where world_b looked at this focus
        frames.append(world.frame())
    assert np.array_equal(frames[0], frames[1])


def test_the_noise_worker_only_overlaps_the_draws():
    frames = []
    for prefetch in (True, False):
        _rig, world = make_sim_rig(WorldSpec(), seed=4)
        world.prefetch_noise = prefetch
        frames.append([world.frame() for _ in range(3)])
    for a, b in zip(*frames, strict=True):
        assert np.array_equal(a, b)
