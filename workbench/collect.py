"""Join the runs of a multirun into one table; for ``focus_noise_sweep``, its figures and a ranking.

    python -m workbench.collect results/multirun/focus_noise_sweep [--out DIR] [--rank-snr 26]
    python -m workbench.collect results/multirun/focus_compare/DATE --table focus_summary.csv

With ``--table NAME`` (any experiment): every run under DIR that has ``run.json`` and
the table NAME contributes its rows, prefixed by ``run`` (the run's path relative to
DIR) and one column per swept override (``seed``, ``noise.snr_db``, ...: those whose
value differs between runs), into ``DIR/collected/NAME`` (:func:`collect_table`).

Finds every run directory under DIR (recursively) whose ``run.json`` names the
experiment ``focus_noise_sweep`` and concatenates their ``focus_summary.csv`` (adding the
run's relative path as ``run``). Writes into ``--out`` (default ``DIR/collected``):

* ``sweep_summary.csv``: every row of every run;
* ``sweep_by_snr.csv``: per measure and target SNR, the mean of each criterion over
  scenes and seeds (widths over the curves that fall to half; ``width_nan_fraction``
  says how many did not) and the number of curves;
* ``ranking_<S>db.csv`` and ``ranking_<S>db.md``: at target SNR S, the measures ranked by
  Sun et al. 2004's combined score of those means (:func:`workbench.focus.combined_score`
  over all measures; ``--criteria`` picks other columns, e.g. ``false_maxima_prominent``
  instead of ``false_maxima``); ``ranking_by_scene_<S>db.csv``: the same per scene;
* ``accuracy_vs_snr.png`` and ``width_vs_snr.png``.

Re-running on the same runs gives the same bytes (timing columns are not in the ranking).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

import numpy as np
import pandas as pd

from workbench.errors import DataReadError, WorkbenchError
from workbench.focus import combined_score, get_measure
from workbench.focus.criteria import LARGER_IS_BETTER, SUN_CRITERIA
from workbench.focus.figures import criterion_vs_snr_figure
from workbench.io.results import RunOutput

EXPERIMENT = "focus_noise_sweep"
CRITERIA = [
    "error_steps",
    "error_um",
    "subpeak_error_steps",
    "subpeak_gauss_error_steps",
    "width50_steps",
    "range_steps",
    "false_maxima",
    "false_maxima_prominent",
    "noise_level",
    "spearman",
    "peak_to_floor",
]


def find_runs(root: Path) -> list[Path]:
    """Run directories of ``focus_noise_sweep`` under ``root``, in path order."""
    runs = []
    for info in sorted(root.rglob("run.json")):
        try:
            experiment = json.loads(info.read_text(encoding="utf-8")).get("experiment")
        except (OSError, json.JSONDecodeError):
            continue
        if experiment == EXPERIMENT and (info.parent / "focus_summary.csv").exists():
            runs.append(info.parent)
    return runs


def _override_columns(overrides: list[str]) -> dict[str, str]:
    """``["noise.snr_db=26", "seed=1"]`` -> ``{"noise.snr_db": "26", "seed": "1"}`` (values as given)."""
    columns = {}
    for item in overrides:
        key, sep, value = item.partition("=")
        if sep:
            columns[key.lstrip("+~")] = value
    return columns


def collect_table(root: Path, table: str, *, experiment: str | None = None) -> pd.DataFrame:
    """The rows of ``table`` from every run under ``root``, with the run and its overrides as columns.

    Parameters
    ----------
    root : Path
        A multirun directory (searched recursively for ``run.json``).
    table : str
        File name of a CSV table every run writes, e.g. ``focus_summary.csv``.
    experiment : str, optional
        Only runs of this experiment.

    Returns
    -------
    pandas.DataFrame
        ``run``, then one column per override whose value differs between the runs (the
        swept parameters; a run without it has ""), then the table's columns.

    Raises
    ------
    DataReadError
        ``root`` missing, or no run under it with that table.
    """
    root = Path(root)
    if not root.is_dir():
        raise DataReadError(f"multirun directory {root} does not exist")
    prefixes, tables = [], []
    for info_path in sorted(root.rglob("run.json")):
        run_dir = info_path.parent
        if run_dir.name == "collected" or not (run_dir / table).exists():
            continue
        try:
            info = json.loads(info_path.read_text(encoding="utf-8"))
        except (OSError, json.JSONDecodeError):
            continue
        if experiment is not None and info.get("experiment") != experiment:
            continue
        prefixes.append(
            {"run": str(run_dir.relative_to(root)), **_override_columns(info.get("overrides", []))}
        )
        tables.append(pd.read_csv(run_dir / table))
    if not tables:
        raise DataReadError(f"no run under {root} has run.json and {table}")
    keys = list(dict.fromkeys(k for p in prefixes for k in p if k != "run"))
    swept = [k for k in keys if len({p.get(k) for p in prefixes}) > 1]  # the same in every run: not a column
    prefixes = [{"run": p["run"], **{k: p.get(k, "") for k in swept}} for p in prefixes]
    prefix_cols = ["run", *swept]
    table_cols = [c for c in dict.fromkeys(c for t in tables for c in t.columns) if c not in prefix_cols]
    joined = pd.concat([t.assign(**p) for p, t in zip(prefixes, tables, strict=True)], ignore_index=True)
    return joined[prefix_cols + table_cols]


def load_sweep(root: Path) -> pd.DataFrame:
    """Every ``focus_summary.csv`` row of the sweep under ``root``, with a ``run`` column.

    Raises
    ------
    DataReadError
        If ``root`` does not exist or holds no run of the sweep.
    """
    root = Path(root)
    if not root.is_dir():
        raise DataReadError(f"sweep directory {root} does not exist")
    runs = find_runs(root)
    if not runs:
        raise DataReadError(f"no {EXPERIMENT} runs (run.json + focus_summary.csv) under {root}")
    tables = [pd.read_csv(r / "focus_summary.csv").assign(run=str(r.relative_to(root))) for r in runs]
    return pd.concat(tables, ignore_index=True)


def by_snr(table: pd.DataFrame, keys: list[str] | None = None) -> pd.DataFrame:
    """Mean criteria per measure and target SNR (and ``keys``) over the other columns."""
    keys = ["measure", "snr_db_target", *(keys or [])]
    grouped = table.groupby(keys, sort=False)
    out = grouped[
        [c for c in CRITERIA if c in table.columns]
    ].mean()  # pandas skips NaN: widths of the curves that fall to half
    out["width_nan_fraction"] = grouped["width50_steps"].apply(lambda w: float(np.mean(~np.isfinite(w))))
    out["n_curves"] = grouped.size()
    return out.reset_index()


def _nearest_level(levels: np.ndarray, target: float) -> float:
    finite = levels[np.isfinite(levels)]
    if finite.size == 0:
        raise DataReadError("the sweep has no finite SNR level to rank at")
    return float(finite[np.argmin(np.abs(finite - target))])


def criteria_from_names(names: list[str] | None) -> dict[str, bool]:
    """Criterion columns -> larger-is-better, for :func:`workbench.focus.combined_score` (default: Sun's)."""
    if not names:
        return dict(SUN_CRITERIA)
    unknown = [n for n in names if n not in CRITERIA]
    if unknown:
        raise DataReadError(f"unknown ranking criteria {unknown}; expected some of {CRITERIA}")
    return {n: n in LARGER_IS_BETTER for n in names}


def ranking(
    table: pd.DataFrame, snr_db: float, *, by_scene: bool = False, criteria: list[str] | None = None
) -> pd.DataFrame:
    """Measures ranked by the combined score of their mean criteria at the level nearest ``snr_db``.

    ``criteria`` names the columns of the score (default Sun et al.'s five: accuracy,
    range, false maxima, width, noise level).
    """
    level = _nearest_level(table["snr_db_target"].to_numpy(dtype=float), snr_db)
    at = table[table["snr_db_target"] == level]
    means = by_snr(at, ["scene"] if by_scene else None)
    scored = combined_score(means, criteria=criteria_from_names(criteria), by="scene" if by_scene else None)
    scored.insert(1, "label", [get_measure(m).label for m in scored["measure"]])
    present = [c for c in CRITERIA if c in scored.columns]
    cols = ["rank", "measure", "label", "score", *present, "width_nan_fraction", "n_curves", "snr_db_target"]
    sort = ["scene", "rank", "measure"] if by_scene else ["rank", "measure"]
    cols = (["scene"] if by_scene else []) + cols
    return scored.sort_values(sort, kind="stable")[cols].reset_index(drop=True)


def _markdown(rank: pd.DataFrame) -> str:
    head = (
        "| rank | measure | score | error (steps) | width50 (steps) | range (steps) | false maxima | noise |"
    )
    lines = [head, "|---:|---|---:|---:|---:|---:|---:|---:|"]
    for r in rank.itertuples():
        lines.append(
            f"| {r.rank} | {r.label} | {r.score:.3f} | {r.error_steps:.2f} | {r.width50_steps:.2f} | "
            f"{r.range_steps:.1f} | {r.false_maxima:.2f} | {r.noise_level:.4f} |"
        )
    return "\n".join(lines) + "\n"


def collect(
    root: Path, out_dir: Path | None = None, *, rank_snr_db: float = 26.0, criteria: list[str] | None = None
) -> dict[str, object]:
    """Write the joined table, the per-SNR means, the rankings and the figures; return a short summary."""
    root = Path(root)
    table = load_sweep(root)
    out_dir = Path(out_dir) if out_dir is not None else root / "collected"
    out = RunOutput(out_dir)
    try:
        means = by_snr(table)
        rank = ranking(table, rank_snr_db, criteria=criteria)
        level = float(rank["snr_db_target"].iloc[0])
        tag = f"{level:g}db"
        out.write_csv("sweep_summary.csv", table)
        out.write_csv("sweep_by_snr.csv", means)
        out.write_csv(f"ranking_{tag}.csv", rank)
        out.write_csv(
            f"ranking_by_scene_{tag}.csv", ranking(table, rank_snr_db, by_scene=True, criteria=criteria)
        )
        out.path(f"ranking_{tag}.md").write_text(_markdown(rank), encoding="utf-8")
        out.save_figure(
            "accuracy_vs_snr.png",
            criterion_vs_snr_figure(
                means, column="error_steps", ylabel="mean |peak - true| (steps)", title="Accuracy against SNR"
            ),
        )
        out.save_figure(
            "width_vs_snr.png",
            criterion_vs_snr_figure(
                means,
                column="width50_steps",
                ylabel="mean width at 50% (steps)",
                title="Curve width against SNR",
            ),
        )
        out.commit()
    except BaseException:
        out.abort()
        raise
    top = rank.head(5)
    return {
        "runs": int(table["run"].nunique()),
        "rows": len(table),
        "rank_snr_db": level,
        "top5": [
            (r.measure, round(float(r.score), 4), round(float(r.width50_steps), 3)) for r in top.itertuples()
        ],
        "out": str(out_dir),
    }


def main(argv: list[str] | None = None) -> int:
    """Command line: ``python -m workbench.collect DIR [--out DIR] [--rank-snr DB]``."""
    parser = argparse.ArgumentParser(prog="python -m workbench.collect", description=__doc__.splitlines()[0])
    parser.add_argument("root", type=Path, help="a multirun directory (searched recursively)")
    parser.add_argument("--out", type=Path, default=None, help="output directory (default ROOT/collected)")
    parser.add_argument("--rank-snr", type=float, default=26.0, help="SNR (dB) of the ranking table")
    parser.add_argument(
        "--criteria",
        default=None,
        help="comma-separated criteria of the combined score (default Sun's five: "
        "error_steps,range_steps,false_maxima,width50_steps,noise_level)",
    )
    parser.add_argument(
        "--table",
        default=None,
        help="join this CSV table of every run (any experiment) into ROOT/collected/TABLE instead",
    )
    args = parser.parse_args(argv)
    if args.table:
        return _collect_table_main(args.root, args.table, args.out)
    names = [c.strip() for c in args.criteria.split(",") if c.strip()] if args.criteria else None
    try:
        info = collect(args.root, args.out, rank_snr_db=args.rank_snr, criteria=names)
    except WorkbenchError as exc:
        print(f"workbench.collect: error: {exc}", file=sys.stderr)
        return 2
    print(f"{info['runs']} runs, {info['rows']} rows -> {info['out']}")
    print(f"top five at {info['rank_snr_db']:g} dB (measure, score, width50 steps):")
    for name, score, width in info["top5"]:  # type: ignore[union-attr]
        print(f"  {name:<22} {score:.4f} {width if math.isfinite(width) else float('nan'):.3f}")
    return 0


def _collect_table_main(root: Path, table: str, out_dir: Path | None) -> int:
    try:
        joined = collect_table(root, table)
    except WorkbenchError as exc:
        print(f"workbench.collect: error: {exc}", file=sys.stderr)
        return 2
    target = Path(out_dir) if out_dir is not None else Path(root) / "collected"
    out = RunOutput(target)
    try:
        out.write_csv(Path(table).name, joined)
        out.commit()
    except BaseException:
        out.abort()
        raise
    print(f"{joined['run'].nunique()} runs, {len(joined)} rows -> {target / Path(table).name}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
