"""The report builder on a small fixture results directory, and the page in a real browser."""

from __future__ import annotations

import hashlib
import json
import re
import shutil
import subprocess
from pathlib import Path

import pytest
from hydra import compose, initialize_config_dir
from workbench.reports.build import build_report, main

from workbench.cli import CONFIG_DIR, run_experiment

SMALL = [
    "dataset.camera.width_px=160",
    "dataset.camera.height_px=120",
    "dataset.n_frames=9",
    "dataset.best_frame=5",
    "dataset.scene.n_beads=4",
    "experiment.print_table=false",
]


@pytest.fixture(scope="module")
def results(tmp_path_factory) -> Path:
    """A results folder: one good focus_compare run, one of an old schema, one incomplete, one unknown."""
    root = tmp_path_factory.mktemp("results")
    with initialize_config_dir(config_dir=CONFIG_DIR, version_base="1.3"):
        cfg = compose(config_name="config", overrides=SMALL)
    run_experiment(cfg, root / "focus_compare" / "small")
    with initialize_config_dir(config_dir=CONFIG_DIR, version_base="1.3"):
        depth_cfg = compose(config_name="config", overrides=["experiment=depth_estimation"])
    run_experiment(depth_cfg, root / "depth_estimation" / "default")
    old = root / "focus_compare" / "old"
    shutil.copytree(root / "focus_compare" / "small", old)
    info = json.loads((old / "run.json").read_text())
    info["results_schema"] = 0
    (old / "run.json").write_text(json.dumps(info))
    incomplete = root / "focus_compare" / "interrupted"
    incomplete.mkdir()
    shutil.copy(root / "focus_compare" / "small" / "focus_curves.csv", incomplete)
    unknown = root / "other" / "run"
    unknown.mkdir(parents=True)
    (unknown / "run.json").write_text(json.dumps({"results_schema": 1, "experiment": "not_an_experiment"}))
    broken = root / "focus_compare" / "broken"
    shutil.copytree(root / "focus_compare" / "small", broken)
    (broken / "focus_summary.csv").write_text("stack,measure\nx,smd\n")
    return root


def _digest(folder: Path) -> dict[str, str]:
    return {
        str(p.relative_to(folder)): hashlib.sha256(p.read_bytes()).hexdigest()
        for p in folder.rglob("*")
        if p.is_file()
    }


def test_report_shows_the_good_run_and_lists_the_rest_as_skipped(results, tmp_path):
    sections, skipped = build_report(results, tmp_path / "out")
    assert [s.anchor for s in sections] == ["focus_compare-small", "depth_estimation-default"]
    depth = sections[1]
    assert ("depth by Eq. 9", "288.6 um", "288.6 um") in depth.claims
    assert [f.file.rsplit("/", 1)[1] for f in depth.figures] == [
        "fig7_focus_curve.png",
        "fig8_template_scores.png",
    ]
    reasons = {p.name: r for p, r in ((s.path, s.reason) for s in skipped)}
    assert "results schema 0" in reasons["old"]
    assert "incomplete" in reasons["interrupted"]
    assert "no report section" in reasons["run"]
    assert "lacks column" in reasons["broken"]
    page = (tmp_path / "out" / "index.html").read_text()
    assert "Skipped results" in page and "focus_compare/old" in page
    assert page.count("<img ") == 4
    assert 'href="focus_compare-small/config.yaml"' in page
    for name in (
        "fig5_common.png",
        "fig6_wavelet.png",
        "focus_summary.csv",
        "focus_summary.md",
        "focus_summary.tex",
    ):
        assert (tmp_path / "out" / "focus_compare-small" / name).stat().st_size > 0
    tex = (tmp_path / "out" / "focus_compare-small" / "focus_summary.tex").read_text()
    assert r"\begin{tabular}" in tex and "E\\_PHF2" in tex


