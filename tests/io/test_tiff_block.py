"""A TIFF stored as one uncompressed block is read at each frame's offset: the same frames as tifffile's."""

from __future__ import annotations

import numpy as np
import pytest
import tifffile

from workbench.errors import DataReadError
from workbench.io.tiff_axes import iter_planes, tiff_layout


def _frames(dtype: str) -> np.ndarray:
    rng = np.random.default_rng(7)
    return (rng.random((6, 9, 13)) * 200).astype(dtype)


@pytest.mark.parametrize(("dtype", "byteorder"), [("uint8", "<"), ("uint16", ">"), ("float32", "<")])
def test_a_block_series_gives_tifffiles_frames_from_any_start(tmp_path, dtype, byteorder):
    path = tmp_path / "s.tif"
    frames = _frames(dtype)
    tifffile.imwrite(path, frames, byteorder=byteorder, photometric="minisblack")
    layout = tiff_layout(path)
    assert layout.data_offset is not None
    assert layout.plane_dtype[0] == ("|" if dtype == "uint8" else byteorder)  # the file's byte order
    got = np.stack(list(iter_planes(path, layout, 2, 5)))
    np.testing.assert_array_equal(got, frames[2:5])
    assert got.dtype == frames.dtype and got.dtype.isnative and got.flags.writeable


def test_a_selected_channel_of_a_block_is_read_at_its_planes(tmp_path):
    path = tmp_path / "zc.tif"
    data = np.arange(4 * 2 * 5 * 7, dtype=np.uint16).reshape(4, 2, 5, 7)
    tifffile.imwrite(path, data, metadata={"axes": "ZCYX"})
    layout = tiff_layout(path, select={"C": 1})
    got = np.stack(list(iter_planes(path, layout)))
    np.testing.assert_array_equal(got, data[:, 1])


def test_a_compressed_series_is_read_page_by_page(tmp_path):
    path = tmp_path / "z.tif"
    frames = _frames("uint8")
    tifffile.imwrite(path, frames, compression="zlib", photometric="minisblack")
    layout = tiff_layout(path)
    assert layout.data_offset is None
    np.testing.assert_array_equal(np.stack(list(iter_planes(path, layout, 1))), frames[1:])


def test_a_block_cut_short_is_a_read_error_naming_the_plane(tmp_path):
    path = tmp_path / "cut.tif"
    tifffile.imwrite(path, _frames("uint8"), photometric="minisblack")
    layout = tiff_layout(path)
    path.write_bytes(path.read_bytes()[: layout.data_offset + 3 * 9 * 13 + 5])
    with pytest.raises(DataReadError, match="plane 4"):
        list(iter_planes(path, layout, 2))
