"""``workbench-report``: rebuild the report from stored results.

Builds into a temporary folder, then brings ``--out`` in line with it: files
whose bytes changed are replaced, files no longer produced are removed, and
unchanged files are left alone, so a rebuild with no new results changes no
bytes.
"""

from __future__ import annotations

import argparse
import filecmp
import json
import shutil
import sys
import tempfile
from pathlib import Path

import pandas as pd

from workbench.errors import WorkbenchError
from workbench.reports.page import render_page
from workbench.reports.runs import Discovery, ReportInputError, Run, Skipped, discover
from workbench.reports.sections import BUILDERS, GROUP_BUILDERS, GroupBuilder, Section, add_table
from workbench.reports.sweeps import sweep_section


def _anchor(run: Run, results: Path) -> str:
    rel = run.path.relative_to(results)
    return "-".join(rel.parts) or "run"


def _sweep_key(run: Run) -> tuple[Path, str] | None:
    """The sweep a run is a job of: its multirun folder (Hydra's ``multirun.yaml`` beside it) and experiment.

    A run of an experiment with a group builder (``focus_noise_sweep``) is grouped with
    the runs beside it even outside a multirun folder.
    """
    parent = run.path.parent
    if (parent / "multirun.yaml").is_file() or run.experiment in GROUP_BUILDERS:
        return parent, run.experiment
    return None


def _group_builder(experiment: str, runs: list[Run]) -> GroupBuilder | None:
    """The builder of a sweep's one section; None for a sweep of one job, which gets the run's own."""
    if experiment in GROUP_BUILDERS:
        return GROUP_BUILDERS[experiment]
    return sweep_section if len(runs) > 1 else None


def build_sections(found: Discovery, results: Path, staging: Path) -> tuple[list[Section], list[Skipped]]:
    """A section for every reportable run, one for every sweep; the others join the skipped list."""
    sections, skipped = [], list(found.skipped)
    sweeps: dict[tuple[Path, str], list[Run]] = {}
    for run in found.runs:
        key = _sweep_key(run)
        if key is not None:
            sweeps.setdefault(key, []).append(run)
    singles = [r for r in found.runs if _sweep_key(r) is None]
    for (parent, experiment), runs in sorted(sweeps.items()):
        make_group = _group_builder(experiment, runs)
        if make_group is None:
            singles.extend(runs)
            continue
        anchor = "-".join(parent.relative_to(results).parts) or "sweep"
        if sum(1 for p, _ in sweeps if p == parent) > 1:  # two experiments in one folder
            anchor += f"-{experiment}"
        try:
            sections.append(make_group(runs, staging / anchor, anchor))
        except (ReportInputError, ValueError, KeyError, WorkbenchError) as exc:
            shutil.rmtree(staging / anchor, ignore_errors=True)
            skipped.append(Skipped(parent, str(exc), "bad_input"))
    for run in sorted(singles, key=lambda r: r.path):
        make = BUILDERS.get(run.experiment)
        if make is None:
            skipped.append(
                Skipped(run.path, f"no report section for experiment {run.experiment!r}", "no_section")
            )
            continue
        anchor = _anchor(run, results)
        try:
            sections.append(make(run, staging / anchor, anchor))
        except (ReportInputError, ValueError, KeyError, WorkbenchError) as exc:
            shutil.rmtree(staging / anchor, ignore_errors=True)
            skipped.append(Skipped(run.path, str(exc), "bad_input"))
    for section in sections:
        _copy_config(section, staging)
    sections.sort(key=lambda sec: (ORDER.get(sec.run.experiment, len(ORDER)), sec.anchor))
    return sections, skipped


#: The order of the page: the paper's own order of sections, then anything else.
_PAGE_ORDER = [
    "paper",
    "focus_compare",
    "focus_noise_sweep",
    "focus_search",
    "depth_estimation",
    "tracking_compare",
    "grasp_trials",
]
ORDER = {name: k for k, name in enumerate(_PAGE_ORDER)}


def _copy_config(section: Section, staging: Path) -> None:
    """Put the run's resolved config (a sweep's ``multirun.yaml``) beside its figures, for the page's link."""
    source = section.run.path / "config.yaml"
    if not source.is_file():
        source = section.run.path / "multirun.yaml"
    if source.is_file():
        target = staging / section.anchor / source.name
        target.parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(source, target)
        section.config_file = f"{section.anchor}/{source.name}"


BENCH_COLUMNS = [
    "name",
    "median_s",
    "reference",
    "reference_median_s",
    "ratio",
    "peak_rss_mb",
    "target",
    "met",
]