def test_rebuilding_with_no_new_results_changes_no_bytes(results, tmp_path):
    out = tmp_path / "out"
    build_report(results, out)
    first = _digest(out)
    mtimes = {p: p.stat().st_mtime_ns for p in out.rglob("*") if p.is_file()}
    build_report(results, out)
    assert _digest(out) == first
    assert {p: p.stat().st_mtime_ns for p in out.rglob("*") if p.is_file()} == mtimes


def test_stale_files_are_removed_on_rebuild(results, tmp_path):
    out = tmp_path / "out"
    (out / "old-section").mkdir(parents=True)
    (out / "old-section" / "fig.png").write_bytes(b"stale")
    build_report(results, out)
    assert not (out / "old-section").exists()


def test_cli_refuses_a_missing_results_folder(tmp_path, capsys):
    assert main(["--results", str(tmp_path / "none"), "--out", str(tmp_path / "out")]) == 2
    assert "does not exist" in capsys.readouterr().err
    assert not (tmp_path / "out").exists()


def test_tracking_runs_on_recorded_sequences_get_a_section(tmp_path):
    """With truth: scores; without: the truth-free track counts. Neither is an "older schema"."""
    import numpy as np
    import pandas as pd

    from workbench.io.sequences import write_sequence
    from workbench.synth.sequence import SequenceSpec, synth_sequence

    seq = synth_sequence(SequenceSpec(n_frames=4), rng=np.random.default_rng(9))
    write_sequence(tmp_path / "rec8.tif", seq, truth_path=tmp_path / "truth.csv")
    twelve_bit = np.rint(seq.frames * (4095 / 255)).astype(np.uint16)  # the same frames from a 12-bit camera
    write_sequence(tmp_path / "rec.tif", twelve_bit)
    root = tmp_path / "results"
    slow_camera = ["dataset.dt_s=0.2", "experiment.trackers.pcss.search_radius_px=30"]  # reach 0.37 mm/s
    for name, extra in (("scored", [f"dataset.truth={tmp_path / 'truth.csv'}"]), ("untruthed", slow_camera)):
        extra = [*extra, "dataset.bit_depth=12"]
        with initialize_config_dir(config_dir=CONFIG_DIR, version_base="1.3"):
            cfg = compose(
                config_name="config",
                overrides=["experiment=tracking_compare", "dataset=tiff_sequence",
                           f"dataset.path={tmp_path / 'rec.tif'}", "experiment.only=[pcss]",
                           "experiment.print_table=false", *extra],
            )  # fmt: skip
        run_experiment(cfg, root / "tracking_compare" / name)
    sections, skipped = build_report(root, tmp_path / "out")
    assert skipped == []
    assert [s.anchor for s in sections] == ["tracking_compare-scored", "tracking_compare-untruthed"]
    scored = pd.read_csv(tmp_path / "out" / "tracking_compare-scored" / "tracking_metrics.csv")
    assert scored["alpha"].iloc[0] > 0.85
    untruthed = pd.read_csv(tmp_path / "out" / "tracking_compare-untruthed" / "tracking_metrics.csv")
    assert list(untruthed.columns) == [
        "sequence", "tracker", "n_tracks", "mean_track_frames", "median_speed_mm_s", "ms_per_frame"
    ]  # fmt: skip
    assert untruthed["n_tracks"].iloc[0] > 0
    assert [f.file.rsplit("/", 1)[1] for f in sections[0].figures] == [
        "alpha_jsc_bars.png",
        "tracks_overlay.png",
    ]
    assert [f.file.rsplit("/", 1)[1] for f in sections[1].figures] == [
        "tracks_overlay.png"
    ]  # no truth: tracks
    page = (tmp_path / "out" / "index.html").read_text()
    assert page.count("<li>rec: 12-bit levels (dataset.bit_depth) scaled by 4095 to [0, 1]</li>") == 2
    assert page.count("<li>warning: rec: tracker pcss follows drifts up to 0.37 mm/s") == 1


