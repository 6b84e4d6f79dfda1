"""``experiment=paper``: everything the paper reports, one step per experiment.

Each step is a separate ``workbench`` run (a child process, exactly as a user
would type it) into ``<run dir>/<step>/``, with the paper run's seed. Steps run
in order and the first failure stops the set with its message. ``steps.csv``
records each step's command, exit status and wall time; ``workbench-report``
then turns the step directories into the report.
"""

from __future__ import annotations

import subprocess
import sys
import time
from typing import Any

import pandas as pd

from workbench.errors import ConfigError, WorkbenchError
from workbench.io.results import RunOutput


class StepFailedError(WorkbenchError):
    """A step of the paper set ended with a non-zero exit status."""


def run(cfg: Any, out: RunOutput) -> dict[str, Any]:
    """Run every configured step into a sub-directory of the run directory."""
    steps = dict(cfg.experiment.steps)
    if not steps:
        raise ConfigError("experiment=paper has no steps; expected a mapping of step name to overrides")
    rows = []
    for k, (name, overrides) in enumerate(steps.items(), start=1):
        step_dir = out.run_dir / name
        args = [*map(str, overrides), f"seed={cfg.seed}"]
        if not cfg.get("progress", True):  # a step's bars follow the paper run's switch
            args.append("progress=false")
        args.append(f"hydra.run.dir={step_dir}")
        print(f"[{k}/{len(steps)}] workbench {' '.join(args[:-1])}", flush=True)
        start = time.perf_counter()
        result = subprocess.run([sys.executable, "-m", "workbench", *args], check=False)
        wall = time.perf_counter() - start
        rows.append(
            {
                "step": name,
                "command": "workbench " + " ".join(args[:-1]),
                "exit_status": result.returncode,
                "wall_s": round(wall, 2),
            }
        )
        if result.returncode != 0:
            raise StepFailedError(f"step {name!r} failed with exit status {result.returncode}")
        print(f"    {name} done in {wall:.1f} s", flush=True)
    out.write_csv("steps.csv", pd.DataFrame(rows))
    return {"steps": [r["step"] for r in rows], "steps_wall_s": sum(r["wall_s"] for r in rows)}
