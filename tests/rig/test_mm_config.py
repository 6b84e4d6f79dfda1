"""A lab's Micro-Manager configuration through the command line: roles, the trial log, one-line failures."""

from __future__ import annotations

import json
import os
import sqlite3
from pathlib import Path

import pytest
from rig_helpers import HAVE_MMCORE, NO_MMCORE

pytestmark = pytest.mark.skipif(not HAVE_MMCORE, reason=NO_MMCORE)

ROOT = Path(__file__).resolve().parents[2]


def _demo_cfg() -> Path:
    import mm_test_adapters

    return Path(mm_test_adapters.device_adapter_path()) / "MMConfig_demo.cfg"


def _cli(cli, tmp_path, *overrides, env=None):
    """``workbench experiment=grasp_trials ...`` in this process; (returncode, stdout, stderr)."""
    args = [
        "experiment=grasp_trials",
        f"hydra.run.dir={tmp_path}/run",
        f"experiment.trial_log={tmp_path}/trials.sqlite",
        "experiment.progress=false",
        "experiment.n_trials=1",
        *overrides,
    ]
    full_env = {k: v for k, v in os.environ.items() if k != "WORKBENCH_MM_CONFIG"}
    full_env.update(env or {})
    result = cli(*args, cwd=ROOT, env=full_env)
    return result.returncode, result.stdout, result.stderr


def _trials(tmp_path):
    with sqlite3.connect(tmp_path / "trials.sqlite") as db:
        db.row_factory = sqlite3.Row
        return [dict(r) for r in db.execute("SELECT * FROM trials")]


def _assert_one_line_exit_2(rc, err, *fragments):
    lines = [ln for ln in err.splitlines() if ln.strip() and "DEBUG" not in ln]
    assert rc == 2, err
    assert len(lines) == 1 and lines[0].startswith("workbench: error: "), err
    assert "Traceback" not in err
    for fragment in fragments:
        assert fragment in lines[0], lines[0]


def test_micro_manager_s_own_demo_configuration_runs_a_trial_and_logs_it(cli, tmp_path):
    cfg = _demo_cfg()
    rc, _out, err = _cli(cli, tmp_path, "rig=mmcore", f"rig.config_file={cfg}")
    assert rc == 0, err
    (row,) = _trials(tmp_path)
    # MMConfig_demo.cfg has a camera, a focus stage and one XY stage, but no manipulator: not fitted
    assert row["status"] == "failed" and row["reason"] == "device_error" and row["safe"] == 1
    assert "no amplifier input" in row["message"] or "no manipulator" in row["message"]
    assert row["mm_config"] == str(cfg.resolve())
    import hashlib

    assert row["mm_config_sha256"] == hashlib.sha256(cfg.read_bytes()).hexdigest()
    roles = json.loads(row["roles"])
    assert (roles["camera"], roles["focus"], roles["platform_xy"], roles["stage_xy"]) == (
        "Camera",
        "Z",
        "XY",
        None,
    )
    adapters = json.loads(row["adapters"])
    assert adapters["camera"]["library"] == "DemoCamera" and adapters["camera"]["device"] == "DCam"


def test_the_environment_variable_s_path_is_what_reaches_mmcore(tmp_path, monkeypatch):
    """The route end to end: the path MMCore's loadSystemConfiguration receives is the variable's."""
    import pymmcore_plus
    from omegaconf import OmegaConf

    from workbench.rig.experiment import rig_factory

    cfg = _demo_cfg()
    seen: list[str] = []

    class SpyCore(pymmcore_plus.CMMCorePlus):
        def loadSystemConfiguration(self, fileName):
            seen.append(str(fileName))
            return super().loadSystemConfiguration(fileName)

    monkeypatch.setattr(pymmcore_plus, "CMMCorePlus", SpyCore)
    monkeypatch.setenv("WORKBENCH_MM_CONFIG", str(cfg))
    from hydra import compose, initialize_config_dir
    from rig_helpers import CONFIG_DIR

    with initialize_config_dir(config_dir=CONFIG_DIR, version_base="1.3"):
        composed = compose(config_name="config", overrides=["experiment=grasp_trials", "rig=mmcore"])
    assert OmegaConf.select(composed, "rig.config_file") == str(cfg)
    make_rig, backend = rig_factory(composed.rig)
    assert backend == "mmcore" and seen == [str(cfg.resolve())]
    assert make_rig.rig_info["mm_config"] == str(cfg.resolve())


