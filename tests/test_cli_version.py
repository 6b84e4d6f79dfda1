"""``workbench --version [-v]``: the workbench's own version, at once, and the packages' with -v."""

from __future__ import annotations

import subprocess
import sys
import tomllib
from importlib import metadata
from pathlib import Path

import pytest

import workbench
from workbench.cli import main

ROOT = Path(__file__).resolve().parents[1]


def _installed(name: str) -> str | None:
    try:
        return metadata.version(name)
    except metadata.PackageNotFoundError:
        return None


def _cli(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "workbench", *args], capture_output=True, text=True, timeout=60
    )


def test_the_version_is_written_once_for_the_package_and_its_metadata():
    project = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))["project"]
    if "version" in project:  # a static version in pyproject.toml must be the package's
        assert project["version"] == workbench.__version__
    else:
        assert "version" in project["dynamic"]
    assert metadata.version("micromanip-workbench") == workbench.__version__


def test_version_prints_the_workbench_version_not_hydra_s():
    result = _cli("--version")
    assert result.returncode == 0, result.stderr
    assert result.stdout == f"workbench {workbench.__version__}\n"
    assert result.stderr == ""


@pytest.mark.parametrize("args", [["--version", "-v"], ["-v", "--version"], ["--version", "--verbose"]])
def test_version_verbose_lists_python_and_the_packages(args, capsys):
    main(args)
    lines = capsys.readouterr().out.splitlines()
    assert lines[0] == f"workbench {workbench.__version__}"
    found = dict(line.split(" ", 1) for line in lines[1:])
    assert found["python"] == ".".join(map(str, sys.version_info[:3]))
    for name in ("numpy", "scipy", "PyWavelets", "scikit-image", "opencv-python-headless", "pandas"):
        assert found[name] == metadata.version(name), name
    for name in ("matplotlib", "hydra-core", "omegaconf", "tifffile", "trackpy"):
        assert found[name] == metadata.version(name), name
    for name in ("laptrack", "pymmcore-plus", "numba", "joblib", "submitit", "ray"):  # when installed
        assert found.get(name) == _installed(name), name


def test_version_answers_without_importing_the_hydra_application():
    code = (
        "import sys; from workbench.cli import main; main(['--version', '-v']); "
        "print(sorted(m for m in ('workbench.app', 'hydra', 'numpy', 'workbench.focus') if m in sys.modules))"
    )
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert result.returncode == 0, result.stderr
    assert result.stdout.splitlines()[-1] == "[]"


def test_run_json_versions_list_trackpy_and_the_installed_optional_packages():
    from workbench.runinfo import versions

    found = versions()
    assert next(iter(found)) == "python" and found["trackpy"] == metadata.version("trackpy")
    for name in ("laptrack", "pymmcore-plus", "numba"):
        assert found.get(name) == _installed(name), name
    assert "joblib" not in found and "ray" not in found  # how jobs were launched is not a result's
