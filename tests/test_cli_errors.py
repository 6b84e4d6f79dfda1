"""Bad input through the command line: one line, exit 2, and nothing left behind.

A failed run removes its directory and the parent folders Hydra created for it (and
only those); an override that does not parse unquoted gets the quoted form; a
launcher that cannot run here (Slurm off a cluster, a plugin or package not
installed) is refused before the sweep's folder is made.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest
from hydra.core.override_parser.overrides_parser import OverridesParser
from hydra.errors import OverrideParseException

from workbench.app import quoting_hint

SLURM_OFF_CLUSTER = (
    "workbench: error: hydra/launcher=slurm submits to a Slurm cluster, and no 'sbatch' was found on "
    "this machine (run it on a cluster's login node, or use hydra/launcher=joblib)"
)


def _cli(cli, cwd: Path, *args: str, env: dict[str, str] | None = None):
    """``workbench ARGS`` run in ``cwd`` (where ``results/`` goes), in this process (the ``cli`` fixture)."""
    return cli(*args, cwd=cwd, env=env)


def _error_lines(result) -> list[str]:
    return [line for line in result.stderr.splitlines() if line.startswith("workbench: error:")]


def _tree(root: Path) -> list[str]:
    return sorted(str(p.relative_to(root)) for p in root.rglob("*"))


def test_an_unknown_measure_leaves_no_folder_behind(cli, tmp_path):
    result = _cli(cli, tmp_path, "focus.measures=[e_phf2,foobar]")
    assert result.returncode == 2, result.stderr
    assert result.stderr.splitlines()[0].startswith("workbench: error: unknown focus measure 'foobar'")
    assert len(result.stderr.splitlines()) == 1
    assert _tree(tmp_path) == []  # no results/, no results/focus_compare/


def test_a_failed_run_keeps_the_folders_that_were_there_before(cli, tmp_path):
    (tmp_path / "results" / "focus_compare").mkdir(parents=True)  # empty, but not the run's
    result = _cli(cli, tmp_path, "focus.measures=[foobar]")
    assert result.returncode == 2, result.stderr
    assert _tree(tmp_path) == ["results", "results/focus_compare"]


def test_a_failed_run_into_an_existing_folder_takes_out_only_what_it_wrote(cli, tmp_path):
    (tmp_path / "keep").mkdir()
    (tmp_path / "keep" / "notes.txt").write_text("mine\n")
    result = _cli(cli, tmp_path, "focus.measures=[foobar]", "hydra.run.dir=keep/../keep")
    assert result.returncode == 2, result.stderr
    assert _tree(tmp_path) == ["keep", "keep/notes.txt"]  # the run's .hydra/ and log went


def test_a_sweep_whose_every_job_failed_leaves_no_folder_behind(cli, tmp_path):
    (tmp_path / "results").mkdir()
    result = _cli(cli, tmp_path, "-m", "focus.measures=[foobar]", "seed=0,1")
    assert result.returncode == 2, result.stderr
    assert len(_error_lines(result)) == 1
    assert _tree(tmp_path) == ["results"]  # results/multirun/focus_compare/DATE went, results stays


def test_an_unquoted_non_ascii_path_is_one_line_with_the_quoted_form(cli, tmp_path):
    result = _cli(cli, tmp_path, "dataset=tiff_stack", "dataset.path=/tmp/données/stack.tif")
    assert result.returncode == 2, result.stderr
    assert result.stderr.splitlines() == [
        "workbench: error: override 'dataset.path=/tmp/données/stack.tif' does not parse: 'é' cannot "
        "appear unquoted; quote the value: dataset.path='/tmp/données/stack.tif' "
        """(in a shell: "dataset.path='/tmp/données/stack.tif'")"""
    ]
    assert result.stdout == "" and _tree(tmp_path) == []


@pytest.mark.parametrize(
    "value",
    [
        "/tmp/données/stack.tif",
        "/data/日本/stack.tif",
        "/data/run 1=a.tif",
        "/data/run[1]/stack.tif",
        "/data/stack(1).tif",
        "/data/{a}.tif",
        "/data/a#b.tif",
        "~/stack.tif",
        "/data/a!b&c.tif",
        "/data/it's.tif",
        """/data/it's "x"=1.tif""",
        r"C:\data\a=b.tif",
        "C:\\data\\out=1\\",  # a backslash before the closing quote is doubled
    ],
)
def test_a_value_refused_unquoted_gets_a_quoted_form_that_parses_to_it(value):
    override = f"dataset.path={value}"
    parser = OverridesParser.create()
    with pytest.raises(OverrideParseException):
        parser.parse_overrides([override])
    hint = quoting_hint(override)
    assert hint.startswith("; quote the value: dataset.path=")
    quoted = hint.removeprefix("; quote the value: ").split(" (in a shell: ")[0]
    assert parser.parse_overrides([quoted])[0].value() == value
    shell = hint.split(" (in a shell: ", 1)[1].removesuffix(")")
    echoed = subprocess.run(["sh", "-c", f"printf %s {shell}"], capture_output=True, text=True, check=True)
    assert echoed.stdout == quoted  # the shell form hands Hydra exactly the quoted override