def test_the_environment_variable_through_the_command_line(cli, tmp_path):
    rc, _out, err = _cli(cli, tmp_path, "rig=mmcore", env={"WORKBENCH_MM_CONFIG": str(_demo_cfg())})
    assert rc == 0, err
    (row,) = _trials(tmp_path)
    assert row["mm_config"] == str(_demo_cfg().resolve())


def test_no_file_and_no_variable_loads_the_demo_devices(cli, tmp_path):
    rc, _out, err = _cli(cli, tmp_path, "rig=mmcore")
    assert rc == 0, err
    (row,) = _trials(tmp_path)
    assert row["mm_config"] == "demo devices" and row["mm_config_sha256"] is None
    assert json.loads(row["roles"])["stage_xy"] == "ManipXY"


def _cfg(tmp_path, lines):
    path = tmp_path / "lab.cfg"
    path.write_text("\n".join(["Property,Core,Initialize,0", *lines, "Property,Core,Initialize,1", ""]))
    return path


LAB = [
    "Device,Cam,DemoCamera,DCam",
    "Device,Z,DemoCamera,DStage",
    "Device,XY,DemoCamera,DXYStage",
    "Device,GripXY,DemoCamera,DXYStage",
    "Device,GripZ,DemoCamera,DStage",
    "Device,DA,DemoCamera,D-DA",
]
CORE = ["Property,Core,Camera,Cam", "Property,Core,Focus,Z", "Property,Core,XYStage,XY"]


def test_a_lab_s_labels_are_detected(tmp_path):
    from workbench.rig.mmcore import MMCoreSpec, close_core, load_core, resolve_roles

    path = tmp_path / "lab.cfg"
    path.write_text("\n".join(["Property,Core,Initialize,0", *LAB, "Property,Core,Initialize,1", *CORE, ""]))
    core = load_core(MMCoreSpec(config_file=str(path)))
    try:
        roles = resolve_roles(core)
        assert (roles.stage_xy, roles.stage_z, roles.amplifier) == ("GripXY", "GripZ", "DA")
    finally:
        close_core(core)


@pytest.mark.parametrize(
    ("lines", "overrides", "fragments"),
    [
        (None, ["rig.config_file=/no/such/MMConfig.cfg"], ["/no/such/MMConfig.cfg", "no such"]),
        (["Device,Cam,DemoCamera"], [], ["could not load"]),  # unparseable
        (["Device,Cam,NoSuchAdapter,DCam"], [], ["could not load", "NoSuchAdapter"]),
        ([*LAB, *CORE], ["rig.devices.stage_z=XY"], ["rig.devices.stage_z = 'XY' is not a Z stage", "GripZ"]),
        (
            [*LAB, *CORE],
            ["rig.devices.stage_xy=Nope"],
            ["'Nope' is not loaded", "loaded XY stages: XY, GripXY"],
        ),
        ([*LAB, *CORE, "Device,DA2,DemoCamera,D-DA"], [], ["rig.devices.amplifier", "DA, DA2", "name one"]),
        ([*LAB, *CORE], ["rig.amplifier_gain=1"], ["need 100 V on DA.Voltage, out of its range [0, 10]"]),
    ],
    ids=["missing", "unparseable", "adapter", "wrong_type", "no_device", "two_candidates", "out_of_range"],
)
def test_a_bad_configuration_is_one_line_and_exit_2(cli, tmp_path, lines, overrides, fragments):
    file = [] if lines is None else [f"rig.config_file={_cfg(tmp_path, lines)}"]
    rc, _out, err = _cli(cli, tmp_path, "rig=mmcore", *file, *overrides)
    _assert_one_line_exit_2(rc, err, *fragments)
    assert not (tmp_path / "trials.sqlite").exists()  # refused before any trial


def test_a_failed_load_leaves_the_amplifier_at_rest_and_the_stages_stopped(tmp_path):
    from pymmcore_plus import CMMCorePlus

    from workbench.rig.errors import DeviceConfigError
    from workbench.rig.mmcore import MMCoreSpec, load_core

    calls: list[tuple] = []

    class SpyCore(CMMCorePlus):
        def stop(self, label):
            calls.append(("stop", label))
            return super().stop(label)

        def setProperty(self, label, prop, value):
            calls.append(("set", label, prop, value))
            return super().setProperty(label, prop, value)

    path = _cfg(tmp_path, [*LAB, *CORE])
    with pytest.raises(DeviceConfigError, match="out of its range"):
        load_core(MMCoreSpec(config_file=str(path), amplifier_gain=1.0), core=SpyCore())
    assert {("stop", s) for s in ("Z", "XY", "GripXY", "GripZ")} <= set(calls)
    assert ("set", "DA", "Voltage", 0.0) in calls
