"""``make bench``: every benchmark in this folder, one table, and ``bench.json``.

Usage: ``python benchmarks/run.py [--quick] [--only NAME ...] [--out DIR] [--no-progress]``.
Each module ``bench_<name>.py`` here exposes ``run(quick) -> list[Entry]``
(:mod:`harness`). The entries, each tagged with its module as ``group``, go to
``DIR/bench.json`` (default ``results/bench``, where the report reads them) and are
copied to ``reports/out/bench.json``; with ``--only``, the other groups' entries
already in ``DIR/bench.json`` are kept, so one group can be re-measured alone; the
machine they were measured on, the commit and the command go to ``DIR/bench_machine.json``. ``--quick``
shortens every benchmark (fewer repeats, smaller sweeps) to check that they run;
its figures are not the ones to quote. On a terminal a bar (stderr) shows the groups done
and the one running; it draws only between groups, so nothing runs beside a measurement;
``--no-progress`` turns it off.
"""

from __future__ import annotations

import argparse
import importlib
import json
import shutil
import sys
import time
from pathlib import Path

from workbench.progress import progress_bar

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
MODULES = ("focus", "tracking", "linking", "stream", "rig", "sweep")


def machine(argv: list[str]) -> dict[str, object]:
    """Return the machine (CPU, cores, memory, library versions), commit and command of the figures."""
    import cv2
    import numpy as np
    import pywt

    from workbench.runinfo import git_commit
    from workbench.runinfo import machine as host

    return {
        **host(),
        "numpy": np.__version__,
        "opencv": cv2.__version__,
        "pywavelets": pywt.__version__,
        "date": time.strftime("%Y-%m-%d"),
        "commit": git_commit(),
        "command": " ".join(["python benchmarks/run.py", *argv]),
    }


def _fmt(value: object, digits: int = 4) -> str:
    if value is None:
        return "-"
    if isinstance(value, float):
        return f"{value:.{digits}g}"
    return str(value)


#: Extra fields worth a glance in the printed table (all of them are in bench.json).
DETAIL_KEYS = ("fps", "alpha_ours", "alpha_reference", "sim_to_wall", "ms_per_frame", "jobs")


def _detail(row: dict) -> str:
    return " ".join(f"{k}={_fmt(row[k], 3)}" for k in DETAIL_KEYS if row.get(k) is not None)


def print_table(rows: list[dict]) -> None:
    """Name, our median, the reference's, the ratio, peak memory, the target and details, one line each."""
    header = ("name", "median_ms", "reference", "ref_ms", "ratio", "peak_MB", "target", "met", "detail")
    lines = [header]
    for r in rows:
        lines.append(
            (
                r["name"],
                _fmt(r["median_s"] * 1e3),
                r["reference"] or "-",
                _fmt(r["reference_median_s"] * 1e3 if r["reference_median_s"] is not None else None),
                _fmt(r["ratio"], 3),
                _fmt(r["peak_rss_mb"], 4),
                r["target"] or "-",
                {True: "yes", False: "NO", None: "-"}[r["met"]],
                _detail(r),
            )
        )
    widths = [max(len(line[i]) for line in lines) for i in range(len(header))]
    for line in lines:
        print("  ".join(cell.ljust(w) for cell, w in zip(line, widths, strict=True)))


def main(argv: list[str] | None = None) -> int:
    """Run the benchmarks ``argv`` names (all by default) into ``bench.json``; return the exit status."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="short runs, to check the benchmarks work")
    parser.add_argument("--only", nargs="+", choices=MODULES, help="run only these benchmark modules")
    parser.add_argument("--out", type=Path, default=ROOT / "results" / "bench", help="folder for bench.json")
    parser.add_argument(
        "--report-copy",
        default=str(ROOT / "reports" / "out" / "bench.json"),
        help="where the copy for the report goes ('' for none)",
    )
    parser.add_argument("--no-progress", action="store_true", help="no progress bar on the terminal")
    args = parser.parse_args(argv)
    sys.path.insert(0, str(HERE))
    rows: list[dict] = []
    groups = args.only or MODULES
    with progress_bar(len(groups), "bench", not args.no_progress, auto_refresh=False) as bar:
        for name in groups:
            bar.step(f"bench_{name}")
            module = importlib.import_module(f"bench_{name}")
            start = time.perf_counter()
            entries = module.run(quick=args.quick)
            print(f"bench_{name}: {len(entries)} entries in {time.perf_counter() - start:.0f} s", flush=True)
            rows.extend({"group": name, **e.as_dict()} for e in entries)
    args.out.mkdir(parents=True, exist_ok=True)
    target = args.out / "bench.json"
    if args.only and target.is_file():
        kept = [r for r in json.loads(target.read_text()) if r.get("group") not in args.only]
        rows = sorted(
            kept + rows, key=lambda r: MODULES.index(r["group"]) if r.get("group") in MODULES else 99
        )
    tmp = target.with_suffix(".json.tmp")
    tmp.write_text(json.dumps(rows, indent=1) + "\n")
    tmp.replace(target)
    given = sys.argv[1:] if argv is None else argv
    (args.out / "bench_machine.json").write_text(json.dumps(machine(given), indent=1) + "\n")
    if args.report_copy:
        copy = Path(args.report_copy)
        copy.parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(target, copy)
    print_table(rows)
    print(f"written {target}" + (f" and {args.report_copy}" if args.report_copy else ""))
    missed = [r["name"] for r in rows if r["met"] is False]
    if missed:
        print(f"targets missed: {', '.join(missed)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
