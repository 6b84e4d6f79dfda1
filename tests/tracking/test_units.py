"""Units only from the user or the file: a recording without a calibration is measured in px and frames.

The bright-field frames (tests/data/brightfield: 8 frames of trackpy's sample, 0.1519 um/px)
record no calibration and no interval; the same frames written as an ImageJ TIFF that records
both give, with no option, what the options give.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import cv2
import numpy as np
import pandas as pd
import pytest
import tifffile
from hydra import compose, initialize_config_dir

from workbench.cli import CONFIG_DIR, run_experiment
from workbench.errors import ConfigError

BRIGHTFIELD = Path(__file__).resolve().parents[1] / "data" / "brightfield"
PX_UM = 0.15192872980868  # the sample's calibration (its NOTICE.md)
DT_S = 0.14  # an interval to give: the sample's is not recorded
#: 8 frames: tracks of 5 frames count as long, for an MSD
SHORT = ["experiment.min_track_frames=5", "experiment.max_lag_frames=4", "progress=false"]
UM_AND_S = ["drift_um_s_x", "drift_um_s_y", "msd_A_um2_s", "diffusion_um2_s"]
PX_AND_FRAMES = ["drift_px_frame_x", "drift_px_frame_y", "msd_A_px2_frame", "diffusion_px2_frame"]


def _compose(*overrides: str):
    with initialize_config_dir(config_dir=CONFIG_DIR, version_base="1.3"):
        return compose(config_name="config", overrides=list(overrides))


def _brightfield_frames() -> np.ndarray:
    """The 8 frames' top 160 x 210 px, about three of the five particles (a faster run)."""
    files = sorted(BRIGHTFIELD.glob("*.png"))
    assert len(files) == 8
    return np.stack([cv2.imread(str(f), cv2.IMREAD_GRAYSCALE)[0:160, 220:430] for f in files])


@pytest.fixture(scope="module")
def bare_run(tmp_path_factory, cli):
    """``experiment=track`` on the frames as they are, from the command line."""
    run_dir = tmp_path_factory.mktemp("bare") / "run"
    result = cli(
        "experiment=track",
        "dataset=tiff_sequence",
        f"dataset.path={BRIGHTFIELD}",
        *SHORT,
        f"hydra.run.dir={run_dir}",
    )
    assert result.returncode == 0, result.stderr
    return run_dir, result


def test_an_uncalibrated_recording_writes_no_um_and_no_s(bare_run):
    run_dir, result = bare_run
    tracks = pd.read_csv(run_dir / "tracks.csv")
    assert list(tracks.columns) == ["frame", "particle", "x", "y", "x_um", "y_um"]
    assert len(tracks) == 40 and tracks[["x_um", "y_um"]].isna().all().all()  # the columns, empty
    motion = pd.read_csv(run_dir / "motion.csv").iloc[0]
    assert motion[UM_AND_S].isna().all()
    assert motion["n_long_tracks"] == 5 and motion[PX_AND_FRAMES].notna().all()
    assert motion["diffusion_px2_frame"] == pytest.approx(motion["msd_A_px2_frame"] / 4)
    emsd = pd.read_csv(run_dir / "emsd.csv")
    assert list(emsd.columns) == ["lag_s", "msd_um2", "n", "lag_frames", "msd_px2"]
    assert emsd["lag_frames"].tolist() == [1, 2, 3, 4] and emsd[["lag_s", "msd_um2"]].isna().all().all()
    assert (emsd["msd_px2"] > 0).all()
    drift = pd.read_csv(run_dir / "drift.csv")
    assert drift[["x_um", "y_um"]].isna().all().all() and drift[["x_px", "y_px"]].notna().all().all()
    info = json.loads((run_dir / "run.json").read_text())
    assert info["calibration"] == {
        "pixel_um": None,
        "pixel_um_source": None,
        "dt_s": None,
        "dt_s_source": None,
    }
    assert info["diffusion_um2_s"] is None and info["diffusion_px2_frame"] > 0
    lines = result.stdout.splitlines()
    told = [line for line in lines if "dataset.pixel_um_x" in line]
    assert len(told) == 1 and "dataset.pixel_um_y" in told[0] and "dataset.dt_s" in told[0]
    assert "a file that records them" in told[0]
    summary = next(line for line in lines if line.startswith("brightfield: "))
    assert "px^2/frame" in summary and "px/frame" in summary and "um" not in summary
    assert "um^2" not in result.stdout and "um/s" not in result.stdout


