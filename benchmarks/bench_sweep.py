"""Benchmark a Hydra sweep: a focus noise sweep of 200 jobs, one after another against joblib on 2 workers.

``run(quick)`` runs the same multirun twice through the ``workbench`` command, with
Hydra's basic launcher (serial) and with ``hydra/launcher=joblib
hydra.launcher.n_jobs=2``, each into its own temporary sweep directory, and times
the whole command (start-up, every job, the launcher's overhead). It then joins both
sweeps with :func:`workbench.collect.collect_table` and checks that they computed
the same values (every column but the timings), so the speed-up is at equal results.
The entry's ``ratio`` is serial wall time over parallel; target 1.7 on 2 cores.

The sweep: ``experiment=focus_noise_sweep`` with its own measure set (all 41) on the
"both" scene cropped to 120 x 160 px, ``noise=snr`` at 10, 15, 20, 26 and 30 dB, seeds
0-39 (5 x 40 = 200 jobs, about 1.5 s each; ``--quick``: 2 x 5 = 10).

What bounds the ratio: Hydra's sweeper composes every job's config in the launching
process before the launcher starts any job (about 0.11 s a job, serial in both runs),
and the two joblib workers import the workbench before their first job (about 4 s).
With jobs of the paper's eleven measures only (about 0.6 s each) the measured ratio
was 1.59 on 2 cores; the more work per job, the closer it comes to 2.
"""

from __future__ import annotations

import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import pandas as pd

sys.path.insert(0, str(Path(__file__).resolve().parent))
from harness import Entry, Timing, entry

ROOT = Path(__file__).resolve().parents[1]
SWEEP = [
    "experiment=focus_noise_sweep",
    "experiment.crop_px=[120,160]",
    "experiment.scenes=[both]",
    "noise=snr",
]


def _sweep_args(quick: bool) -> list[str]:
    if quick:
        return [*SWEEP, "noise.snr_db=20,26", "seed=range(5)"]
    return [*SWEEP, "noise.snr_db=10,15,20,26,30", "seed=range(40)"]


def _run_sweep(args: list[str], sweep_dir: Path, launcher: list[str]) -> float:
    """Wall seconds of one ``workbench -m`` command; raises if it fails."""
    cmd = [sys.executable, "-m", "workbench", "-m", *launcher, *args, f"hydra.sweep.dir={sweep_dir}"]
    start = time.perf_counter()
    result = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, check=False)
    wall = time.perf_counter() - start
    if result.returncode != 0:
        raise RuntimeError(f"sweep failed ({' '.join(launcher) or 'basic'}): {result.stderr[-1500:]}")
    return wall


def _values(sweep_dir: Path) -> pd.DataFrame:
    from workbench.collect import collect_table

    table = collect_table(sweep_dir, "focus_summary.csv")
    return (
        table.drop(columns=["ms_per_frame"]).sort_values(["run", "stack", "measure"]).reset_index(drop=True)
    )


def run(quick: bool = False) -> list[Entry]:
    """The serial-against-joblib entry of ``bench.json`` (see the module docstring)."""
    args = _sweep_args(quick)
    with tempfile.TemporaryDirectory(prefix="bench-sweep-") as tmp:
        serial_dir, parallel_dir = Path(tmp) / "serial", Path(tmp) / "joblib"
        serial_s = _run_sweep(args, serial_dir, [])
        parallel_s = _run_sweep(args, parallel_dir, ["hydra/launcher=joblib", "hydra.launcher.n_jobs=2"])
        serial, parallel = _values(serial_dir), _values(parallel_dir)
        pd.testing.assert_frame_equal(serial, parallel, check_exact=True)
        n_jobs = int(serial["run"].nunique())
    # the largest resident set of any process these commands started (the launcher or a worker)
    peak_mb = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024.0
    return [
        entry(
            f"focus noise sweep {n_jobs} jobs, joblib 2 workers",
            Timing(parallel_s, peak_mb),
            "same sweep, serial (basic launcher)",
            Timing(serial_s, peak_mb),
            target_ratio=1.7,
            note="wall time of the whole workbench -m command; peak_rss_mb: largest single process",
            jobs=n_jobs,
            s_per_job_serial=round(serial_s / n_jobs, 3),
        )
    ]


if __name__ == "__main__":
    for e in run(quick="--quick" in sys.argv):
        print(e.as_dict())
