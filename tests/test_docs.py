"""The documentation's commands: the README's quick start and every tutorial's commands run as written.

The site itself (its strict build, its API pages) is tests/test_docs_site.py.
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
BIN = Path(sys.executable).parent

#: Pages whose commands run in the fast suite; the others' are marked slow.
FAST_PAGES = ("tutorials/stack.md", "cli.md")


def test_readme_is_a_short_guide_with_the_two_commands():
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    assert len(text.splitlines()) <= 200
    assert "make reproduce" in text and "make test" in text
    assert "import workbench as wb" in text


def test_the_readme_quickstart_runs_as_written(tmp_path):
    (code,) = re.findall(r"^```python\n(.*?)^```", (ROOT / "README.md").read_text(), re.MULTILINE | re.DOTALL)
    assert len(code.splitlines()) <= 10
    result = subprocess.run(
        [sys.executable, "-c", code], cwd=tmp_path, capture_output=True, text=True, timeout=300
    )
    assert result.returncode == 0, result.stderr
    assert (tmp_path / "my_stack.tif").is_file()


# ---------------------------------------------------------------------- the tutorials' commands

_FENCE = re.compile(r"^```(\w+)\n(.*?)^```", re.MULTILINE | re.DOTALL)


def _blocks(page: Path) -> list[tuple[str, str]]:
    """The runnable blocks of a page in order: ("console", one command) or ("python", code)."""
    blocks = []
    for lang, body in _FENCE.findall(page.read_text(encoding="utf-8")):
        if lang == "python":
            blocks.append(("python", body))
        elif lang == "console":
            command = ""
            for line in body.splitlines():
                if line.startswith("$ "):
                    command = line[2:]
                elif command and not line.strip():
                    continue
                elif command:
                    command += "\n" + line
                else:
                    continue
                if not command.endswith("\\"):
                    blocks.append(("console", command))
                    command = ""
    return blocks


def _pages() -> list:
    params = []
    for page in sorted([*DOCS.glob("tutorials/*.md"), *DOCS.glob("science/*.md"), DOCS / "cli.md"]):
        rel = page.relative_to(DOCS).as_posix()
        if not _blocks(page):
            continue
        marks = [] if rel in FAST_PAGES else [pytest.mark.slow]
        params.append(pytest.param(rel, marks=marks, id=rel))
    return params


def test_the_fast_pages_have_commands():
    for rel in FAST_PAGES:
        assert any(kind == "console" for kind, _ in _blocks(DOCS / rel)), rel


@pytest.mark.parametrize("rel", _pages())
def test_a_pages_commands_run_as_written(rel, tmp_path):
    """Every command and Python block of the page, in order, from a copy of the project root."""
    project = tmp_path / "project"
    project.mkdir()
    (project / ".venv").symlink_to(ROOT / ".venv")
    for name in ("configs", "datasets_synth"):
        (project / name).symlink_to(ROOT / name)
    # the shared real recordings lie beside the project, as beside a clone (../shared)
    if (ROOT.parent / "shared").is_dir():
        (tmp_path / "shared").symlink_to(ROOT.parent / "shared")
    env = {k: v for k, v in os.environ.items() if k != "HYDRA_FULL_ERROR"}
    for kind, code in _blocks(DOCS / rel):
        if "../shared/" in code and not (tmp_path / "shared").is_dir():
            pytest.skip("the shared real recordings are not beside this project")
        if kind == "python":
            args = [str(project / ".venv" / "bin" / "python"), "-c", code]
        else:
            args = ["bash", "-euo", "pipefail", "-c", code]
        result = subprocess.run(args, cwd=project, env=env, capture_output=True, text=True, timeout=600)
        assert result.returncode == 0, f"{code}\n{result.stdout[-2000:]}\n{result.stderr[-2000:]}"
    shutil.rmtree(project / "results", ignore_errors=True)
