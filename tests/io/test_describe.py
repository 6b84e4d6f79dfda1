"""python -m workbench.describe: what the readers will see in a recording."""

from __future__ import annotations

import numpy as np
import pytest
import tifffile

from workbench.describe import describe, main
from workbench.errors import InvalidStackError


def test_a_multi_position_ome_tiff_lists_its_series_with_their_bits_and_steps(tmp_path):
    path = tmp_path / "positions.ome.tif"
    with tifffile.TiffWriter(path, ome=True) as tif:
        tif.write(np.full((4, 8, 10), 7, np.uint8), metadata={"axes": "ZYX", "PhysicalSizeZ": 5.0})
        tif.write(np.full((3, 8, 10), 3000, np.uint16), metadata={"axes": "ZYX", "SignificantBits": 12})
    lines = describe(path)
    assert lines[0] == f"{path}: OME TIFF, 2 image series (choose one with dataset.series)"
    assert "    frames: 4 along Z" in lines and "    frames: 3 along Z" in lines
    assert "    Z step: 5 um (OME PhysicalSizeZ); dataset.z_step_um overrides it" in lines
    assert "    camera bits: 12 (OME SignificantBits): level / 4095; dataset.bit_depth overrides" in lines
    assert "    frame 1: levels 3000..3000 of 0..65535 (reaches 12 bits)" in lines


def test_two_varying_axes_show_the_select_to_give(tmp_path):
    path = tmp_path / "zc.ome.tif"
    tifffile.imwrite(path, np.zeros((5, 2, 8, 10), np.uint8), metadata={"axes": "ZCYX"})
    lines = describe(path)
    assert lines[1] == "  series 0: axes TZCYX (T=1 x Z=5 x C=2 x Y=8 x X=10), uint8"
    assert lines[2].endswith("e.g. dataset.select={C:0}")


def test_folders_and_bad_paths(tmp_path, capsys):
    for k in (1, 2, 10):
        tifffile.imwrite(tmp_path / f"z{k}.tif", np.full((6, 6), k, np.uint8))
    lines = describe(tmp_path)
    assert lines[0] == f"{tmp_path}: folder of 3 image files, read in natural order z1.tif .. z10.tif"
    assert main([str(tmp_path / "missing.tif")]) == 2
    err = capsys.readouterr().err
    assert err.strip() == f"workbench.describe: error: {tmp_path / 'missing.tif'} does not exist"


def test_a_stack_the_workbench_wrote_shows_its_own_z_and_truth(tmp_path):
    from workbench.datatypes import FocusStack
    from workbench.io import write_stack

    frames = np.zeros((3, 8, 8), np.uint8)
    path = write_stack(tmp_path / "s.tif", FocusStack(frames, np.array([0.0, 22.2, 44.4]), "s", "test", 2.0))
    assert "    Z: the workbench's own z_um of 3 frames, true frame 2" in describe(path)


def test_a_time_series_shows_its_calibration_and_frame_interval(tmp_path):
    path = tmp_path / "rec.ome.tif"
    meta = {"axes": "TYX", "PhysicalSizeX": 1.25, "PhysicalSizeY": 1.25, "TimeIncrement": 0.05}
    tifffile.imwrite(path, np.zeros((3, 16, 16), np.uint8), ome=True, metadata=meta)
    lines = describe(path)
    assert (
        "    calibration: 1.25 x 1.25 um/px (OME PhysicalSizeX/Y); dataset.pixel_um_x/y overrides it"
    ) in lines
    assert "    frame interval: 0.05 s (OME TimeIncrement); dataset.dt_s overrides it" in lines
    tifffile.imwrite(tmp_path / "plain.tif", np.zeros((3, 16, 16), np.uint8), photometric="minisblack")
    plain = describe(tmp_path / "plain.tif")
    assert "    calibration: not recorded (positions stay in px; dataset.pixel_um_x/y gives um)" in plain
    assert not any("frame interval" in line for line in plain)


def test_a_folder_of_mixed_sizes_names_the_odd_files_and_exits_2(tmp_path, capsys):
    import cv2

    from workbench.io import read_stack

    folder = tmp_path / "scan"
    folder.mkdir()
    for k in range(1, 9):
        tifffile.imwrite(folder / f"z{k}.tif", np.full((6, 6), k, np.uint8))
    tifffile.imwrite(folder / "z9.tif", np.zeros((8, 10), np.uint8))
    cv2.imwrite(str(folder / "z10.png"), np.zeros((8, 10), np.uint8))
    cv2.imwrite(str(folder / "z11.png"), np.zeros((6, 6, 3), np.uint8))  # colour: another shape
    good = tmp_path / "good.tif"
    tifffile.imwrite(good, np.zeros((3, 8, 8), np.uint8), photometric="minisblack")
    assert main([str(folder), str(good)]) == 2  # the other path is still described
    captured = capsys.readouterr()
    assert captured.out.startswith(f"{good}: plain TIFF, 1 image series")
    assert captured.err.splitlines() == [
        f"workbench.describe: error: {folder}: its 11 image files differ in size: 8 of shape 6 x 6; "
        "2 of shape 8 x 10 (z9.tif, z10.png); 1 of shape 6 x 6 x 3 (z11.png); "
        "a stack or sequence needs one size"
    ]
    with pytest.raises(InvalidStackError):  # the readers refuse it too: describe says so first
        read_stack(folder)
    for odd in ("z9.tif", "z10.png", "z11.png"):
        (folder / odd).unlink()
    assert main([str(folder)]) == 0
    assert capsys.readouterr().out.startswith(f"{folder}: folder of 8 image files")


def test_a_big_folder_of_mixed_sizes_counts_the_commonest_and_names_the_others(tmp_path):
    for k in range(1, 8):
        tifffile.imwrite(tmp_path / f"f{k}.tif", np.zeros((4, 4), np.uint8))
    tifffile.imwrite(tmp_path / "f8.tif", np.zeros((5, 4), np.uint8))
    with pytest.raises(InvalidStackError) as caught:
        describe(tmp_path)
    message = str(caught.value)
    assert "its 8 image files differ in size: 7 of shape 4 x 4; 1 of shape 5 x 4 (f8.tif);" in message
