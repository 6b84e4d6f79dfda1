"""The command line and the focus_compare experiment, end to end."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from hydra import compose, initialize_config_dir

from workbench.cli import CONFIG_DIR, config_error_line, run_experiment
from workbench.datatypes import FocusStack
from workbench.experiments.datasets import rng_for
from workbench.focus import score_stack
from workbench.io import read_stack, write_stack
from workbench.params import build
from workbench.synth import NoiseSpec, apply_noise

CONFIGS = Path(CONFIG_DIR)
GROUPS = ["dataset", "noise", "focus", "experiment"]


def _compose(overrides: list[str]):
    with initialize_config_dir(config_dir=CONFIG_DIR, version_base="1.3"):
        return compose(config_name="config", overrides=overrides)


def _options(group: str) -> list[str]:
    return sorted(p.stem for p in (CONFIGS / group).glob("*.yaml"))


@pytest.mark.parametrize(("group", "option"), [(g, o) for g in GROUPS for o in _options(g)])
def test_every_config_composes(group, option):
    cfg = _compose([f"{group}={option}"])
    assert cfg[group] is not None
    assert cfg.seed == 0


def test_mistyped_key_fails_at_composition():
    from hydra.errors import ConfigCompositionException

    with pytest.raises(ConfigCompositionException, match="n_frame"):
        _compose(["dataset.n_frame=3"])


@pytest.fixture(scope="module")
def two_default_runs(tmp_path_factory):
    """focus_compare with the defaults (26 dB, seed 0), run twice into separate directories."""
    dirs = []
    for k in range(2):
        run_dir = tmp_path_factory.mktemp(f"run{k}")
        cfg = _compose(["experiment.print_table=false"])
        run_experiment(cfg, run_dir)
        dirs.append(run_dir)
    return dirs


def test_focus_compare_writes_the_contracted_files(two_default_runs):
    run_dir = two_default_runs[0]
    names = {p.name for p in run_dir.iterdir()}
    assert {
        "focus_curves.csv",
        "focus_summary.csv",
        "fig5_common.png",
        "fig6_wavelet.png",
        "run.json",
        "config.yaml",
    } <= names
    assert ".staging" not in names
    curves = pd.read_csv(run_dir / "focus_curves.csv")
    assert list(curves.columns) == ["stack", "frame", "z_um", "measure", "value", "value_norm"]
    assert curves["frame"].min() == 1 and curves["frame"].max() == 29
    info = json.loads((run_dir / "run.json").read_text())
    for key in ("commit", "seed", "wall_s", "snr_db_mean", "snr_db_sd", "versions"):
        assert key in info
    assert abs(info["snr_db_mean"] - 26.0) <= 0.2


def test_default_stack_peaks_at_frame_12(two_default_runs):
    summary = pd.read_csv(two_default_runs[0] / "focus_summary.csv").set_index("measure")
    assert len(summary) == 11
    assert (summary["true_frame"] == 12).all()
    # Histogram entropy is the measured exception on the default synthetic stack (README):
    # blur fills the grey levels between the dark jaws and the background.
    others = summary.drop(index="histogram_entropy")
    assert (others["peak_frame"] == 12).all(), others["peak_frame"].to_dict()
    assert abs(summary.loc["histogram_entropy", "peak_frame"] - 12) <= 1


def test_same_config_and_seed_give_the_same_bytes(two_default_runs):
    a, b = two_default_runs
    for name in ("focus_curves.csv", "fig5_common.png", "fig6_wavelet.png", "config.yaml"):
        assert (a / name).read_bytes() == (b / name).read_bytes(), name
    # ms_per_frame is a measurement of the machine; every other column repeats exactly
    sa = pd.read_csv(a / "focus_summary.csv").drop(columns="ms_per_frame")
    sb = pd.read_csv(b / "focus_summary.csv").drop(columns="ms_per_frame")
    pd.testing.assert_frame_equal(sa, sb, check_exact=True)


def _recorded(tmp_path: Path, stack: FocusStack, first: int, last: int, *overrides: str):
    """Frames ``first:last`` of ``stack``, every 4th pixel, written to rec.tif; the config reading them."""
    frames = stack.frames[first:last, ::4, ::4]
    recorded = FocusStack(frames, stack.z_um[first:last], "rec", "test", stack.true_frame - first)
    path = write_stack(tmp_path / "rec.tif", recorded)
    return frames, _compose(["dataset=tiff_stack", f"dataset.path={path}", *overrides])


def test_recorded_stack_runs_with_noise_none(tmp_path, default_stack, capsys):
    _, cfg = _recorded(tmp_path, default_stack, 8, 16, "noise=none", "focus=e_phf2")
    run_dir = tmp_path / "out"
    run_experiment(cfg, run_dir)
    printed = capsys.readouterr().out
    assert "SNR (Eq. 8): no noise added" in printed and "inf" not in printed
    summary = pd.read_csv(run_dir / "focus_summary.csv")
    assert summary["measure"].tolist() == ["e_phf2"]
    assert summary.loc[0, "peak_frame"] == 4 and summary.loc[0, "true_frame"] == 4
    assert json.loads((run_dir / "run.json").read_text())["snr_db_mean"] is None  # no noise: infinite


def test_recorded_stack_streams_and_scores_as_the_loaded_stack(tmp_path, default_stack, monkeypatch):
    overrides = ["focus=paper", "experiment.print_table=false", "experiment.save_stack=true"]
    frames, cfg = _recorded(tmp_path, default_stack, 6, 18, *overrides)

    def no_whole_stack(*args, **kwargs):
        raise AssertionError("focus_compare loaded the whole recorded stack")

    with monkeypatch.context() as patched:  # read_stack loads through StackReader.load
        patched.setattr("workbench.io.stacks.StackReader.load", no_whole_stack)
        run_experiment(cfg, tmp_path / "out")
    curves = pd.read_csv(tmp_path / "out" / "focus_curves.csv")
    noisy = read_stack(tmp_path / "out" / "stack.tif")  # the noisy frames, written one at a time
    assert noisy.n_frames == 12 and noisy.true_frame == 6.0
    expected = score_stack(noisy.frames, list(cfg.focus.measures), z_um=noisy.z_um, stack_name="rec")
    np.testing.assert_allclose(curves["value"], expected.curves["value"], rtol=1e-12)
    # the noise drawn frame by frame is the noise drawn for the whole stack at once
    whole, _ = apply_noise(frames, build(NoiseSpec, cfg.noise), rng_for(cfg.seed, 1))
    np.testing.assert_array_equal(noisy.frames, whole)


@pytest.mark.parametrize(
    ("overrides", "message"),
    [
        (["dataset=tiff_stack", "dataset.path=/nonexistent/stack.tif"], "does not exist"),
        (["focus.measures=[smd,sharpness]"], "unknown focus measure 'sharpness'"),
        (["noise.variance=-0.001"], "noise variance -0.001 must be"),
        (["dataset.n_frames=1", "dataset.best_frame=1"], "has 1 frame"),
        (["dataset.focus_um=nan"], "config value dataset.focus_um = nan is not a finite number"),
    ],
)
def test_bad_input_is_one_line_exit_2_and_no_output(cli, tmp_path, overrides, message):
    run_dir = tmp_path / "run"
    result = cli(*overrides, f"hydra.run.dir={run_dir}")
    assert result.returncode == 2, result.stderr
    error_lines = [line for line in result.stderr.splitlines() if line.startswith("workbench: error:")]
    assert len(error_lines) == 1 and message in error_lines[0]
    assert not run_dir.exists()


@pytest.mark.parametrize(
    ("overrides", "message"),
    [
        (
            ["focus=nosuch"],
            "Could not find 'focus/nosuch'; Available options in 'focus': ablation, all, e_phf2,",
        ),
        (
            ["dataset.n_frame=3"],
            "unknown key 'dataset.n_frame' (did you mean n_frames?); the keys of dataset:",
        ),
        (["dataset.focus_um=abc"], "dataset.focus_um: Value 'abc' of type 'str' could not be converted"),
        (["dataset.focus_um=[1"], "override 'dataset.focus_um=[1' does not parse: no viable alternative"),
    ],
)
def test_a_hydra_composition_error_folds_into_one_line(overrides, message):
    from hydra.errors import HydraException

    with pytest.raises(HydraException) as caught:
        _compose(overrides)
    line = config_error_line(caught.value)
    assert message in line
    assert "\n" not in line and "_schema" not in line and "provider=" not in line


def _listed_options(group: str) -> str:
    """The options Hydra lists for a config group: its YAML files (the schemas live under schema/)."""
    from hydra.core.config_store import ConfigStore

    assert group not in ConfigStore.instance().repo  # no schema node among the group's options
    return ", ".join(_options(group))


def _schema_keys(group: str | None) -> str:
    """The keys a user sets in a group's node of the composed config (of the config itself for None), sorted.

    ``_target_`` (the library class a node builds) is not one of them.
    """
    node = _compose([]) if group is None else _compose([])[group]
    return ", ".join(sorted(k for k in node if k not in ("hydra", "_target_")))


#: The errors the CLI folds, as Hydra and OmegaConf raise them, and the one line each must become.
REAL_ERRORS = {
    "unknown option": (
        ["noise=paper26db"],
        lambda: (
            "In 'config': Could not find 'noise/paper26db' (did you mean paper_26db?); "
            f"Available options in 'noise': {_listed_options('noise')}"
        ),
    ),
    "unknown key": (
        ["noise.bogus=1"],
        lambda: f"unknown key 'noise.bogus'; the keys of noise: {_schema_keys('noise')}",
    ),
    "misspelled key": (
        ["noise.varaince=1"],
        lambda: (
            "unknown key 'noise.varaince' (did you mean variance?); "
            f"the keys of noise: {_schema_keys('noise')}"
        ),
    ),
    "misspelled group": (
        ["nosie=none"],
        lambda: "unknown key 'nosie' (did you mean noise?); the keys there: " + _schema_keys(None),
    ),
    "wrong type": (
        ["seed=abc"],
        lambda: (
            "Error merging override seed=abc (seed: Value 'abc' of type 'str' could not be converted "
            "to Integer)"
        ),
    ),
    "missing mandatory value": (["dataset=tiff_stack"], lambda: "Missing mandatory value: dataset.path"),
    "override does not parse": (
        ["seed=[1"],
        lambda: "override 'seed=[1' does not parse: no viable alternative at input '[1'",
    ),
}


def _real_error(overrides: list[str], tmp_path: Path) -> BaseException:
    """Compose ``overrides`` through Hydra's compose API and run the experiment as the CLI does;
    return the Hydra or OmegaConf error raised on the way."""
    from hydra.errors import HydraException
    from omegaconf.errors import OmegaConfBaseException

    with pytest.raises((HydraException, OmegaConfBaseException)) as caught:
        run_experiment(_compose(overrides), tmp_path / "run")
    assert not (tmp_path / "run").exists()
    return caught.value


@pytest.mark.parametrize("case", list(REAL_ERRORS))
def test_a_real_hydra_or_omegaconf_error_folds_into_its_line(case, tmp_path):
    overrides, expected = REAL_ERRORS[case]
    line = config_error_line(_real_error(overrides, tmp_path))
    assert line == expected()


def test_a_missing_value_found_on_resolving_folds_as_when_the_experiment_reads_it():
    """OmegaConf names the key by its last part when the whole config is resolved."""
    from omegaconf import OmegaConf
    from omegaconf.errors import MissingMandatoryValue

    with pytest.raises(MissingMandatoryValue) as caught:
        OmegaConf.to_container(_compose(["dataset=tiff_stack"]), resolve=True, throw_on_missing=True)
    assert "full_key: dataset.path" in str(caught.value)  # the several-line report the CLI folds
    assert config_error_line(caught.value) == "Missing mandatory value: dataset.path"


@pytest.mark.parametrize(
    ("overrides", "expected"),
    [
        *REAL_ERRORS.values(),
        (
            ["experiment=bogus"],
            lambda: (
                "In 'config': Could not find 'experiment/bogus'; Available options in 'experiment': "
                + _listed_options("experiment")
            ),
        ),
    ],
    ids=[*REAL_ERRORS, "unknown experiment"],
)
def test_cli_hydra_error_is_one_line_exit_2_and_no_output(cli, tmp_path, overrides, expected):
    run_dir = tmp_path / "run"
    result = cli(*overrides, f"hydra.run.dir={run_dir}")
    assert result.returncode == 2, result.stderr
    assert result.stderr.splitlines() == [f"workbench: error: {expected()}"]
    assert result.stdout == ""
    assert not run_dir.exists()


def test_cli_true_frame_outside_a_recorded_stack_is_refused(cli, tmp_path):
    path = write_stack(tmp_path / "rec.tif", np.zeros((3, 8, 8), np.uint8))
    result = cli(
        "dataset=tiff_stack",
        f"dataset.path={path}",
        "dataset.true_frame=40",
        "noise=none",
        f"hydra.run.dir={tmp_path / 'run'}",
    )
    assert result.returncode == 2
    assert "workbench: error: true frame 40.0 lies outside the stack's frames 1..3" in result.stderr
    assert not (tmp_path / "run").exists()


def test_cli_selects_a_channel_of_an_ome_tiff(cli, tmp_path, default_stack):
    import tifffile

    frames = default_stack.frames[8:16, ::4, ::4]
    data = np.stack([np.zeros_like(frames), frames], axis=1)  # (Z, C, Y, X): channel 0 is blank
    path = tmp_path / "zc.ome.tif"
    tifffile.imwrite(path, data, metadata={"axes": "ZCYX", "PhysicalSizeZ": 22.2})
    run_dir = tmp_path / "run"
    result = cli(
        "dataset=tiff_stack",
        f"dataset.path={path}",
        "dataset.select={C:1}",
        "noise=none",
        "focus=e_phf2",
        f"hydra.run.dir={run_dir}",
    )
    assert result.returncode == 0, result.stderr
    info = json.loads((run_dir / "run.json").read_text())
    assert info["stack"]["notes"] == [
        "axes ZCYX (Z=8 x C=2): frames along Z, C=1",
        "z step 22.2 um from the file's calibration (OME PhysicalSizeZ)",
    ]
    curves = pd.read_csv(run_dir / "focus_curves.csv")
    np.testing.assert_allclose(curves["z_um"], np.arange(8) * 22.2)
    summary = pd.read_csv(run_dir / "focus_summary.csv")
    assert summary.loc[0, "peak_frame"] == 4  # frame 12 of the default stack


def test_cli_one_frame_tiff_is_refused(cli, tmp_path):
    path = write_stack(tmp_path / "one.tif", np.zeros((1, 8, 8), np.uint8))
    result = cli(
        "dataset=tiff_stack", f"dataset.path={path}", "noise=none", f"hydra.run.dir={tmp_path / 'run'}"
    )
    assert result.returncode == 2 and "at least 2" in result.stderr
    assert not (tmp_path / "run").exists()


def test_paper_set_runs_each_step_as_its_own_run(tmp_path):
    from omegaconf import OmegaConf

    cfg = _compose(["experiment=paper"])
    small = [
        "experiment=focus_compare",
        "experiment.print_table=false",
        "dataset.camera.width_px=160",
        "dataset.camera.height_px=120",
        "dataset.n_frames=7",
        "dataset.best_frame=4",
        "dataset.scene.n_beads=3",
    ]
    OmegaConf.update(cfg, "experiment.steps", {"focus_compare": small}, merge=False)
    run_experiment(cfg, tmp_path / "paper")
    steps = pd.read_csv(tmp_path / "paper" / "steps.csv")
    assert steps["step"].tolist() == ["focus_compare"] and steps["exit_status"].tolist() == [0]
    step_info = json.loads((tmp_path / "paper" / "focus_compare" / "run.json").read_text())
    assert step_info["experiment"] == "focus_compare" and step_info["seed"] == 0
    assert (tmp_path / "paper" / "focus_compare" / "focus_summary.csv").exists()


def test_paper_set_stops_at_a_failing_step(tmp_path):
    from omegaconf import OmegaConf

    from workbench.errors import WorkbenchError

    cfg = _compose(["experiment=paper"])
    OmegaConf.update(cfg, "experiment.steps", {"bad": ["focus.measures=[nope]"]}, merge=False)
    with pytest.raises(WorkbenchError, match="step 'bad' failed with exit status 2"):
        run_experiment(cfg, tmp_path / "paper")
    assert not (tmp_path / "paper" / "steps.csv").exists()


def test_a_note_says_which_crop_each_measure_scores():
    from workbench.focus.crops import crop_notes

    assert crop_notes((480, 640), {"e_phf2": {}, "m_w": {}, "dcte": {}}) == []  # multiples of 8
    assert crop_notes((241, 323), {"tenenbaum": {}, "smd": {}}) == []  # nothing cropped
    assert crop_notes((241, 323), {"e_thf1": {}, "tenenbaum": {}}) == [
        "cropped at the bottom/right, e_thf1: 240 x 322 px of the 241 x 323 frames are scored"
    ]
    every = {"e_thf1": {}, "m1": {}, "e_phf2": {}, "m_w": {}, "dcte": {}, "haar_entropy": {"levels": 1}}
    assert crop_notes((245, 326), every) == [  # multiples of 2, of 4, of 8
        "cropped at the bottom/right, e_thf1, m1, haar_entropy: 244 x 326 px; "
        "e_phf2: 244 x 324 px; m_w, dcte: 240 x 320 px of the 245 x 326 frames are scored"
    ]


def test_a_region_of_interest_is_scored_alone(tmp_path, default_stack, capsys):
    frames = default_stack.frames[6:18]
    path = write_stack(tmp_path / "rec.tif", FocusStack(frames, default_stack.z_um[6:18], "rec", "test", 6.0))
    roi = [250, 120, 140, 96]  # x, y, width, height: the jaws' tips
    cfg = _compose(
        [
            "dataset=tiff_stack",
            f"dataset.path={path}",
            "noise=none",
            "focus.measures=[e_phf2,histogram_entropy,tenenbaum]",
            f"experiment.roi_px=[{','.join(map(str, roi))}]",
            "experiment.save_stack=true",
        ]
    )
    run_experiment(cfg, tmp_path / "out")
    assert "stack: scored the region x=250, y=120, 140 x 96 px" in capsys.readouterr().out
    curves = pd.read_csv(tmp_path / "out" / "focus_curves.csv")
    cut = frames[:, 120 : 120 + 96, 250 : 250 + 140]
    expected = score_stack(cut, list(cfg.focus.measures), z_um=default_stack.z_um[6:18], stack_name="rec")
    np.testing.assert_allclose(curves["value"], expected.curves["value"], rtol=1e-12)
    np.testing.assert_array_equal(read_stack(tmp_path / "out" / "stack.tif").frames, cut)
    assert json.loads((tmp_path / "out" / "run.json").read_text())["roi_px"] == roi


@pytest.mark.parametrize(
    ("roi", "message"),
    [
        ("[600,0,100,100]", r"roi_px \[600, 0, 100, 100\] leaves the 640 x 480 px frame"),
        ("[0,0,1,50]", "width and height must be at least 2 px"),
        ("[1,2,3]", "must be four whole numbers"),
    ],
)
def test_a_region_outside_the_frame_is_refused_before_any_output(tmp_path, roi, message):
    from workbench.errors import ConfigError

    with pytest.raises(ConfigError, match=message):
        run_experiment(_compose([f"experiment.roi_px={roi}"]), tmp_path / "run")
    assert not (tmp_path / "run").exists()


def test_any_non_finite_config_value_is_refused_by_its_key(tmp_path):
    from workbench.config import non_finite_value
    from workbench.errors import ConfigError

    assert non_finite_value(_compose([])) is None  # the defaults hold none
    cfg = _compose(
        ["experiment=tracking_compare", "experiment.sequences.rotation.rotation_deg_per_frame=inf"]
    )
    assert non_finite_value(cfg) == "experiment.sequences.rotation.rotation_deg_per_frame = inf"
    with pytest.raises(ConfigError, match=r"dataset\.optics\.na = nan"):
        run_experiment(_compose(["dataset.optics.na=nan"]), tmp_path / "run")
    assert not (tmp_path / "run").exists()
