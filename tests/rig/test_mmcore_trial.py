"""One grasp trial on Micro-Manager's demo devices, through MMCore for real (mm-test-adapters, offline)."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
from rig_helpers import mm_rig

from workbench.rig.trial_log import TrialLog
from workbench.rig.trials import REASONS, Condition, run_trials


def test_one_trial_on_the_demo_devices_ends_classified_and_safe(mm_core, tmp_path):
    def make(cond, ss):
        rig = mm_rig(mm_core)
        rig.stage.home()
        rig.stage.move_to_um(z=100.0)
        rig.focus.move_to_um(150.0)  # the search then spans 216.6 down to -205.2 um, inside the demo's +-300
        return rig, None

    with TrialLog(tmp_path / "trials.sqlite") as log:
        (result,) = run_trials([Condition(seed=0)], 1, make, log, backend="mmcore", progress=False)
        row = log.trials().iloc[0]
        events = log.events(int(row["id"]))
    # The demo camera's beads blur with the focus stage but show no gripper: the focus curve has one
    # maximum, so the two planes cannot be identified and the trial fails as such, not as a crash.
    assert (result.status, result.reason) == ("failed", "focus_failed")
    assert row["backend"] == "mmcore" and row["reason"] in REASONS and row["safe"] == 1
    assert "template" in set(events["kind"]) and "stopped" in set(events["kind"])
    # what MMCore reports after the stop: jaws at rest (0 V into the DA), Z raised, the platform still
    assert float(mm_core.getProperty("Amplifier", "Voltage")) == pytest.approx(0.0)
    assert mm_core.getPosition("ManipZ") == pytest.approx(200.0, abs=0.01)  # 100 um + the 100 um raise
    assert not mm_core.deviceBusy("ManipXY") and not mm_core.deviceBusy("ManipZ")
    # the global search really drove the focus stage through MMCore: 20 frames a revolution (22.2 um)
    # apart from 3 revolutions above the start, ending at 150 + (3 - 19) * 22.2 = -205.2 um
    assert mm_core.getPosition("Focus") == pytest.approx(-205.2, abs=0.12)
    assert pd.isna(row["depth_um"])  # no depth without two planes


def test_a_user_configuration_file_names_the_devices(tmp_path, mm_core):
    """A Micro-Manager .cfg with the lab's labels, loaded by MMCore itself (demo adapters stand in)."""
    import mm_test_adapters

    from workbench.rig.mmcore import MMCoreSpec, MMDevices, close_core, load_core, make_mmcore_rig

    cfg = tmp_path / "lab.cfg"
    cfg.write_text(
        "\n".join(
            [
                "Property,Core,Initialize,0",
                "Device,IX71 Camera,DemoCamera,DCam",
                "Device,IX71 Focus,DemoCamera,DStage",
                "Device,MMS-77 Gripper XY,DemoCamera,DXYStage",
                "Device,MMS-77 Gripper Z,DemoCamera,DStage",
                "Device,MMS-77 Platform,DemoCamera,DXYStage",
                "Device,E-503 Input,DemoCamera,D-DA",
                "Property,Core,Initialize,1",
                "Property,Core,Camera,IX71 Camera",
                "Property,Core,Focus,IX71 Focus",
                "",
            ]
        )
    )
    spec = MMCoreSpec(
        config_file=str(cfg),
        adapter_path=mm_test_adapters.device_adapter_path(),
        devices=MMDevices(
            camera="IX71 Camera",
            focus="IX71 Focus",
            stage_xy="MMS-77 Gripper XY",
            stage_z="MMS-77 Gripper Z",
            platform_xy="MMS-77 Platform",
            amplifier="E-503 Input",
        ),
        stage_travel_um=(-15_000.0, 15_000.0, -15_000.0, 15_000.0, -300.0, 300.0),
        focus_travel_um=(-300.0, 300.0),
        z_reference_um=-250.0,
        clock="virtual",
    )
    core = load_core(spec)
    try:
        rig, _ = make_mmcore_rig(spec, core)
        assert rig.camera.snap().shape == (512, 512)
        assert rig.gripper.set_voltage_v(65.0) == 65.0
        assert float(core.getProperty("E-503 Input", "Voltage")) == pytest.approx(6.5)  # gain 10
        rig.stage.home()
        rig.stage.move_to_um(50.0, -25.0, 40.0)
        assert core.getXYPosition("MMS-77 Gripper XY") == pytest.approx((50.0, -25.0), abs=0.01)
        assert core.getPosition("MMS-77 Gripper Z") == pytest.approx(40.0)
        rig.focus.move_by_revolutions(2)
        assert core.getPosition("IX71 Focus") == pytest.approx(44.4, abs=0.06)
    finally:
        close_core(core)


def test_a_12_bit_camera_frame_is_shifted_to_the_top_of_uint16(mm_core):
    from workbench.rig.mmcore import MMCamera

    camera = mm_core.getCameraDevice()
    before = {p: mm_core.getProperty(camera, p) for p in ("PixelType", "BitDepth")}
    try:
        mm_core.setProperty(camera, "PixelType", "16bit")
        mm_core.setProperty(camera, "BitDepth", "12")
        assert mm_core.getImageBitDepth() == 12
        mm_core.snapImage()
        raw = mm_core.getImage()
        frame = MMCamera(mm_core, camera, (2.494, 2.491))._do_snap()  # the demo's pattern is fixed
        assert frame.dtype == np.uint16 and raw.dtype == np.uint16
        np.testing.assert_array_equal(frame, raw.astype(np.uint16) * 16)
        assert raw.max() < 4096 and frame.max() == raw.max() * 16
    finally:
        for prop, value in before.items():
            mm_core.setProperty(camera, prop, value)


def test_levels_of_a_b_bit_camera_fill_their_type():
    from workbench.rig.mmcore import to_type_full_scale

    frame = np.array([[0, 1, 4095]], np.uint16)
    np.testing.assert_array_equal(to_type_full_scale(frame, 12), [[0, 16, 65520]])
    np.testing.assert_array_equal(to_type_full_scale(frame, 16), frame)  # the type's own bits
    assert to_type_full_scale(frame, 16) is frame
    eight = np.array([[3, 255]], np.uint8)
    assert to_type_full_scale(eight, 8) is eight
    np.testing.assert_array_equal(to_type_full_scale(np.array([[3]], np.uint8), 6), [[12]])
    floats = np.zeros((2, 2), np.float32)
    assert to_type_full_scale(floats, 12) is floats