def test_an_imagej_file_s_calibration_gives_what_the_options_give(tmp_path):
    """The same frames: a plain TIFF with the options, and an ImageJ TIFF that records them, no option."""
    frames = _brightfield_frames()
    plain = tmp_path / "plain.tif"
    tifffile.imwrite(plain, frames)
    imagej = tmp_path / "imagej.tif"
    tifffile.imwrite(imagej, frames, imagej=True, resolution=(1 / PX_UM, 1 / PX_UM),
                     metadata={"axes": "TYX", "unit": "um", "finterval": DT_S})  # fmt: skip
    track = ["experiment=track", "dataset=tiff_sequence", *SHORT]
    given = [f"dataset.pixel_um_x={PX_UM}", f"dataset.pixel_um_y={PX_UM}", f"dataset.dt_s={DT_S}"]
    by_options = run_experiment(_compose(*track, f"dataset.path={plain}", *given), tmp_path / "options")
    by_file = run_experiment(_compose(*track, f"dataset.path={imagej}"), tmp_path / "file")
    assert by_options["n_long_tracks"] == by_file["n_long_tracks"] == 3
    assert math.isfinite(by_options["diffusion_um2_s"]) and by_options["diffusion_um2_s"] > 0
    for key in ("diffusion_um2_s", "msd_A_um2_s", "msd_exponent", "drift_um_s_x", "drift_um_s_y"):
        assert by_file[key] == pytest.approx(by_options[key], rel=1e-6), key  # the file's rational resolution
    assert by_options["calibration"] == {
        "pixel_um": [PX_UM, PX_UM],
        "pixel_um_source": "option: dataset.pixel_um_x/y",
        "dt_s": DT_S,
        "dt_s_source": "option: dataset.dt_s",
    }
    cal = by_file["calibration"]
    assert cal["pixel_um"] == pytest.approx([PX_UM, PX_UM], rel=1e-9) and cal["dt_s"] == DT_S
    assert (cal["pixel_um_source"], cal["dt_s_source"]) == (
        "file: ImageJ resolution (um)",
        "file: ImageJ finterval (sec)",
    )
    tracks = pd.read_csv(tmp_path / "file" / "tracks.csv")
    np.testing.assert_allclose(tracks["x_um"], tracks["x"] * PX_UM, rtol=1e-9)


def test_a_size_in_um_without_a_calibration_is_a_config_error(tmp_path, cli):
    run_dir = tmp_path / "run"
    result = cli(
        "experiment=track",
        "dataset=tiff_sequence",
        f"dataset.path={BRIGHTFIELD}",
        "detector=spots",
        "experiment.detector.radius_um=[0.4,0.8]",
        f"hydra.run.dir={run_dir}",
    )
    assert result.returncode == 2
    errors = result.stderr.strip().splitlines()
    assert len(errors) == 1 and errors[0].startswith(
        "workbench: error: experiment.detector.radius_um [0.4, 0.8]"
    )
    assert "dataset.pixel_um_x and dataset.pixel_um_y" in errors[0]
    assert not run_dir.exists()


