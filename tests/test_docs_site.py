"""The documentation site: it builds with --strict, every API page renders its module, no page is unfilled."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from workbench.reports.docs import STUDIES, replace_markers, results_pages

ROOT = Path(__file__).resolve().parents[1]
BIN = Path(sys.executable).parent


def _tiny_results(tmp: Path) -> Path:
    """A stored focus_compare run of a small stack, and a bench.json, as make reproduce stores them."""
    from hydra import compose, initialize_config_dir

    from workbench.cli import CONFIG_DIR, run_experiment

    results = tmp / "results"
    small = [
        "experiment.print_table=false",
        "dataset.n_frames=7",
        "dataset.best_frame=4",
        "dataset.camera.width_px=96",
        "dataset.camera.height_px=64",
        "dataset.scene.n_beads=3",
        "focus=e_phf2",
    ]
    with initialize_config_dir(config_dir=CONFIG_DIR, version_base="1.3"):
        cfg = compose(config_name="config", overrides=small)
    run_experiment(cfg, results / "focus")
    (results / "bench").mkdir()
    entry = {"name": "e_phf2 frame", "median_s": 0.001, "reference": "pywt", "reference_median_s": 0.01}
    (results / "bench" / "bench.json").write_text(json.dumps([{**entry, "ratio": 10.0}]))
    return results


def _tiny_studies(tmp: Path, results: Path) -> Path:
    """Every study's runs, each a copy of the tiny run's tables (the pages read only the tables)."""
    import pandas as pd

    studies = tmp / "studies"
    curves = pd.read_csv(results / "focus" / "focus_curves.csv")
    summary = pd.read_csv(results / "focus" / "focus_summary.csv")
    for name, study in STUDIES.items():
        measures = {"entropy_parts": ["histogram_entropy"], "ablation": ["e_phf2", "phf2_energy"]}
        for run in study.runs:
            folder = studies / name / run
            folder.mkdir(parents=True)
            names = measures.get(name, ["e_phf2", "m2"])
            pd.concat([curves.assign(measure=m) for m in names]).to_csv(folder / "focus_curves.csv")
            pd.concat([summary.assign(measure=m) for m in names]).to_csv(folder / "focus_summary.csv")
    return studies


#: The time stored for every documented command in the tiny costs (s): an unlikely figure to find.
_TINY_COST_S = 17.3


def _tiny_costs(tmp: Path) -> Path:
    """Stored costs of every documented command, each :data:`_TINY_COST_S`."""
    from workbench.reports.costs import Cost, documented_commands, write_costs

    costs = [
        Cost(d.source, d.command, d.command, _TINY_COST_S, 0) for d in documented_commands() if d.runnable
    ]
    return write_costs(costs, tmp / "costs.json")


@pytest.fixture(scope="module")
def site(tmp_path_factory):
    """The site built with --strict from tiny stored results and studies."""
    tmp = tmp_path_factory.mktemp("docs")
    results = _tiny_results(tmp)
    env = {
        **os.environ,
        "WORKBENCH_DOCS_RESULTS": str(results),
        "WORKBENCH_DOCS_STUDIES": str(_tiny_studies(tmp, results)),
        "WORKBENCH_DOCS_COSTS": str(_tiny_costs(tmp)),
        "NO_MKDOCS_2_WARNING": "1",
    }
    out = tmp / "site"
    result = subprocess.run(
        [str(BIN / "mkdocs"), "build", "--strict", "-q", "-d", str(out)],
        cwd=ROOT,
        env=env,
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert result.returncode == 0, result.stderr[-3000:]
    return out


def test_the_site_builds_strict_and_no_page_holds_an_unfilled_section(site):
    pages = list(site.rglob("*.html"))
    assert len(pages) > 15
    for page in pages:
        text = page.read_text(encoding="utf-8")
        assert "{{" not in text, page
        assert "fonts.googleapis" not in text and "cdn.jsdelivr" not in text, page


@pytest.mark.parametrize("module", ["focus", "io", "synth", "tracking", "rig", "constants"])
def test_every_api_page_renders_its_module(site, module):
    import importlib
    import inspect

    text = (site / "api" / f"{module}.html").read_text(encoding="utf-8")
    mod = importlib.import_module(f"workbench.{module}")
    names = getattr(mod, "__all__", None) or []
    # no public name is also a submodule's (tests/test_lazy_api.py), so each has its own entry
    public = [n for n in names if not n.startswith("_") and not inspect.ismodule(getattr(mod, n))]
    missing = [n for n in public if f'id="workbench.{module}.{n}"' not in text]
    assert not missing, missing
    if module == "focus":
        assert "Partial-high-frequency wavelet-packet entropy" in text


def test_results_pages_come_from_the_stored_results(site):
    results = (site / "results.html").read_text(encoding="utf-8")
    assert "Focus functions compared" in results and "<img" in results and "Skipped results" not in results
    bench = (site / "benchmarks.html").read_text(encoding="utf-8")
    assert "e_phf2 frame" in bench


def test_every_documented_command_shows_its_stored_cost(site):
    from workbench.reports.costs import documented_commands

    commands = documented_commands()
    table = (site / "costs.html").read_text(encoding="utf-8")
    assert table.count("<tr>") == len(commands) + 1  # a row per command, and the header
    assert table.count(f"<td>{_TINY_COST_S} s</td>") == sum(d.runnable for d in commands)
    for page in {d.source for d in commands} - {"README.md", "experiments"}:
        text = (site / page.replace(".md", ".html")).read_text(encoding="utf-8")
        shown = {d.command for d in commands if d.source == page}
        # each block of commands is followed by its cost line, on the machine of the stored costs
        assert text.count("Cost on ") == len({d.block for d in commands if d.source == page}), page
        assert text.count(f"{_TINY_COST_S} s") >= min(1, len(shown)), page


def test_science_notes_draw_their_tables_from_the_stored_runs(site):
    text = (site / "science" / "histogram_entropy.html").read_text(encoding="utf-8")
    assert "<!-- study:" not in text and "Stored runs" in text and "entropy_parts.png" in text
    width = (site / "science" / "width.html").read_text(encoding="utf-8")
    assert "paper_seeds_widths.png" in width


def test_without_stored_runs_the_pages_say_how_to_make_them(tmp_path):
    pages = results_pages(tmp_path / "none")
    assert "make reproduce" in pages.markdown["results.md"]
    from workbench.reports.docs import study_pages

    texts, files = study_pages(tmp_path / "none")
    assert not files and all("make docs" in t for t in texts.values())
    assert "make docs" in replace_markers("<!-- study: ablation -->", texts)