def test_focus_runs_without_e_phf2_or_with_the_ablations_get_their_claims(tmp_path):
    root = tmp_path / "results"
    for name, focus in (("tenenbaum", "focus=tenenbaum"), ("ablation", "focus=ablation")):
        with initialize_config_dir(config_dir=CONFIG_DIR, version_base="1.3"):
            cfg = compose(config_name="config", overrides=[*SMALL, focus])
        run_experiment(cfg, root / "focus_compare" / name)
    sections, skipped = build_report(root, tmp_path / "out")  # a run without E_PHF2 used to crash it
    assert skipped == []
    claims = {s.anchor: {q: o for q, _, o in s.claims} for s in sections}
    assert re.fullmatch(
        r"tenenbaum \([0-9.]+ steps\)", claims["focus_compare-tenenbaum"]["sharpest curve (width at 50%)"]
    )
    ablation = claims["focus_compare-ablation"]
    assert ablation["sharpest curve (width at 50%)"].startswith(("e_phf2 ", "e_thf1 "))  # not an ablation
    assert re.fullmatch(
        r"[0-9.]+ steps; as the entropy \(Eq\. 7\) [0-9.]+",
        ablation["width of E_PHF2's subbands summed as energy (ablation)"],
    )


def _chromium() -> str | None:
    """Debian's chromium, installed on first use where it is missing."""
    found = shutil.which("chromium")
    if found:
        return found
    if shutil.which("apt-get") is None:
        return None
    try:
        subprocess.run(["apt-get", "update", "-q"], capture_output=True, timeout=600, check=True)
        subprocess.run(
            ["apt-get", "install", "-y", "-q", "chromium"], capture_output=True, timeout=900, check=True
        )
    except (subprocess.SubprocessError, OSError):
        return None
    return shutil.which("chromium")


def test_page_in_headless_chromium_loads_every_image_and_fills_every_table(results, tmp_path):
    browser = _chromium()
    if browser is None:
        pytest.skip("Debian's chromium is not installed and could not be installed with apt-get here")
    out = tmp_path / "out"
    build_report(results, out)
    dom = subprocess.run(
        [
            browser,
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--disable-quic",
            "--no-first-run",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
            f"--user-data-dir={tmp_path / 'profile'}",
            "--virtual-time-budget=5000",
            "--dump-dom",
            (out / "index.html").as_uri(),
        ],
        capture_output=True,
        text=True,
        timeout=120,
    ).stdout
    check = re.search(r'<p id="check"([^>]*)>', dom)
    assert check, "the page's self-check did not run"
    attrs = dict(re.findall(r'data-([a-z-]+)="(\d+)"', check.group(1)))
    assert int(attrs["images"]) == 4 and attrs["images-loaded"] == attrs["images"]
    assert int(attrs["tables"]) >= 1 and attrs["tables-filled"] == attrs["tables"]


def test_bench_json_becomes_a_table_and_stays_in_the_report(results, tmp_path):
    stored = tmp_path / "results"
    shutil.copytree(results, stored)
    entries = [
        {
            "name": "e_phf2 frame 640x480",
            "median_s": 0.0006,
            "peak_rss_mb": 180.0,
            "reference": "pywt WaveletPacket2D",
            "reference_median_s": 0.0066,
            "ratio": 11.0,
            "target": "ratio >= 10",
            "met": True,
            "note": None,
        }
    ]
    (stored / "bench").mkdir()
    (stored / "bench" / "bench.json").write_text(json.dumps(entries))
    (stored / "bench" / "bench_machine.json").write_text(json.dumps({"cpu": "Test CPU", "cores": 2}))
    out = tmp_path / "out"
    build_report(stored, out)
    assert (out / "bench.json").read_bytes() == (stored / "bench" / "bench.json").read_bytes()
    table = (out / "bench" / "bench.csv").read_text()
    assert "e_phf2 frame 640x480" in table and "pywt WaveletPacket2D" in table
    page = (out / "index.html").read_text()
    assert "Test CPU, 2 cores" in page and "ratio &gt;= 10" in page
    (stored / "bench" / "bench.json").write_text("{not json")
    _, skipped = build_report(stored, out)
    assert any("bench.json" in s.reason for s in skipped)
