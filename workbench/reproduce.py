"""``make reproduce``: the paper's set on synthetic data, then the report.

Runs ``workbench experiment=paper`` into ``results/reproduce/`` (one
sub-directory per step: focus comparison, and the other experiments of the
paper as ``configs/experiment/paper.yaml`` lists them), then the per-frame focus
benchmark, then ``workbench-report --results results/reproduce --out reports/out``,
and prints the total time. The last ``make bench``'s ``results/bench/bench.json``, if
there is one, is copied beside the focus benchmark so the page shows it too (and
``reports/out/bench.json`` stays).
"""

from __future__ import annotations

import shutil
import subprocess
import sys
import time
from pathlib import Path

RESULTS = Path("results/reproduce")
REPORT = Path("reports/out")
BENCH = Path(__file__).resolve().parents[1] / "benchmarks" / "bench_focus.py"
BENCH_RESULTS = Path("results/bench")


def _copy_bench_results(target: Path) -> None:
    """Copy ``make bench``'s stored entries (bench.json, bench_machine.json) into ``target``, if any."""
    for name in ("bench.json", "bench_machine.json"):
        if (BENCH_RESULTS / name).is_file():
            target.mkdir(parents=True, exist_ok=True)
            shutil.copyfile(BENCH_RESULTS / name, target / name)


def main() -> int:
    """Run the paper set and build the report; stop at the first failure with its exit status."""
    start = time.perf_counter()
    commands = [
        [sys.executable, "-m", "workbench", "experiment=paper", f"hydra.run.dir={RESULTS}"],
        [sys.executable, str(BENCH), "--out", str(RESULTS / "bench")],
        [sys.executable, "-m", "workbench.reports.build", "--results", str(RESULTS), "--out", str(REPORT)],
    ]
    for k, command in enumerate(commands):
        if k == 2:
            _copy_bench_results(RESULTS / "bench")
        result = subprocess.run(command, check=False)
        if result.returncode != 0:
            print(
                f"make reproduce: {' '.join(command[2:])} failed (exit {result.returncode})", file=sys.stderr
            )
            return result.returncode
    print(f"make reproduce: done in {time.perf_counter() - start:.0f} s; open {REPORT / 'index.html'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
