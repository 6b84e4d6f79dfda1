"""python -m workbench.describe: what the readers will see in a recording."""

from __future__ import annotations

import numpy as np
import tifffile

from workbench.describe import describe, main


def test_a_multi_position_ome_tiff_lists_its_series_with_their_bits_and_steps(tmp_path):
    path = tmp_path / "positions.ome.tif"
    with tifffile.TiffWriter(path, ome=True) as tif:
        tif.write(np.full((4, 8, 10), 7, np.uint8), metadata={"axes": "ZYX", "PhysicalSizeZ": 5.0})
        tif.write(np.full((3, 8, 10), 3000, np.uint16), metadata={"axes": "ZYX", "SignificantBits": 12})
    lines = describe(path)
    assert lines[0] == f"{path}: OME TIFF, 2 image series (choose one with dataset.series)"
    assert "    frames: 4 along Z" in lines and "    frames: 3 along Z" in lines
    assert "    Z step: 5 um (the file's calibration); dataset.z_step_um overrides it" in lines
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
    assert "    calibration: 1.25 x 1.25 um/px (the file's; tracking: dataset.pixel_um_x/y)" in lines
    assert "    frame interval: 0.05 s (the file's; tracking: dataset.dt_s)" in lines
    tifffile.imwrite(tmp_path / "plain.tif", np.zeros((3, 16, 16), np.uint8), photometric="minisblack")
    plain = describe(tmp_path / "plain.tif")
    assert "    calibration: not recorded (tracking takes 2.494 x 2.491 um/px; dataset.pixel_um_x/y)" in plain
    assert not any("frame interval" in line for line in plain)
