"""A camera with fewer bits than its TIFF's type: 12-bit levels in 16-bit files."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import tifffile

from workbench.errors import ConfigError, InvalidStackError
from workbench.focus import get_measure
from workbench.io import open_stack, read_stack, write_stack


def _twelve_bit(n=4, shape=(24, 32), top=4095, seed=0):
    """uint16 frames with levels spread over 0..top (frame 1 reaches top)."""
    data = np.random.default_rng(seed).integers(0, top + 1, size=(n, *shape), dtype=np.uint16)
    data[0, 0, 0] = top
    return data


def _both(path, **kw):
    """read_stack and the streamed frames of open_stack, which must agree."""
    loaded = read_stack(path, **kw)
    reader = open_stack(path, **kw)
    np.testing.assert_array_equal(np.stack(list(reader.iter_frames())), loaded.frames)
    assert reader.dtype == loaded.frames.dtype and reader.notes == loaded.notes
    return loaded


def test_twelve_bit_levels_are_scored_on_the_cameras_full_scale(tmp_path):
    data = _twelve_bit()
    path = write_stack(tmp_path / "cam12.tif", data)
    stack = _both(path, bit_depth=12)
    assert stack.frames.dtype == np.float64
    np.testing.assert_array_equal(stack.frames, data / 4095.0)
    assert stack.frames.max() == 1.0
    assert "12-bit levels (dataset.bit_depth) scaled by 4095 to [0, 1]" in stack.notes


def test_the_histogram_entropy_of_a_12_bit_stack_uses_all_256_bins(tmp_path):
    data = _twelve_bit(n=2, shape=(64, 64))
    path = write_stack(tmp_path / "cam12.tif", data)
    entropy = get_measure("histogram_entropy")
    as_container = entropy(read_stack(path).frames[1])  # levels 0..4095 of 65535: 17 bins
    as_camera = entropy(read_stack(path, bit_depth=12).frames[1])
    # the camera's scale bins the frame as an 8-bit camera would see it: rint(255 v / 4095)
    eight_bit = np.rint(data[1] * (255.0 / 4095.0)).astype(np.uint8)
    assert as_camera == pytest.approx(entropy(eight_bit), abs=1e-12)
    assert as_camera == pytest.approx(8.0, abs=0.05)  # uniform levels: nearly log2(256)
    assert as_container == pytest.approx(np.log2(17), abs=0.1)


def test_the_files_significant_bits_are_used_and_an_explicit_depth_overrides_them(tmp_path):
    data = _twelve_bit()
    path = tmp_path / "cam12.ome.tif"
    tifffile.imwrite(path, data, metadata={"axes": "ZYX", "SignificantBits": 12})
    from_file = _both(path)
    np.testing.assert_array_equal(from_file.frames, data / 4095.0)
    assert "12-bit levels (the file's SignificantBits) scaled by 4095 to [0, 1]" in from_file.notes
    container = _both(path, bit_depth=16)
    assert container.frames.dtype == np.uint16
    np.testing.assert_array_equal(container.frames, data)
    assert not any("levels" in note for note in container.notes)  # asked for: no advice


def test_significant_bits_equal_to_the_type_change_nothing(tmp_path):
    data = _twelve_bit(top=60000)
    path = tmp_path / "cam16.ome.tif"
    tifffile.imwrite(path, data, metadata={"axes": "ZYX", "SignificantBits": 16})
    stack = _both(path)
    assert stack.frames.dtype == np.uint16 and stack.notes == ()


def test_a_16_bit_stack_of_low_levels_gets_a_note_naming_the_option(tmp_path):
    path = write_stack(tmp_path / "dim.tif", _twelve_bit(top=3000))
    stack = _both(path)
    assert stack.frames.dtype == np.uint16  # not rescaled without being told
    assert stack.notes == (
        "uint16 levels reach only 3000 of 65535 in frame 1: if the camera digitises "
        "fewer bits (10, 12), give dataset.bit_depth",
    )
    assert _both(write_stack(tmp_path / "bright.tif", _twelve_bit(top=4096))).notes == ()


def test_uint8_with_8_bits_is_unchanged(tmp_path):
    data = (_twelve_bit(top=255) % 256).astype(np.uint8)
    stack = _both(write_stack(tmp_path / "cam8.tif", data), bit_depth=8)
    assert stack.frames.dtype == np.uint8
    np.testing.assert_array_equal(stack.frames, data)


def test_a_level_above_the_full_scale_is_refused_naming_its_frame(tmp_path):
    data = _twelve_bit()
    data[2, 5, 5] = 4096
    path = write_stack(tmp_path / "cam.tif", data)
    message = r"frame 3 reaches level 4096, above the 12-bit full scale 4095"
    with pytest.raises(InvalidStackError, match=message):
        read_stack(path, bit_depth=12)
    frames = open_stack(path, bit_depth=12).iter_frames()
    next(frames), next(frames)
    with pytest.raises(InvalidStackError, match=message):
        next(frames)


@pytest.mark.parametrize(
    ("data", "bit_depth", "message"),
    [
        (_twelve_bit(), 0, r"bit_depth 0 must lie in 1\.\.16 for the uint16 pixels"),
        (_twelve_bit(), 17, r"bit_depth 17 must lie in 1\.\.16"),
        (_twelve_bit(top=255).astype(np.uint8), 12, r"bit_depth 12 must lie in 1\.\.8 for the uint8"),
        (_twelve_bit(), 12.5, r"bit_depth 12\.5 must be a whole number of bits"),
        (_twelve_bit(), True, r"bit_depth True must be a whole number of bits"),
        (_twelve_bit().astype(np.float32) / 4095, 12, r"applies to unsigned integer pixels; .* float32"),
        (_twelve_bit().astype(np.int16), 12, r"applies to unsigned integer pixels; .* int16"),
    ],
)
def test_a_bit_depth_that_cannot_apply_is_a_config_error(tmp_path, data, bit_depth, message):
    path = write_stack(tmp_path / "s.tif", data)
    for reader in (read_stack, open_stack):
        with pytest.raises(ConfigError, match=message):
            reader(path, bit_depth=bit_depth)


def test_a_folder_of_16_bit_pngs_takes_a_bit_depth(tmp_path):
    import cv2

    data = _twelve_bit(n=3)
    for k, frame in enumerate(data, start=1):
        cv2.imwrite(str(tmp_path / f"z{k}.png"), frame)
    stack = _both(tmp_path, bit_depth=12)
    np.testing.assert_array_equal(stack.frames, data / 4095.0)


def test_cli_scores_a_12_bit_stack_and_refuses_a_depth_too_small(cli, tmp_path):
    data = _twelve_bit(n=5, shape=(48, 64))
    path = write_stack(tmp_path / "cam12.tif", data)
    common = ["experiment=focus_compare", "dataset=tiff_stack", f"dataset.path={path}", "noise=none"]
    run_dir = tmp_path / "run"
    result = cli(*common, "dataset.bit_depth=12", f"hydra.run.dir={run_dir}")
    assert result.returncode == 0, result.stderr
    assert "stack: 12-bit levels (dataset.bit_depth) scaled by 4095 to [0, 1]" in result.stdout
    assert (Path(run_dir) / "focus_summary.csv").exists()
    bad_dir = tmp_path / "bad"
    result = cli(*common, "dataset.bit_depth=10", f"hydra.run.dir={bad_dir}")
    assert result.returncode == 2
    errors = [line for line in result.stderr.splitlines() if line.startswith("workbench: error:")]
    assert len(errors) == 1 and "above the 10-bit full scale 1023" in errors[0]
    assert not bad_dir.exists()


def test_a_12_bit_sequence_is_read_as_float32_on_its_full_scale(tmp_path):
    from workbench.io.sequences import read_sequence, write_sequence

    data = _twelve_bit(n=6)
    path = write_sequence(tmp_path / "rec12.tif", data)
    seq = read_sequence(path, bit_depth=12)
    assert seq.frames.dtype == np.float32  # a recording is long: half the memory of float64
    np.testing.assert_array_equal(seq.frames, (data / 4095.0).astype(np.float32))
    assert "12-bit levels (dataset.bit_depth) scaled by 4095 to [0, 1]" in seq.notes
    assert read_sequence(path).frames.dtype == np.uint16
    with pytest.raises(InvalidStackError, match="above the 10-bit full scale 1023"):
        read_sequence(path, bit_depth=10)


@pytest.mark.parametrize("dtype", [np.int32, np.uint32, np.int64])
def test_pixels_wider_than_16_bits_need_the_cameras_bit_depth(tmp_path, dtype):
    """By their type's range an 8-bit image held as int32 is all but black: refused, naming the option."""
    eight_bit = _twelve_bit(top=255).astype(np.uint8)
    path = write_stack(tmp_path / "wide.tif", eight_bit.astype(dtype))
    for reader in (read_stack, open_stack):
        with pytest.raises(InvalidStackError, match=r"dataset\.bit_depth"):
            reader(path)
    as_eight_bit = read_stack(write_stack(tmp_path / "u8.tif", eight_bit)).frames
    assert np.array_equal(read_stack(path, bit_depth=8).frames, as_eight_bit / 255.0)


def test_a_negative_level_of_a_wide_signed_type_is_refused_naming_its_frame(tmp_path):
    data = _twelve_bit(top=255).astype(np.int32)
    data[1, 0, 0] = -3
    path = write_stack(tmp_path / "neg.tif", data)
    with pytest.raises(InvalidStackError, match=r"frame 2.*-3"):
        read_stack(path, bit_depth=8)


def test_cli_an_int32_recording_is_one_line_naming_bit_depth(cli, tmp_path):
    data = _twelve_bit(n=3, shape=(48, 64), top=255).astype(np.int32)
    path = write_stack(tmp_path / "rec32.tif", data)
    run_dir = tmp_path / "run"
    args = ["experiment=track", "dataset=tiff_sequence", f"dataset.path={path}", f"hydra.run.dir={run_dir}"]
    result = cli(*args)
    assert result.returncode == 2, result.stderr
    assert result.stderr.splitlines() == [
        f"workbench: error: {path} holds int32 pixels, wider than any camera's levels; give the camera's "
        "bits as dataset.bit_depth (e.g. 8, 12 or 16): scaled by the type's range its frames would be "
        "all but black"
    ]
    assert not run_dir.exists()