def test_a_drift_in_mm_s_without_a_calibration_is_refused_before_any_output(tmp_path):
    cfg = _compose(
        "experiment=tracking_compare",
        "dataset=tiff_sequence",
        f"dataset.path={BRIGHTFIELD}",
        "dataset.drift_mm_s=0.6",
        "experiment.only=[pcss]",
    )
    with pytest.raises(ConfigError, match=r"dataset\.pixel_um_x/y.*dataset\.dt_s"):
        run_experiment(cfg, tmp_path / "run")
    assert not (tmp_path / "run").exists() or not any((tmp_path / "run").iterdir())


def test_tracking_compare_on_an_uncalibrated_recording_reports_speeds_in_px_a_frame(tmp_path, capsys):
    cfg = _compose(
        "experiment=tracking_compare",
        "dataset=tiff_sequence",
        f"dataset.path={BRIGHTFIELD}",
        "experiment.only=[pcss]",
        "progress=false",
    )
    info = run_experiment(cfg, tmp_path / "run")
    metrics = pd.read_csv(tmp_path / "run" / "tracking_metrics.csv").iloc[0]
    assert math.isnan(metrics["median_speed_mm_s"]) and 0 < metrics["median_speed_px_frame"] < 2
    assert info["calibration"]["pixel_um"] is None and info["calibration"]["dt_s_source"] is None
    used = pd.read_csv(tmp_path / "run" / "sequences.csv").iloc[0]
    assert math.isnan(used["pixel_um_x"]) and math.isnan(used["dt_s"])
    printed = capsys.readouterr().out
    assert printed.count("dataset.pixel_um_x") == 1
    assert "median_speed_px_frame" in printed and "median_speed_mm_s" not in printed


def test_a_colour_recording_s_conversion_to_grey_is_one_warning_line(tmp_path, capsys, cli):
    grey = _brightfield_frames()
    rgb = np.stack([grey, grey, (grey * 0.9).astype(np.uint8)], axis=-1)  # a slight tint
    path = tmp_path / "rgb.tif"
    tifffile.imwrite(path, rgb, photometric="rgb")
    run_dir = tmp_path / "run"
    result = cli("experiment=track", "dataset=tiff_sequence", f"dataset.path={path}", *SHORT,
                  f"hydra.run.dir={run_dir}")  # fmt: skip
    assert result.returncode == 0, result.stderr
    warned = [line for line in result.stdout.splitlines() if line.startswith("warning: ")]
    assert warned == [
        "warning: rgb: RGB frames converted to grey on reading (Rec. 709 luma, skimage.color.rgb2gray); "
        "the particles are tracked on that grey image"
    ]
    assert "ColourConversionWarning" not in result.stderr + result.stdout
    info = json.loads((run_dir / "run.json").read_text())
    assert "RGB converted to grey (skimage.color.rgb2gray)" in info["sequence_notes"]
    # tracking_compare says it the same way, once
    run_experiment(
        _compose(
            "experiment=tracking_compare",
            "dataset=tiff_sequence",
            f"dataset.path={path}",
            "experiment.only=[pcss]",
            "progress=false",
        ),
        tmp_path / "compare",
    )
    printed = capsys.readouterr().out.splitlines()
    assert [line for line in printed if "RGB" in line] == [
        "warning: sequence rgb: RGB frames converted to grey on reading (Rec. 709 luma, "
        "skimage.color.rgb2gray); the particles are tracked on that grey image"
    ]


def test_a_truncated_tiff_is_one_line_on_stderr_and_no_run(tmp_path, cli):
    path = tmp_path / "rec.tif"
    tifffile.imwrite(path, _brightfield_frames())
    whole = path.read_bytes()
    path.write_bytes(whole[: len(whole) // 2])  # the frames' data cut in the middle
    run_dir = tmp_path / "run"
    result = cli(
        "experiment=track", "dataset=tiff_sequence", f"dataset.path={path}", f"hydra.run.dir={run_dir}"
    )
    assert result.returncode == 2
    lines = result.stderr.splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"workbench: error: cannot read {path}"), result.stderr
    assert "tifffile" not in result.stdout and "ERROR" not in result.stdout
    assert not run_dir.exists()
