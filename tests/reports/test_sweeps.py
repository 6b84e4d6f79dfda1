"""A multirun is one report section: its jobs' tables joined, the headline against each swept parameter."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from test_report import SMALL  # the report tests' small stack (this folder is on sys.path)

from workbench.collect import collect_all, runs_table, swept_parameters, unfinished_runs
from workbench.collect import main as collect_main
from workbench.reports.build import build_report
from workbench.reports.sweeps import as_axis, axes_of, metric_against_figure, success_against_figure

ROOT = Path(__file__).resolve().parents[2]
#: The sweep of the command line, on the small stack of the report tests (a second a job).
SWEEP = ["noise=snr", "noise.snr_db=10,30", "seed=0,1"]


@pytest.fixture(scope="module")
def results(cli, tmp_path_factory) -> Path:
    """A results folder holding one 2 x 2 multirun made by the command line, and a job that was killed."""
    root = tmp_path_factory.mktemp("results")
    done = cli("-m", *SWEEP, *SMALL, f"paths.results={root}", "progress=false", cwd=ROOT)
    assert done.returncode == 0, done.stderr[-2000:]
    (sweep,) = (root / "multirun" / "focus_compare").iterdir()
    (sweep / "4" / ".staging").mkdir(parents=True)  # what kill -9 leaves of a job: its staging folder
    return root


def _sweep_dir(results: Path) -> Path:
    (sweep,) = (results / "multirun" / "focus_compare").iterdir()
    return sweep


def _jobs(results: Path) -> pd.DataFrame:
    """Every job's own focus_summary.csv with its noise level and seed (from its run.json)."""
    tables = []
    for d in sorted(p for p in _sweep_dir(results).iterdir() if (p / "run.json").is_file()):
        info = json.loads((d / "run.json").read_text())
        given = dict(o.split("=", 1) for o in info["overrides"])
        table = pd.read_csv(d / "focus_summary.csv")
        tables.append(table.assign(snr=float(given["noise.snr_db"]), seed=int(given["seed"])))
    return pd.concat(tables, ignore_index=True)


def test_the_sweep_is_one_section_with_its_jobs_joined(results, tmp_path):
    out = tmp_path / "out"
    sections, skipped = build_report(results, out)
    assert len(sections) == 1
    (section,) = sections
    assert section.run.experiment == "focus_compare"
    assert section.command.startswith("workbench -m noise=snr noise.snr_db=10,30 seed=0,1 ")
    assert section.run.info["seed"] == "0, 1"

    # the joined table: 4 jobs x measures, with the swept overrides as columns, each job's own values
    (table,) = [t for t in section.tables if t.name == "focus_summary"]
    jobs = _jobs(results)
    n_measures = jobs["measure"].nunique()
    assert n_measures == 11 and len(table.frame) == 4 * n_measures
    assert list(table.frame.columns[:3]) == ["run", "noise.snr_db", "seed"]
    written = pd.read_csv(out / section.anchor / "focus_summary.csv")
    assert sorted(set(zip(written["noise.snr_db"], written["seed"], strict=True))) == [
        (10, 0), (10, 1), (30, 0), (30, 1)
    ]  # fmt: skip
    merged = written.merge(
        jobs, left_on=["noise.snr_db", "seed", "measure"], right_on=["snr", "seed", "measure"]
    )
    assert len(merged) == len(written)
    np.testing.assert_array_equal(merged["error_steps_x"], merged["error_steps_y"])

    # one figure per headline metric against noise.snr_db (seed is the replicate, not an axis)
    names = [Path(f.file).name for f in section.figures]
    assert names == ["sweep_1_error_steps.png", "sweep_1_width50_steps.png"]
    assert all("against noise.snr_db" in f.caption for f in section.figures)
    for f in section.figures:
        assert (out / f.file).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    page = (out / "index.html").read_text()
    assert page.count('<section class="run"') == 1
    assert (out / section.anchor / "multirun.yaml").is_file()  # the sweep's config, linked

    # the killed job is listed as skipped, with the reason
    (killed,) = [s for s in skipped if s.path.name == "4"]
    assert killed.kind == "incomplete" and ".staging" in killed.reason and "run.json" in killed.reason


def test_collect_without_table_joins_every_table_of_any_experiment(results, tmp_path, capsys):
    sweep = _sweep_dir(results)
    assert collect_main([str(sweep), "--out", str(tmp_path / "c")]) == 0
    printed = capsys.readouterr().out
    assert "4 runs of focus_compare; swept: noise.snr_db, seed" in printed
    assert "left out 4" in printed
    runs = pd.read_csv(tmp_path / "c" / "runs.csv")
    assert len(runs) == 4 and list(runs.columns[:3]) == ["run", "experiment", "noise.snr_db"]
    assert sorted(runs["seed"]) == [0, 0, 1, 1] and (runs["wall_s"] > 0).all()
    curves = pd.read_csv(tmp_path / "c" / "focus_curves.csv")
    assert set(curves["noise.snr_db"]) == {10, 30}
    assert len(curves) == sum(len(pd.read_csv(sweep / r / "focus_curves.csv")) for r in map(str, range(4)))
    info = json.loads((tmp_path / "c" / "sweep.json").read_text())
    assert info["commands"][0].startswith("workbench -m noise=snr noise.snr_db=10,30 seed=0,1")
    assert info["swept"] == ["noise.snr_db", "seed"] and info["runs"] == 4
    assert [u["run"] for u in info["unfinished"]] == ["4"]
    assert not (tmp_path / "c" / ".staging").exists()


