"""The documented commands, found on their pages, timed, and their costs put under them."""

from __future__ import annotations

from pathlib import Path

import pytest

from workbench.reports.costs import (
    Cost,
    Documented,
    annotate_page,
    cost_line,
    costs_page,
    documented_commands,
    experiment_names,
    measure,
    page_commands,
    read_costs,
    readme_commands,
    sweep_jobs,
    with_stand_ins,
    write_costs,
)

ROOT = Path(__file__).resolve().parents[2]

PAGE = """# A page

```console
$ .venv/bin/workbench -m experiment=focus_compare \\
    seed=0,1
$ .venv/bin/python -m workbench.collect results/x --table focus_summary.csv
```

Some text.

```text
workbench -m experiment=focus_noise_sweep noise=snr noise.snr_db=10,15 'seed=range(4)'
workbench: error: an error line is output, not a command
```

```python
print("not a command")
```
"""


def test_a_pages_commands_are_its_console_lines_and_its_text_blocks_commands():
    found = page_commands(PAGE, "p.md")
    assert [(d.block, d.runnable) for d in found] == [(0, True), (0, True), (1, False)]
    assert found[0].command == ".venv/bin/workbench -m experiment=focus_compare \\\n    seed=0,1"
    assert found[2].command.startswith("workbench -m experiment=focus_noise_sweep")


def test_the_readme_cheat_sheet_and_every_experiment_default_are_documented_commands():
    readme = [d.command for d in readme_commands(ROOT / "README.md")]
    assert {"make reproduce", "make test", "workbench experiment=grasp_trials"} <= set(readme)
    assert not [c for c in readme if c.startswith("workbench/")]  # the layout block is not a command
    every = documented_commands()
    defaults = [d.command for d in every if d.source == "experiments"]
    # an experiment whose dataset is a recording of one's own runs on the stand-in recording
    expected = [
        f"workbench experiment={n}" + (" dataset.path=run.tif" if n in ("track", "track_long") else "")
        for n in experiment_names()
    ]
    assert defaults == expected
    assert {"focus_compare", "track", "grasp_trials", "paper"} <= set(experiment_names())
    assert {d.source for d in every} >= {"README.md", "tutorials/sweeps.md", "tutorials/parallel.md"}


def test_stand_ins_name_the_last_sweep_and_the_projects_own_commands(tmp_path):
    sweep = tmp_path / "results" / "multirun" / "focus_compare" / "2026-01-01_00-00-00"
    sweep.mkdir(parents=True)
    (sweep / "multirun.yaml").write_text("hydra: {}\n")
    rel = "results/multirun/focus_compare/2026-01-01_00-00-00"
    assert with_stand_ins("python -m workbench.collect SWEEP_DIR --table t.csv", tmp_path) == (
        f".venv/bin/python -m workbench.collect {rel} --table t.csv"
    )
    assert with_stand_ins("python -m workbench.collect results/multirun/focus_compare/DATE", tmp_path) == (
        f".venv/bin/python -m workbench.collect {rel}"
    )
    assert with_stand_ins("workbench --cfg job [overrides]", tmp_path) == ".venv/bin/workbench --cfg job"
    assert (
        with_stand_ins("workbench-report --results r", tmp_path) == ".venv/bin/workbench-report --results r"
    )
    assert with_stand_ins(".venv/bin/workbench seed=1", tmp_path) == ".venv/bin/workbench seed=1"


def test_a_sweeps_jobs_are_counted_as_hydra_expands_them():
    assert sweep_jobs("workbench -m noise=snr noise.snr_db=10,20,30 seed=0,1") == ("focus_compare", 6)
    assert sweep_jobs("workbench -m hydra/launcher=slurm experiment=track 'seed=range(100)'") == (
        "track",
        100,
    )
    assert sweep_jobs("workbench experiment=track") is None


def test_costs_are_measured_stored_and_read_back(tmp_path):
    docs = [Documented("p.md", 0, "workbench --help", True), Documented("p.md", 0, "cat no_such_file", True)]
    costs = measure(docs)
    assert [c.exit_status for c in costs] == [0, 1]
    assert costs[0].ran == ".venv/bin/workbench --help" and 0 < costs[0].wall_s < 60
    stored = read_costs(write_costs(costs, tmp_path / "costs.json"))
    assert stored is not None and stored.machine["cores"] >= 1 and len(stored.commit) >= 7
    assert stored.of("p.md", "workbench --help") == costs[0]
    assert read_costs(tmp_path / "missing.json") is None


def test_each_block_gets_its_cost_line_and_a_long_sweep_its_estimate(tmp_path):
    docs = page_commands(PAGE, "p.md")
    costs = [Cost("p.md", d.command, d.command, 12.5, 0) for d in docs if d.runnable]
    costs.append(Cost("experiments", "workbench experiment=focus_noise_sweep", "", 48.0, 0))
    stored = read_costs(write_costs(costs, tmp_path / "costs.json"))
    page = annotate_page(PAGE, "p.md", stored)
    assert page.count("*Cost on ") == 2  # under the console block and under the text block
    assert "12.5 s" in page
    # the text block's sweep is not run: 2 levels x 4 seeds = 8 jobs of the measured default, 8 x 48 s
    assert "about 6.4 min of work: 8 jobs x 48.0 s" in cost_line(stored, docs[2])
    unmeasured = annotate_page(PAGE, "p.md", None)
    assert unmeasured.count("not measured yet (`make costs`") == 2
    table = costs_page(stored, docs)
    assert table.count("\n| p.md |") == 3 and "12.5 s" in table


@pytest.mark.parametrize(
    "seconds,text", [(0.44, "0.4 s"), (99.0, "99.0 s"), (150, "2.5 min"), (7200, "2.0 h")]
)
def test_durations_read_in_the_unit_that_fits(seconds, text):
    from workbench.reports.costs import duration

    assert duration(seconds) == text
