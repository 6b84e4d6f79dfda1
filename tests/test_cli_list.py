"""What the command line shows: ``workbench --help``, ``workbench list``, "did you mean"."""

from __future__ import annotations

import subprocess
import sys
import time

import pytest

from workbench.listing import KINDS, listing, option_descriptions


def _subprocess(*args: str) -> subprocess.CompletedProcess:
    """``python -m workbench ARGS`` in a new interpreter: what a user's shell starts."""
    return subprocess.run(
        [sys.executable, "-m", "workbench", *args], capture_output=True, text=True, timeout=120
    )


def _run(cli, *args: str):
    """``workbench ARGS`` in this process (the ``cli`` fixture)."""
    return cli(*args)


def test_help_is_quick_and_names_no_schema():
    start = time.perf_counter()
    result = _subprocess("--help")
    elapsed = time.perf_counter() - start
    assert result.returncode == 0, result.stderr
    assert elapsed < 2.0, elapsed
    assert "schema" not in result.stdout
    for group, option in [("experiment", "focus_compare"), ("noise", "paper_26db"), ("tracker", "pcss")]:
        line = next(line for line in result.stdout.splitlines() if line.strip().startswith(group))
        assert option in line
    assert "workbench list" in result.stdout


def test_help_lists_every_option_file(cli):
    result = _run(cli, "experiment=focus_compare", "-h")
    for option in option_descriptions("dataset"):
        assert option in result.stdout


@pytest.mark.slow  # Hydra lists every option of every group: ~15 s of its own work
def test_hydra_help_is_still_hydras(cli):
    result = _run(cli, "--hydra-help")
    assert result.returncode == 0 and "Hydra" in result.stdout


def test_hydra_help_goes_to_the_hydra_application_and_not_to_the_workbench_help(monkeypatch, capsys):
    import sys

    import workbench.app
    from workbench.cli import main

    reached = []
    monkeypatch.setattr(workbench.app, "main", lambda: reached.append(sys.argv[1:]))
    monkeypatch.setattr(sys, "argv", list(sys.argv))
    main(["--hydra-help"])
    main(["experiment=track", "--hydra-help", "-h"])
    assert reached == [["--hydra-help"], ["experiment=track", "--hydra-help", "-h"]]
    assert capsys.readouterr().out == ""  # the workbench's own help was not printed


def test_list_measures_prints_the_41_with_descriptions(cli):
    result = _run(cli, "list", "measures")
    assert result.returncode == 0, result.stderr
    lines = result.stdout.splitlines()
    assert len(lines) == 41
    names = [line.split()[0] for line in lines]
    assert names[names.index("e_phf2")] == "e_phf2" and "tenenbaum" in names
    assert all(len(line.split(None, 1)) == 2 for line in lines)  # each has a description


@pytest.mark.parametrize("kind", [k for k in KINDS if k != "measures"])
def test_every_listing_has_one_described_line_a_name(kind):
    rows = listing(kind)
    assert rows and all(text and "\n" not in text for text in rows.values()), rows


def test_listings_name_the_config_options():
    assert set(listing("experiments")) >= {"focus_compare", "tracking_compare", "grasp_trials", "paper"}
    assert set(listing("rigs")) >= {"sim", "mmcore", "mmcore_demo"}
    from workbench.tracking.detect import DETECTORS

    assert set(listing("detectors")) == set(DETECTORS) >= {"hough", "edges", "zncc"}
    assert "tiff_stack" in listing("datasets") and "enhanced_pcss" in listing("trackers")


def test_list_of_an_unknown_kind_is_one_line_exit_2(cli):
    result = _run(cli, "list", "meassures")
    assert result.returncode == 2
    assert result.stderr.splitlines() == [
        "workbench: error: unknown listing 'meassures'; did you mean measures? "
        "choose from measures, detectors, trackers, experiments, rigs, datasets"
    ]


def test_list_alone_says_what_it_lists(cli):
    result = _run(cli, "list")
    assert result.returncode == 0 and all(kind in result.stdout for kind in KINDS)


def test_a_misspelled_group_is_one_line_naming_it_exit_2(cli, tmp_path):
    result = _run(cli, "nosie=none", f"hydra.run.dir={tmp_path / 'run'}")
    assert result.returncode == 2
    (line,) = result.stderr.splitlines()
    assert line.startswith("workbench: error: unknown key 'nosie' (did you mean noise?)")
    assert "+nosie" not in line and result.stdout == ""
    assert not (tmp_path / "run").exists()
