"""Parallel sweeps: a joblib multirun, its collection into one table, the trial log's concurrent writers."""

from __future__ import annotations

import json
import subprocess
import sys
import textwrap
from pathlib import Path

import pandas as pd
import pytest
from hydra import compose, initialize_config_dir

from workbench.cli import CONFIG_DIR
from workbench.collect import collect_table
from workbench.collect import main as collect_main
from workbench.errors import DataReadError
from workbench.rig.trial_log import TrialLog

PROJECT_ROOT = Path(__file__).resolve().parents[1]  # the source tree the tests run in

SMALL = [
    "experiment=focus_compare",
    "focus=e_phf2",
    "dataset.camera.width_px=160",
    "dataset.camera.height_px=120",
    "dataset.scene.n_beads=4",
    "experiment.print_table=false",
]


def _hydra_cfg(launcher: str):
    with initialize_config_dir(config_dir=CONFIG_DIR, version_base="1.3"):
        return compose("config", overrides=[f"hydra/launcher={launcher}"], return_hydra_config=True)


def test_launcher_configs_compose_against_the_plugins_schemas():
    joblib = _hydra_cfg("joblib").hydra.launcher
    assert joblib._target_.endswith("JoblibLauncher") and joblib.n_jobs == -1 and joblib.prefer == "processes"
    slurm = _hydra_cfg("slurm").hydra.launcher
    assert slurm._target_.endswith("submitit_launcher.SlurmLauncher")
    assert (slurm.cpus_per_task, slurm.mem_gb, slurm.timeout_min, slurm.array_parallelism) == (1, 4, 60, 64)
    assert slurm.submitit_folder.endswith("/.submitit/%j")  # the plugin's own fields, validated by its schema


def _sweep(cli, sweep: Path, *overrides: str):
    """``workbench -m`` of the small focus_compare with ``overrides`` into ``sweep``, in this process."""
    return cli("-m", *SMALL, *overrides, f"hydra.sweep.dir={sweep}", cwd=PROJECT_ROOT)


def _multirun(cli, sweep: Path, *overrides: str):
    """:func:`_sweep`, which must succeed."""
    result = _sweep(cli, sweep, *overrides)
    assert result.returncode == 0, result.stderr[-2000:]
    return result


@pytest.fixture(scope="module")
def joblib_sweep(cli, tmp_path_factory):
    """Four focus_compare jobs (2 noise variances x 2 seeds) on two joblib worker processes."""
    sweep = tmp_path_factory.mktemp("sweep")
    result = _multirun(
        cli,
        sweep,
        "hydra/launcher=joblib",
        "hydra.launcher.n_jobs=2",
        "noise.variance=0.0004,0.0008",
        "seed=0,1",
    )
    assert "Joblib.Parallel(n_jobs=2" in result.stdout + result.stderr
    return sweep


def test_joblib_jobs_each_write_only_their_own_directory(joblib_sweep):
    jobs = sorted(p for p in joblib_sweep.iterdir() if p.is_dir())
    assert [p.name for p in jobs] == ["0", "1", "2", "3"]
    seen = set()
    for job in jobs:
        info = json.loads((job / "run.json").read_text())
        overrides = {o.split("=")[0]: o.split("=")[1] for o in info["overrides"]}
        seen.add((overrides["noise.variance"], overrides["seed"]))
        # every file is one this job listed as its own output (plus Hydra's own log and .hydra folder)
        files = {p.name for p in job.iterdir()} - {".hydra", "workbench.log"}
        assert files == set(info["outputs"]), job
        assert not list(job.glob("*.partial")) and not (job / ".staging").exists()
        cfg = (job / "config.yaml").read_text()
        assert f"seed: {overrides['seed']}" in cfg and f"variance: {overrides['noise.variance']}" in cfg
    assert seen == {("0.0004", "0"), ("0.0004", "1"), ("0.0008", "0"), ("0.0008", "1")}


@pytest.mark.parametrize("launcher", ["basic", "joblib"])
def test_a_failing_job_leaves_the_other_jobs_of_its_sweep_whole(cli, tmp_path, launcher):
    # Job 0 fails at once; job 1 runs to its end (joblib: at the same time, in the other worker).
    sweep = tmp_path / "sweep"
    workers = ["hydra.launcher.n_jobs=2"] if launcher == "joblib" else []
    result = _sweep(cli, sweep, "noise.variance=-0.001,0.0008", f"hydra/launcher={launcher}", *workers)
    assert result.returncode == 2, result.stderr[-2000:]
    which, error = result.stderr.strip().splitlines()[-2:]  # Hydra's line naming the job, then ours
    assert which.startswith("Error executing job with overrides: [") and "'noise.variance=-0.001']" in which
    assert error == "workbench: error: noise variance -0.001 must be a finite number >= 0"
    assert sorted(p.name for p in sweep.iterdir() if p.is_dir()) == ["1"]  # the failed job left nothing
    info = json.loads((sweep / "1" / "run.json").read_text())
    assert "noise.variance=0.0008" in info["overrides"] and "focus_summary.csv" in info["outputs"]
    assert not (sweep / "1" / ".staging").exists()