@pytest.mark.parametrize(
    "override",
    [
        "seed=[1",  # a list left open: quoting would hide the mistake
        "dataset.roi_px={x:1",  # a dict left open
        "dätaset.path=/x",  # the key itself does not parse
        "dataset.path='/tmp/données",  # quoted already (the closing quote is missing)
        "dataset.path=",
    ],
)
def test_no_quoting_hint_where_quoting_would_not_say_what_was_meant(override):
    assert quoting_hint(override) == ""


def test_slurm_off_a_cluster_is_one_line_exit_2_and_no_sweep_folder(cli, tmp_path):
    env = {**os.environ, "PATH": str(Path(sys.executable).parent)}  # no sbatch there
    result = _cli(cli, tmp_path, "-m", "hydra/launcher=slurm", env=env)
    assert result.returncode == 2, result.stderr
    assert result.stderr.splitlines() == [SLURM_OFF_CLUSTER]
    assert result.stdout == "" and _tree(tmp_path) == []


def test_an_sbatch_that_refuses_the_sweep_is_one_workbench_line_and_no_sweep_folder(cli, tmp_path):
    bin_dir = tmp_path / "bin"
    bin_dir.mkdir()
    for name, script in (
        ("sbatch", "echo 'sbatch: error: invalid partition specified: nope' >&2; exit 1"),
        ("srun", "exit 0"),
    ):
        (bin_dir / name).write_text(f"#!/bin/sh\n{script}\n")
        (bin_dir / name).chmod(0o755)
    run_in = tmp_path / "run"
    run_in.mkdir()
    env = {**os.environ, "PATH": f"{bin_dir}{os.pathsep}{os.environ['PATH']}"}
    result = _cli(cli, run_in, "-m", "hydra/launcher=slurm", "hydra.launcher.partition=nope", env=env)
    assert result.returncode == 2, result.stderr
    assert _error_lines(result) == [
        "workbench: error: hydra/launcher=slurm could not submit the sweep's jobs: "
        "sbatch: error: invalid partition specified: nope"
    ]
    assert "Traceback" not in result.stderr
    assert _tree(run_in) == []  # neither the sweep's folder nor submitit's submission files


def test_a_launcher_whose_package_is_missing_is_one_line_exit_2(tmp_path):
    """joblib hidden from the import system, as when hydra-joblib-launcher's joblib is not installed."""
    code = (
        "import sys\n"
        "class Hide:\n"
        "    def find_spec(self, name, path=None, target=None):\n"
        "        if name == 'joblib' or name.startswith('joblib.'):\n"
        "            raise ModuleNotFoundError(name)\n"
        "sys.meta_path.insert(0, Hide())\n"
        "from workbench.cli import main\n"
        "main(['-m', 'hydra/launcher=joblib'])\n"
    )
    result = subprocess.run(
        [sys.executable, "-c", code], cwd=tmp_path, capture_output=True, text=True, timeout=300
    )
    assert result.returncode == 2, result.stderr
    assert result.stderr.splitlines() == [
        "workbench: error: hydra/launcher=joblib needs joblib, not installed here "
        "(pip install -e '.[parallel]')"
    ]
    assert _tree(tmp_path) == []


def test_ray_without_its_plugin_is_one_line_exit_2_naming_the_extra(cli, tmp_path):
    import importlib.util

    if importlib.util.find_spec("hydra_plugins.hydra_ray_launcher") is not None:
        pytest.skip("hydra-ray-launcher is installed")
    result = _cli(cli, tmp_path, "-m", "hydra/launcher=ray")
    assert result.returncode == 2, result.stderr
    [line] = result.stderr.splitlines()
    assert line.startswith("workbench: error: In 'hydra/config': Could not find 'hydra/launcher/ray'")
    assert line.endswith(
        "; hydra/launcher=ray needs hydra-ray-launcher, not installed here (pip install -e '.[ray]')"
    )
    assert _tree(tmp_path) == []


def test_a_key_of_another_rig_option_names_that_option(cli, tmp_path):
    result = _cli(cli, tmp_path, "experiment=grasp_trials", "rig.config_file=/lab/MMConfig.cfg")
    assert result.returncode == 2, result.stderr
    assert _error_lines(result) == [
        "workbench: error: unknown key 'rig.config_file' for rig=sim: a key of rig=mmcore "
        "(choose it, or an option of your own built on it)"
    ]
    assert _tree(tmp_path) == []


def test_a_local_settings_file_with_a_key_of_another_rig_names_the_file_and_the_option(cli, tmp_path):
    lab = tmp_path / "lab"
    (lab / "local").mkdir(parents=True)
    (lab / "local" / "default.yaml").write_text(
        "# @package _global_\nrig:\n  config_file: /lab/MMConfig.cfg\n", encoding="utf-8"
    )
    result = _cli(cli, tmp_path, "--config-dir", str(lab), "experiment=grasp_trials")
    assert result.returncode == 2, result.stderr
    assert _error_lines(result) == [
        "workbench: error: unknown key 'rig.config_file' in local/default for rig=sim: a key of "
        "rig=mmcore (choose it, or an option of your own built on it)"
    ]