def test_collecting_twice_gives_the_same_bytes(results, tmp_path):
    sweep = _sweep_dir(results)
    first = collect_all(sweep, tmp_path / "a")
    collect_all(sweep, tmp_path / "b")
    for name in first.tables:
        assert (tmp_path / "a" / name).read_bytes() == (tmp_path / "b" / name).read_bytes(), name


def test_collecting_a_folder_without_finished_runs_is_a_clear_error(tmp_path, capsys):
    (tmp_path / "0" / ".staging").mkdir(parents=True)
    assert collect_main([str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "no finished run" in err
    assert unfinished_runs(tmp_path)[0][0] == tmp_path / "0"
    with pytest.raises(Exception, match="does not exist"):
        runs_table(tmp_path / "missing")


def test_swept_parameters_are_the_overrides_that_differ():
    infos = [
        {"overrides": ["noise=snr", "noise.snr_db=10", "seed=0"]},
        {"overrides": ["noise=snr", "noise.snr_db=30", "seed=0"]},
        {"overrides": ["noise=snr", "noise.snr_db=30", "seed=0", "+extra=1"]},
    ]
    assert swept_parameters(infos) == ["noise.snr_db", "extra"]
    assert axes_of(["noise.snr_db", "seed"]) == ["noise.snr_db"]
    assert axes_of(["seed"]) == ["seed"]
    assert as_axis(pd.Series(["10", "2.5"])).tolist() == [10.0, 2.5]
    assert as_axis(pd.Series(["haar", "db2"])).tolist() == ["haar", "db2"]


def test_the_metric_figure_plots_the_means_over_the_replicates():
    table = pd.DataFrame(
        {"snr": ["10", "10", "30", "30"] * 2, "measure": ["a"] * 4 + ["b"] * 4,
         "error": [1.0, 3.0, 0.0, 0.0, 5.0, 5.0, 2.0, 4.0]}
    )  # fmt: skip
    fig = metric_against_figure(table, "snr", "error", "measure", ylabel="e", title="t")
    bars = fig.axes[0].containers
    assert [b.get_label() for b in bars] == ["a", "b"]
    lines = [b.lines[0] for b in bars]
    np.testing.assert_array_equal(lines[0].get_xdata(), [10.0, 30.0])
    np.testing.assert_array_equal(lines[0].get_ydata(), [2.0, 0.0])
    np.testing.assert_array_equal(lines[1].get_ydata(), [5.0, 3.0])


def test_the_grasp_figure_pools_the_trials_with_wilson_intervals():
    from workbench.rig.trials import wilson_interval

    table = pd.DataFrame(
        {"seed": ["0", "1", "0", "1"], "speed_mm_s": [0.6] * 4, "rig.x": ["1", "1", "2", "2"],
         "successes": [4, 4, 10, 0], "n": [5, 5, 10, 10]}
    )  # fmt: skip
    fig = success_against_figure(table, "rig.x", title="t")
    (bar,) = fig.axes[0].containers
    assert bar.get_label() == "0.6 mm/s"
    np.testing.assert_allclose(bar.lines[0].get_ydata(), [0.8, 0.5])
    bars = bar.lines[2][0].get_segments()
    low, high = wilson_interval(8, 10)
    np.testing.assert_allclose([bars[0][0][1], bars[0][1][1]], [low, high])


def test_a_sweep_of_uncalibrated_recordings_plots_d_in_px_per_frame(cli, tmp_path):
    """No calibration: D is in px^2/frame, its um^2/s column empty, and the sweep plots the px one."""
    root = tmp_path / "results"
    args = ["-m", "experiment=track", "dataset=tiff_sequence",
            f"dataset.path={ROOT / 'tests' / 'data' / 'brightfield'}", "experiment.min_track_frames=4,6",
            f"paths.results={root}", "progress=false"]  # fmt: skip
    done = cli(*args, cwd=tmp_path)
    assert done.returncode == 0, done.stderr[-2000:]
    (section,) = build_report(root, tmp_path / "out")[0]
    names = [Path(f.file).name for f in section.figures]
    assert "sweep_1_diffusion_px2_frame.png" in names
    assert "sweep_1_diffusion_um2_s.png" not in names