def test_a_sweep_whose_every_job_fails_leaves_no_directory(cli, tmp_path):
    sweep = tmp_path / "sweep"
    result = _sweep(
        cli, sweep, "noise.variance=-0.001,-0.002", "hydra/launcher=joblib", "hydra.launcher.n_jobs=2"
    )
    assert result.returncode == 2, result.stderr[-2000:]
    assert result.stderr.strip().splitlines()[-1].startswith("workbench: error: noise variance -0.00")
    assert not sweep.exists()


def test_the_sweep_collects_into_one_table(joblib_sweep, tmp_path):
    table = collect_table(joblib_sweep, "focus_summary.csv")
    assert list(table.columns[:3]) == ["run", "noise.variance", "seed"]
    assert len(table) == 4 and sorted(table["run"]) == ["0", "1", "2", "3"]
    assert set(table["measure"]) == {"e_phf2"} and table["peak_frame"].notna().all()
    # the rows are each job's own summary, unchanged
    own = pd.read_csv(joblib_sweep / "3" / "focus_summary.csv")
    row = table[table["run"] == "3"].drop(columns=["run", "noise.variance", "seed"]).reset_index(drop=True)
    pd.testing.assert_frame_equal(row, own)
    assert (
        collect_main([str(joblib_sweep), "--table", "focus_summary.csv", "--out", str(tmp_path / "c")]) == 0
    )
    assert len(pd.read_csv(tmp_path / "c" / "focus_summary.csv")) == 4


def test_collecting_nothing_is_a_clear_error(tmp_path):
    with pytest.raises(DataReadError, match="does not exist"):
        collect_table(tmp_path / "missing", "focus_summary.csv")
    with pytest.raises(DataReadError, match="no run under"):
        collect_table(tmp_path, "focus_summary.csv")


WRITER = textwrap.dedent(
    """
    import sys, time
    from workbench.rig.trial_log import TrialLog
    path, worker, n, start_at = sys.argv[1], int(sys.argv[2]), int(sys.argv[3]), float(sys.argv[4])
    while time.time() < start_at:  # every writer starts at the same moment
        time.sleep(0.005)
    with TrialLog(path) as log:
        cond = {"speed_mm_s": 0.6, "concentration_per_mm2": 13.0, "adhesion": 0.2, "jitter_px": 0.3}
        for k in range(1, n + 1):
            tid = log.start(f"run{worker}", cond, seed=worker, trial=k, backend="sim")
            log.events_many(tid, [(0.1 * j, "track", "frame", {"k": j}) for j in range(5)])
            log.finish(tid, status="success", reason="", message="", phases={"grip": (0.0, 1.0)},
                       sim_time_s=1.0, wall_s=0.1, time_to_grip_s=1.0, depth_um=288.6, safe=True)
    print("done", worker)
    """
)


def test_the_trial_log_takes_concurrent_writers(tmp_path):
    import time

    path = tmp_path / "shared.sqlite"
    n_workers, n_trials = 4, 25
    start_at = time.time() + 3.0
    procs = [
        subprocess.Popen(
            [sys.executable, "-c", WRITER, str(path), str(w), str(n_trials), str(start_at)],
            cwd=PROJECT_ROOT,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
        )
        for w in range(n_workers)
    ]
    outputs = [p.communicate(timeout=300) for p in procs]
    assert [p.returncode for p in procs] == [0] * n_workers, [err[-500:] for _, err in outputs]
    with TrialLog(path) as log:
        trials = log.trials()
        assert len(trials) == n_workers * n_trials and trials["id"].is_unique
        assert (trials["status"] == "success").all()
        per_run = trials.groupby("run_id")["trial"].apply(sorted)
        assert all(v == list(range(1, n_trials + 1)) for v in per_run)
        assert all(len(log.events(int(t))) == 5 for t in trials["id"])
    assert Path(path).stat().st_size > 0


@pytest.mark.slow
def test_the_submitit_path_of_the_slurm_launcher_runs_jobs_locally(cli, tmp_path):
    # submitit_local goes through the same submitit plugin as hydra/launcher=slurm, minus sbatch
    sweep = tmp_path / "sweep"
    _multirun(cli, sweep, "hydra/launcher=submitit_local", "hydra.launcher.timeout_min=10", "seed=0,1")
    table = collect_table(sweep, "focus_summary.csv")
    assert sorted(table["seed"]) == ["0", "1"] and table["peak_frame"].notna().all()
    assert (sweep / ".submitit").is_dir()
