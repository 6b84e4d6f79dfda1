"""Streaming a focus stack from disk: the same frames, checks and scores as loading it whole."""

from __future__ import annotations

import cv2
import numpy as np
import pytest
import tifffile

from workbench.datatypes import FocusStack
from workbench.errors import DataReadError, InvalidStackError
from workbench.focus import StackScorer, score_stack
from workbench.io import ColourConversionWarning, open_stack, read_stack, write_stack, write_stack_frames


def _frames(n=5, dtype=np.uint8, shape=(16, 24)):
    rng = np.random.default_rng(1)
    top = np.iinfo(dtype).max if np.issubdtype(dtype, np.integer) else 1.0
    return (rng.random((n, *shape)) * top).astype(dtype)


def _same_as_read_stack(path, **kwargs):
    whole = read_stack(path, **kwargs)
    reader = open_stack(path, **kwargs)
    frames = list(reader.iter_frames())
    assert reader.n_frames == whole.n_frames == len(frames)
    np.testing.assert_array_equal(np.stack(frames), whole.frames)
    assert frames[0].dtype == whole.frames.dtype == reader.dtype
    np.testing.assert_array_equal(reader.z_um, whole.z_um)
    assert (reader.name, reader.source, reader.true_frame) == (whole.name, whole.source, whole.true_frame)
    assert reader.notes == whole.notes
    return reader


@pytest.mark.parametrize("dtype", [np.uint8, np.uint16, np.float32])
def test_streamed_tiff_equals_the_loaded_one(tmp_path, dtype):
    stack = FocusStack(_frames(dtype=dtype), np.arange(5) * 22.2, "s", "synth:test", 3.0)
    reader = _same_as_read_stack(write_stack(tmp_path / "s.tif", stack))
    assert reader.frame_shape == (16, 24) and reader.true_frame == 3.0


def test_streamed_folder_float_rescale_and_rgb_equal_the_loaded_ones(tmp_path):
    folder = tmp_path / "folder"
    folder.mkdir()
    for k, frame in enumerate(_frames(n=11), start=1):
        cv2.imwrite(str(folder / f"img{k}.png"), frame)
    _same_as_read_stack(folder, z_step_um=5.0)
    tifffile.imwrite(tmp_path / "f.tif", np.linspace(-5.0, 900.0, 5 * 16 * 24).reshape(5, 16, 24))
    reader = _same_as_read_stack(tmp_path / "f.tif")
    assert "rescaled" in reader.notes[0]
    rgb = np.repeat(_frames()[..., None], 3, axis=-1)
    tifffile.imwrite(tmp_path / "rgb.tif", rgb, photometric="rgb")
    with pytest.warns(ColourConversionWarning):
        _same_as_read_stack(tmp_path / "rgb.tif")


def test_streamed_scores_equal_whole_stack_scores(tmp_path):
    frames = _frames(n=6, shape=(64, 96))
    scorer = StackScorer(["e_phf2", "tenenbaum", "histogram_entropy"], name="s")
    for frame in open_stack(write_stack(tmp_path / "s.tif", frames)).iter_frames():
        scorer.add(frame)
    streamed = scorer.result(np.arange(6) * 2.0)
    whole = score_stack(
        frames, ["e_phf2", "tenenbaum", "histogram_entropy"], z_um=np.arange(6) * 2.0, stack_name="s"
    )
    np.testing.assert_array_equal(streamed.curves["value"], whole.curves["value"])
    assert streamed.curves.equals(whole.curves)


def test_bad_streams_are_clear_errors(tmp_path):
    with pytest.raises(DataReadError, match="does not exist"):
        open_stack(tmp_path / "missing.tif")
    (tmp_path / "bad.tif").write_bytes(b"not a tiff")
    with pytest.raises(DataReadError, match="cannot read"):
        open_stack(tmp_path / "bad.tif")
    with tifffile.TiffWriter(tmp_path / "mixed.tif") as tif:
        tif.write(np.zeros((8, 8), np.uint8))
        tif.write(np.zeros((8, 9), np.uint8))
    with pytest.raises(InvalidStackError, match="differ in size"):
        open_stack(tmp_path / "mixed.tif")
    folder = tmp_path / "mixed"
    folder.mkdir()
    cv2.imwrite(str(folder / "a1.png"), np.zeros((8, 8), np.uint8))
    cv2.imwrite(str(folder / "a2.png"), np.zeros((8, 9), np.uint8))
    with pytest.raises(InvalidStackError, match="differ in size"):
        list(open_stack(folder).iter_frames())


def test_frame_by_frame_writer_round_trips_and_refuses_a_short_stream(tmp_path):
    frames = _frames(n=4)
    path = write_stack_frames(
        tmp_path / "w.tif",
        iter(frames),
        n_frames=4,
        frame_shape=(16, 24),
        dtype=np.uint8,
        metadata={"z_um": [0.0, 1.0, 2.0, 3.0], "true_frame": 2.0},
    )
    back = read_stack(path)
    np.testing.assert_array_equal(back.frames, frames)
    assert back.true_frame == 2.0 and back.z_um.tolist() == [0.0, 1.0, 2.0, 3.0]
    with pytest.raises(InvalidStackError, match="expected 5"):
        write_stack_frames(
            tmp_path / "short.tif", iter(frames), n_frames=5, frame_shape=(16, 24), dtype=np.uint8
        )
    assert not (tmp_path / "short.tif").exists() and not list(tmp_path.glob("*.partial"))
