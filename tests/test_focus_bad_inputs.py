"""Bad inputs on the focus side: one line and exit 2 where the run cannot go on, one warning where it can.

A stack without detail, an unknown measure: refused before any output, no run folder left.
An SNR asked that clipping or rounding keeps from being reached, colour frames read as
grey, one measure's flat curve: the run goes on and says so in one ``warning:`` line.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import tifffile
from hydra import compose, initialize_config_dir
from scipy import ndimage

import workbench.cli as cli
from workbench.errors import FlatStackError, UnknownMeasureError

PROJECT_ROOT = Path(__file__).resolve().parents[1]  # the source tree the tests run in

CONFIG_DIR = str(PROJECT_ROOT / "configs")
SMALL_TWO_PLANE = ["dataset.camera.width_px=160", "dataset.camera.height_px=120", "dataset.n_beads=4"]


def _compose(overrides):
    with initialize_config_dir(config_dir=CONFIG_DIR, version_base="1.3"):
        return compose("config", overrides=overrides)


def _focus_stack(n=7, shape=(48, 64), seed=0) -> np.ndarray:
    """A texture blurred less and less towards frame 4, then more: uint8, sharpest frame 4."""
    sharp = np.random.default_rng(seed).random(shape)
    sigmas = [abs(k - 3) * 1.0 for k in range(n)]
    return np.stack([np.rint(ndimage.gaussian_filter(sharp, s) * 255).astype(np.uint8) for s in sigmas])


# --- a stack without detail: one line, exit 2, no run folder ---


@pytest.mark.parametrize(
    ("frames", "what"),
    [
        (
            np.full((5, 32, 32), 0.5, np.float32),
            "every frame is constant (value 0.5); a flat stack has no focus",
        ),
        (
            np.stack([np.full((32, 32), v, np.uint8) for v in (10, 50, 200, 90, 30)]),
            "every frame is uniform, one value per frame (levels 10 to 200 of 255); "
            "a stack without detail has no focus",
        ),
    ],
    ids=["constant", "uniform_per_frame"],
)
def test_cli_a_stack_without_detail_is_one_line_exit_2_and_no_run_folder(cli, tmp_path, frames, what):
    path = tmp_path / "my_stack.tif"
    tifffile.imwrite(path, frames)
    run_dir = tmp_path / "run"
    result = cli("dataset=tiff_stack", f"dataset.path={path}", "noise=none", f"hydra.run.dir={run_dir}")
    assert result.returncode == 2, result.stderr
    assert result.stderr.splitlines() == [f"workbench: error: stack {path}: {what}"]
    assert not run_dir.exists()


def test_noise_on_a_flat_stack_does_not_hide_it(tmp_path):
    """The frames are looked at as read: noise would give every measure a chance 'peak'."""
    path = tmp_path / "flat.tif"
    tifffile.imwrite(path, np.full((5, 32, 32), 128, np.uint8))
    overrides = ["dataset=tiff_stack", f"dataset.path={path}", "noise=snr", "focus=e_phf2"]
    with pytest.raises(FlatStackError, match=r"every frame is constant \(level 128 of 255\)"):
        cli.run_experiment(_compose([*overrides, "experiment.print_table=false"]), tmp_path / "run")
    assert not (tmp_path / "run").exists()


def test_depth_estimation_refuses_a_stack_without_detail(tmp_path):
    path = tmp_path / "uniform.tif"
    tifffile.imwrite(path, np.stack([np.full((32, 32), v, np.uint8) for v in (10, 50, 200, 90, 30)]))
    overrides = [
        "experiment=depth_estimation",
        "dataset=tiff_stack",
        f"dataset.path={path}",
        "noise=none",
        "experiment.template_frame=2",
        "experiment.template_box_px=[0,0,8,8]",
    ]
    with pytest.raises(FlatStackError, match=r"uniform.*levels 10 to 200"):
        cli.run_experiment(_compose(overrides), tmp_path / "run")
    assert not (tmp_path / "run").exists()


def test_one_measure_flat_on_a_stack_with_detail_is_a_warning_and_a_row_without_peak(tmp_path, capsys):
    # every frame a shuffle of the same pixels: the histogram entropy is the same on each
    rng = np.random.default_rng(0)
    base = rng.integers(0, 256, (32, 32), dtype=np.uint8)
    path = tmp_path / "shuffled.tif"
    tifffile.imwrite(path, np.stack([rng.permutation(base.ravel()).reshape(32, 32) for _ in range(5)]))
    cfg = _compose(
        ["dataset=tiff_stack", f"dataset.path={path}", "noise=none", "focus.measures=[smd,histogram_entropy]"]
    )
    info = cli.run_experiment(cfg, tmp_path / "run")
    line = "flat focus curve (one value on every frame), no peak: Entropy"
    assert info["warnings"] == [line]
    out = capsys.readouterr().out
    assert out.count(f"warning: {line}\n") == 1
    rows = {
        line.split()[0]: line.split()[1]
        for line in out.splitlines()
        if line.split()[:1] in (["SMD"], ["Entropy"])
    }
    assert rows["Entropy"] == "none" and rows["SMD"].isdigit()  # the table: no peak, and a peak frame
    summary = pd.read_csv(tmp_path / "run" / "focus_summary.csv").set_index("measure")
    assert math.isnan(summary.loc["histogram_entropy", "peak_frame"])
    assert 1 <= summary.loc["smd", "peak_frame"] <= 5


# --- an unknown measure: one line naming it, before any output ---


def test_cli_an_unknown_measure_gets_the_nearest_name_and_leaves_no_run_folder(cli, tmp_path):
    run_dir = tmp_path / "run"
    result = cli("focus.measures=[e_phf2,e_phf3]", f"hydra.run.dir={run_dir}")
    assert result.returncode == 2
    lines = result.stderr.splitlines()
    assert len(lines) == 1
    assert lines[0].startswith(
        "workbench: error: unknown focus measure 'e_phf3' (did you mean e_phf2?); known"
    )
    assert not run_dir.exists()


@pytest.mark.parametrize(
    ("overrides", "name"),
    [
        # each with a second fault found later: the measure error first shows nothing was read or rendered
        (["focus.measures=[e_phf2,foobar]", "dataset=tiff_stack", "dataset.path=/nonexistent.tif"], "foobar"),
        (
            ["experiment=focus_noise_sweep", "focus.measures=[e_phf2,foobar]", "experiment.scenes=[nosuch]"],
            "foobar",
        ),
        (
            [
                "experiment=depth_estimation",
                "focus.measures=[e_phf2,foobar]",
                "dataset=tiff_stack",
                "dataset.path=/nonexistent.tif",
                "experiment.template=/nonexistent/tips.tif",
            ],
            "foobar",
        ),
        (["experiment=depth_estimation", "experiment.measure=e_phf3", "dataset=synth_stack"], "e_phf3"),
        (
            ["experiment=focus_search", "focus.measures=[e_phf2,foobar]", "experiment.range_max_um=800"],
            "foobar",
        ),
        (
            ["experiment=focus_search", "experiment.measures=[tenenbuam]", "experiment.strategies=[]"],
            "tenenbuam",
        ),
    ],
    ids=[
        "focus_compare",
        "focus_noise_sweep",
        "depth_estimation",
        "depth_measure",
        "focus_search",
        "search_measures",
    ],
)
def test_every_focus_experiment_refuses_an_unknown_measure_first(tmp_path, overrides, name):
    with pytest.raises(UnknownMeasureError) as caught:
        cli.run_experiment(_compose(overrides), tmp_path / "run")
    message = str(caught.value)
    assert message.startswith(f"unknown focus measure {name!r}") and "\n" not in message
    if name != "foobar":  # nothing is near foobar; the others have a nearest name
        assert "(did you mean " in message
    assert not (tmp_path / "run").exists()


# --- colour frames and an SNR out of reach: the run goes on, one warning line each ---


@pytest.fixture(scope="module")
def rgb_run_at_minus_5_db(cli, tmp_path_factory):
    """focus_compare through the CLI on an RGB stack, noise.snr_db=-5 asked."""
    tmp = tmp_path_factory.mktemp("rgb")
    grey = _focus_stack()
    rgb = np.stack([grey, np.rint(grey * 0.8).astype(np.uint8), np.rint(grey * 0.5).astype(np.uint8)], -1)
    path = tmp / "colour.tif"
    tifffile.imwrite(path, rgb, photometric="rgb")
    run_dir = tmp / "run"
    result = cli(
        "dataset=tiff_stack",
        f"dataset.path={path}",
        "noise=snr",
        "noise.snr_db=-5",
        "focus=e_phf2",
        f"hydra.run.dir={run_dir}",
    )
    assert result.returncode == 0, result.stderr
    return path, run_dir, result, json.loads((run_dir / "run.json").read_text())


def test_cli_colour_frames_read_as_grey_get_one_warning_line(rgb_run_at_minus_5_db):
    path, _, result, info = rgb_run_at_minus_5_db
    line = (
        f"stack {path}: RGB frames converted to grey on reading (Rec. 709 luma, skimage.color.rgb2gray); "
        "the focus is measured on that grey image, not on each colour"
    )
    assert result.stdout.splitlines().count(f"warning: {line}") == 1
    assert "RGB" not in result.stderr  # Python's two-line warning report is not printed as well
    assert "stack: RGB converted" not in result.stdout  # said once, by the warning
    assert line in info["warnings"]
    assert "RGB converted to grey (skimage.color.rgb2gray)" in info["stack"]["notes"]


def test_cli_an_snr_out_of_reach_says_asked_and_reached(rgb_run_at_minus_5_db):
    _, _, result, info = rgb_run_at_minus_5_db
    reached = info["snr_db_reached"]
    assert info["snr_db_asked"] == -5.0 and reached == info["snr_db_mean"]
    assert reached > -5.0 + 0.5  # clipping takes away noise: the SNR asked is not reached
    line = f"noise.snr_db=-5 asked, {reached:.2f} dB reached (Eq. 8): clipping to [0, 1] limits the noise"
    assert result.stdout.splitlines().count(f"warning: {line}") == 1
    assert line in info["warnings"]
    assert f"SNR (Eq. 8) over the frames: {reached:.2f} +/- " in result.stdout
    assert "dB (noise.snr_db=-5 asked)" in result.stdout


def test_an_snr_within_reach_gets_no_warning_and_is_recorded(tmp_path, capsys):
    cfg = _compose(
        [
            "noise=snr",
            "noise.snr_db=26",
            "focus=e_phf2",
            "dataset.camera.width_px=160",
            "dataset.camera.height_px=120",
            "dataset.scene.n_beads=4",
        ]
    )
    info = cli.run_experiment(cfg, tmp_path / "run")
    assert info["warnings"] == [] and "warning:" not in capsys.readouterr().out
    assert info["snr_db_asked"] == 26.0 and abs(info["snr_db_reached"] - 26.0) < 0.1


def test_depth_estimation_warns_of_colour_frames_and_an_snr_out_of_reach(tmp_path, capsys):
    first = tmp_path / "synth"
    cli.run_experiment(
        _compose(["experiment=depth_estimation", *SMALL_TWO_PLANE, "experiment.save_stack=true"]), first
    )
    grey = tifffile.imread(first / "stack.tif")
    path = tmp_path / "colour.tif"
    tifffile.imwrite(path, np.stack([grey, grey, grey], -1), photometric="rgb")
    capsys.readouterr()
    cfg = _compose(
        [
            "experiment=depth_estimation",
            "dataset=tiff_stack",
            f"dataset.path={path}",
            "dataset.z_step_um=22.2",
            "noise=snr",
            "noise.snr_db=50",  # above what 8-bit frames hold: rounding adds noise
            f"experiment.template={first / 'template.tif'}",
        ]
    )
    info = cli.run_experiment(cfg, tmp_path / "run")
    out = capsys.readouterr().out
    reached = info["snr_db_reached"]
    assert info["snr_db_asked"] == 50.0 and reached < 49.5
    assert info["warnings"] == [
        f"stack {path}: RGB frames converted to grey on reading (Rec. 709 luma, skimage.color.rgb2gray); "
        "the focus is measured on that grey image, not on each colour",
        f"noise.snr_db=50 asked, {reached:.2f} dB reached (Eq. 8): "
        "rounding to the stack's 8-bit levels adds noise",
    ]
    assert [line for line in out.splitlines() if line.startswith("warning: ")] == [
        f"warning: {w}" for w in info["warnings"]
    ]
    assert info["depth"]["gripper_frame"] == 3 and info["depth"]["particle_frame"] == 16


def test_the_noise_sweep_warns_per_level_out_of_reach(tmp_path, capsys):
    cfg = _compose(
        [
            "experiment=focus_noise_sweep",
            "experiment.crop_px=[60,80]",
            "experiment.scenes=[tips]",
            "focus.measures=[e_phf2]",
            "experiment.snr_levels=[26,-5]",
            "experiment.write_curves=false",
            "experiment.figures=false",
        ]
    )
    info = cli.run_experiment(cfg, tmp_path / "run")
    summary = pd.read_csv(tmp_path / "run" / "focus_summary.csv")
    reached = float(summary.loc[summary["snr_db_target"] == -5.0, "snr_db"].iloc[0])
    assert info["warnings"] == [
        f"experiment.snr_levels[1]=-5 asked, {reached:.2f} dB reached (Eq. 8): "
        "clipping to [0, 1] limits the noise"
    ]
    assert capsys.readouterr().out.count("warning: ") == 1


def test_the_focus_search_warns_per_snr_out_of_reach(tmp_path, capsys):
    cfg = _compose(
        [
            "experiment=focus_search",
            "dataset.camera.width_px=160",
            "dataset.camera.height_px=120",
            "dataset.scene.n_beads=4",
            "experiment.measures=[e_phf2]",
            "experiment.snr_db=[null,-5,26]",
            "experiment.strategies=[global]",
            "experiment.refine=[none]",
            "experiment.two_peak=false",
        ]
    )
    info = cli.run_experiment(cfg, tmp_path / "run")
    assert info["snr_db_asked"] == [None, -5.0, 26.0]
    none, low, paper = info["snr_db_reached"]
    assert none is None and low > -4.5 and abs(paper - 26.0) < 0.1
    assert info["warnings"] == [
        f"experiment.snr_db[1]=-5 asked, {low:.2f} dB reached (Eq. 8): clipping to [0, 1] limits the noise"
    ]
    assert capsys.readouterr().out.count("warning: ") == 1
