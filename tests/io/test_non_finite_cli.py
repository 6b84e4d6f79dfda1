"""NaN or inf anywhere in a float stack or recording: one line on stderr, exit 2, no run directory."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import tifffile

from workbench.errors import InvalidStackError
from workbench.io import open_sequence, open_stack, read_stack

PROJECT_ROOT = Path(__file__).resolve().parents[2]  # the source tree the tests run in


def _cli(cli, *args: str):
    """``workbench ARGS`` run in this process from the source tree (the ``cli`` fixture)."""
    return cli(*args, cwd=PROJECT_ROOT)


def _float_frames(scale: float = 1.0) -> np.ndarray:
    return (np.random.default_rng(0).random((5, 32, 32)) * scale).astype(np.float32)


def _write(tmp_path, frame: int, value: float, *, scale: float = 1.0, folder: bool = False):
    """Float frames (on [0, scale]) with ``value`` at one pixel of ``frame`` (from 1): a TIFF or a folder."""
    frames = _float_frames(scale)
    frames[frame - 1, 5, 7] = value
    if folder:
        path = tmp_path / "frames"
        path.mkdir()
        for k, f in enumerate(frames):
            tifffile.imwrite(path / f"f{k:03d}.tif", f, photometric="minisblack")
        return path
    path = tmp_path / "stack.tif"
    tifffile.imwrite(path, frames, photometric="minisblack")
    return path


@pytest.mark.parametrize(
    ("frame", "value", "scale", "folder"),
    [
        (1, np.nan, 1.0, False),  # the first frame: once a traceback from the bit-depth note
        (1, np.inf, 1.0, False),
        (1, -np.inf, 1000.0, False),  # a float stack that is rescaled
        (3, np.nan, 1.0, False),
        (1, np.nan, 1.0, True),  # a folder of float images
        (4, np.inf, 500.0, True),
    ],
)
def test_readers_refuse_non_finite_pixels_in_any_frame(tmp_path, frame, value, scale, folder):
    path = _write(tmp_path, frame, value, scale=scale, folder=folder)
    message = rf"frame {frame} has NaN or infinite pixels|stack has NaN or infinite pixels"
    with pytest.raises(InvalidStackError, match=message):
        read_stack(path)
    with pytest.raises(InvalidStackError, match=rf"frame {frame} has NaN or infinite pixels"):
        for _ in open_stack(path).iter_frames():
            pass
    with pytest.raises(InvalidStackError, match=rf"frame {frame} has NaN or infinite pixels"):
        for _ in open_sequence(path).frames:
            pass


@pytest.mark.parametrize(
    ("experiment", "frame", "folder"),
    [
        (["experiment=focus_compare", "dataset=tiff_stack"], 1, False),
        (["experiment=focus_compare", "dataset=tiff_stack"], 3, True),
        (["experiment=tracking_compare", "dataset=tiff_sequence", "experiment.only=[pcss]"], 1, False),
        (
            [
                "experiment=depth_estimation",
                "dataset=tiff_stack",
                "experiment.template_frame=1",
                "experiment.template_box_px=[0,0,8,8]",
            ],
            1,
            False,
        ),
    ],
)
def test_the_command_line_says_so_on_one_line_and_exits_2(cli, tmp_path, experiment, frame, folder):
    path = _write(tmp_path, frame, np.nan, folder=folder)
    run_dir = tmp_path / "run"
    result = _cli(cli, *experiment, f"dataset.path={path}", f"hydra.run.dir={run_dir}")
    assert result.returncode == 2, result.stderr
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1, result.stderr
    assert lines[0].startswith("workbench: error: ") and "NaN or infinite pixels" in lines[0]
    assert f"frame {frame}" in lines[0] or "stack has NaN" in lines[0]
    assert not run_dir.exists()