def _bench_entries(path: Path) -> pd.DataFrame:
    """The entries of a ``bench.json`` (``make bench``) as a table of its fixed columns."""
    try:
        entries = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, json.JSONDecodeError) as exc:
        raise ReportInputError(f"{path}: not a readable bench.json ({exc})") from exc
    if not isinstance(entries, list) or not all(isinstance(e, dict) and "name" in e for e in entries):
        raise ReportInputError(f"{path}: expected a list of entries with a name")
    return pd.DataFrame(entries).reindex(columns=BENCH_COLUMNS)


def benchmark_section(results: Path, staging: Path) -> Section | None:
    """The benchmark tables under ``results/bench`` (from ``make bench``), if any.

    ``bench.json`` becomes the first table (ours against each reference, the ratio and
    the target) and is copied, with ``bench_machine.json``, to the report's top level,
    so ``reports/out/bench.json`` is the one of the stored results.
    """
    bench = results / "bench"
    files = sorted(bench.glob("*.csv")) if bench.is_dir() else []
    entries = bench / "bench.json"
    if not files and not entries.is_file():
        return None
    title = "Benchmarks (make bench)"
    machine = bench / "bench_machine.json"
    m = json.loads(machine.read_text(encoding="utf-8")) if machine.is_file() else {}
    if m:
        title += f" on {m.get('cpu', '?')}, {m.get('cores', '?')} cores, {m.get('date', '')}"
    # the benchmarks draw their inputs from seeds fixed in their code
    info = {"overrides": [], "commit": m.get("commit", "not recorded"), "seed": "fixed in each benchmark"}
    section = Section("bench", title, Run(bench, info))
    section.command = str(m.get("command", "make bench"))
    if entries.is_file():
        caption = "bench.json: ours against the reference (ratio = reference time / ours)"
        add_table(section, staging / "bench", "bench", "bench", caption, _bench_entries(entries))
        for name in ("bench.json", "bench_machine.json"):
            if (bench / name).is_file():
                shutil.copyfile(bench / name, staging / name)
    for f in files:
        add_table(section, staging / "bench", "bench", f.stem, f"Benchmark {f.stem}", pd.read_csv(f))
    return section


def _sync(staging: Path, out: Path) -> None:
    out.mkdir(parents=True, exist_ok=True)
    produced = {p.relative_to(staging) for p in staging.rglob("*") if p.is_file()}
    existing = {p.relative_to(out) for p in out.rglob("*") if p.is_file()}
    for rel in sorted(produced):
        target = out / rel
        if target.is_file() and filecmp.cmp(staging / rel, target, shallow=False):
            continue
        target.parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(staging / rel, target)
    for rel in sorted(existing - produced):
        (out / rel).unlink()
    for folder in sorted((p for p in out.rglob("*") if p.is_dir()), reverse=True):
        if not any(folder.iterdir()):
            folder.rmdir()


def build_report(results: Path, out: Path) -> tuple[list[Section], list[Skipped]]:
    """Rebuild ``out`` from ``results``; return the sections shown and the runs skipped."""
    found = discover(results)
    with tempfile.TemporaryDirectory(prefix="workbench-report-") as tmp:
        staging = Path(tmp)
        sections, skipped = build_sections(found, results, staging)
        try:
            bench = benchmark_section(results, staging)
        except ReportInputError as exc:
            bench = None
            skipped.append(Skipped(results / "bench", str(exc), "bench"))
        if bench is not None:
            sections.append(bench)
        (staging / "index.html").write_text(render_page(sections, skipped, str(results)), encoding="utf-8")
        _sync(staging, out)
    return sections, skipped


def main(argv: list[str] | None = None) -> int:
    """Command-line entry point."""
    parser = argparse.ArgumentParser(prog="workbench-report", description=__doc__.splitlines()[0])
    parser.add_argument(
        "--results", type=Path, default=Path("results"), help="stored results (default results/)"
    )
    parser.add_argument(
        "--out", type=Path, default=Path("reports/out"), help="report folder (default reports/out/)"
    )
    args = parser.parse_args(argv)
    if not args.results.is_dir():
        print(f"workbench-report: error: results folder {args.results} does not exist", file=sys.stderr)
        return 2
    sections, skipped = build_report(args.results, args.out)
    print(f"report: {len(sections)} section(s), {len(skipped)} skipped -> {args.out / 'index.html'}")
    for s in skipped:
        print(f"  skipped {s.path}: {s.reason}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
