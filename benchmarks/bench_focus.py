"""Benchmark the focus measures: the entropies against PyWavelets, every measure, long stacks' memory.

``run(quick)`` (``make bench``, through ``benchmarks/run.py``) returns the entries of
``bench.json``:

* ``e_phf2 frame`` / ``e_thf1 frame``: one 640 x 480 float64 frame, the fast Haar path
  (the public function, its entry check of the frame included) against PyWavelets
  (``WaveletPacket2D`` nodes ``hh``, ``vv``, ``dd`` for E_PHF2,
  ``dwt2`` for E_THF1, each followed by the same additive entropy), after checking that
  both give the same value to 1e-9 relative; target 10x. The ``... vs one pass``
  entries compare the same call with one numpy pass over the frame (``frame.sum()``,
  one elementwise numpy operation), the memory floor: ``ratio`` is then the fraction of
  a pass (below 1: slower than it) and ``extra.passes`` its inverse, how many passes the
  call costs; E_PHF2's target is at most 4 (``ratio >= 0.25``).
* ``e_phf2 8-bit frame`` / ``e_thf1 8-bit frame``: the same frame quantised to 8 bits as
  the camera delivers it, scored by the exact integer path (``method="auto"``) against
  PyWavelets on the frame divided by 255 (conversion included); target 10x. Their
  ``... vs one pass`` entries take one numpy pass over that 8-bit frame
  (``frame8.sum()``) as the floor, E_PHF2's target again at most 4 passes;
  ``extra.passes_of_float_sum`` counts them in passes over the float64 frame instead.
* ``paper measures, 29-frame stack``: the eleven of the paper scored over the default
  stack (:func:`workbench.focus.score_stack`), and ``stack: NAME`` for every registry
  measure alone.
* ``stream N frames``: ``experiment=focus_compare`` (26 dB noise, E_PHF2) on a TIFF of
  N 640 x 480 8-bit frames, read, noised and scored a frame at a time; ``peak_rss_mb``
  for two lengths shows whether memory grows with the stack (``extra.stack_mb`` is
  what the stack would take loaded as float64).

``python benchmarks/bench_focus.py [--out DIR]`` prints the per-frame time of every
measure (both wavelet paths) and writes ``DIR/bench_focus.csv`` (default
``results/bench``), the table the report shows. Timings are of this machine; nothing
is asserted except that compared paths agree.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pywt

import workbench.focus as focus
from workbench.focus.wavelet import e_phf2, e_thf1
from workbench.focus.wavelet_entropy import additive_shannon_entropy
from workbench.focus.wavelet_transforms import PYWT_MODE
from workbench.imaging import as_float_image
from workbench.synth import Camera, Optics, default_scene, synth_focus_stack
from workbench.synth.rendering import render

sys.path.insert(0, str(Path(__file__).resolve().parent))
from harness import Entry, Timing, entry, time_call, time_streams

ROOT = Path(__file__).resolve().parents[1]
#: "Within 4 numpy passes": one pass over the frame takes at least a quarter of the call's time.
PASS_TARGET_RATIO = 0.25


def default_frame() -> np.ndarray:
    """Return the default scene at the bead layer's mid-plane: a 640 x 480 float64 frame on [0, 1]."""
    return np.clip(render(default_scene(np.random.default_rng([0, 0])), Optics(), 20.0), 0.0, 1.0)


def phf2_wavelet_packet(g: np.ndarray) -> float:
    """E_PHF2 (Eq. 7) the PyWavelets way: a level-2 ``WaveletPacket2D``, nodes hh + vv + dd."""
    packet = pywt.WaveletPacket2D(g, "haar", mode=PYWT_MODE, maxlevel=2)
    return sum(additive_shannon_entropy(packet[node].data) for node in ("hh", "vv", "dd"))


def thf1_dwt2(g: np.ndarray) -> float:
    """E_THF1 (Eq. 6) the PyWavelets way: ``dwt2`` and the three detail bands."""
    return sum(additive_shannon_entropy(b) for b in pywt.dwt2(g, "haar", mode=PYWT_MODE)[1])


def _same_value(name: str, ours: float, reference: float) -> None:
    if abs(ours - reference) > 1e-9 * abs(reference):
        raise AssertionError(f"{name}: fast path {ours!r} differs from the reference {reference!r}")


def wavelet_entries(frame: np.ndarray, repeats: int, number: int) -> list[Entry]:
    """E_PHF2 and E_THF1 on one frame against PyWavelets and against one numpy pass."""
    cases = [
        (
            "e_phf2",
            lambda: e_phf2(frame, method="fast"),
            "pywt WaveletPacket2D",
            lambda: phf2_wavelet_packet(frame),
        ),
        ("e_thf1", lambda: e_thf1(frame, method="fast"), "pywt dwt2", lambda: thf1_dwt2(frame)),
    ]
    floor = time_call(frame.sum, repeats=repeats, number=number * 10)
    entries = []
    for name, ours_fn, ref_name, ref_fn in cases:
        _same_value(name, ours_fn(), ref_fn())
        ours = time_call(ours_fn, repeats=repeats, number=number)
        ref = time_call(ref_fn, repeats=repeats, number=number)
        entries.append(entry(f"{name} frame 640x480", ours, ref_name, ref, target_ratio=10.0))
        title = f"{name} frame 640x480 vs one pass"
        entries.append(_pass_entry(title, name, ours, "numpy frame.sum()", floor))
    return entries


def _pass_entry(title: str, name: str, ours: Timing, floor_name: str, floor: Timing, **extra: float) -> Entry:
    """``ours`` against one numpy pass ``floor``; E_PHF2's target is at most 4 passes (ratio >= 0.25)."""
    return entry(
        title,
        ours,
        floor_name,
        floor,
        target_ratio=PASS_TARGET_RATIO if name == "e_phf2" else None,
        note="ratio = one pass / ours: the fraction of a memory pass",
        passes=round(ours.median_s / floor.median_s, 2),
        **extra,
    )


def uint8_entries(frame8: np.ndarray, frame: np.ndarray, repeats: int, number: int) -> list[Entry]:
    """E_PHF2 and E_THF1 of one 8-bit camera frame: the integer path against PyWavelets and one pass.

    Both start from the uint8 frame, so the reference includes its conversion to float
    (as the float path's caller would pay it). The pass is ``frame8.sum()``; ``frame`` is
    the float64 frame whose ``sum()`` gives the passes counted the float entries' way.
    """
    floor8 = time_call(frame8.sum, repeats=repeats, number=number * 10)
    floor = time_call(frame.sum, repeats=repeats, number=number * 10)
    cases = [
        ("e_phf2", lambda: e_phf2(frame8), "pywt WaveletPacket2D", phf2_wavelet_packet),
        ("e_thf1", lambda: e_thf1(frame8), "pywt dwt2", thf1_dwt2),
    ]
    entries = []
    for name, ours_fn, ref_name, ref_of in cases:

        def ref_fn(ref_of=ref_of) -> float:
            return ref_of(as_float_image(frame8))

        _same_value(name, ours_fn(), ref_fn())
        ours = time_call(ours_fn, repeats=repeats, number=number)
        ref = time_call(ref_fn, repeats=repeats, number=number)
        entries.append(
            entry(f"{name} 8-bit frame 640x480", ours, f"{ref_name} on frame/255", ref, target_ratio=10.0)
        )
        entries.append(
            _pass_entry(
                f"{name} 8-bit frame 640x480 vs one pass",
                name,
                ours,
                "numpy frame8.sum()",
                floor8,
                passes_of_float_sum=round(ours.median_s / floor.median_s, 2),
            )
        )
    return entries


def stack_entries(quick: bool) -> list[Entry]:
    """Return the paper's eleven over the default 29-frame stack, then every registry measure alone."""
    stack = synth_focus_stack(default_scene(np.random.default_rng([0, 0])))
    frames = stack.frames[:5] if quick else stack.frames
    n = frames.shape[0]
    repeats = 1 if quick else 3
    paper = focus.paper_measures()
    t = time_call(lambda: focus.score_stack(frames, paper), repeats=repeats)
    entries = [entry(f"paper measures (11), {n}-frame stack", t, frames=n, ms_per_frame=1e3 * t.median_s / n)]
    for name in focus.available_measures():
        t = time_call(lambda name=name: focus.score_stack(frames, [name]), repeats=repeats)
        entries.append(entry(f"stack {n} frames: {name}", t, frames=n, ms_per_frame=1e3 * t.median_s / n))
    return entries


def _write_long_tiff(path: Path, n_frames: int) -> None:
    """Return a TIFF of ``n_frames`` 8-bit frames: the default 29-frame stack, repeated."""
    from workbench.io import write_stack_frames

    stack = synth_focus_stack(default_scene(np.random.default_rng([0, 0])))
    frames = (stack.frames[k % stack.n_frames] for k in range(n_frames))
    write_stack_frames(path, frames, n_frames=n_frames, frame_shape=stack.frame_shape, dtype=stack.dtype)


def stream_entries(quick: bool) -> list[Entry]:
    """Peak memory and time of focus_compare on recorded stacks of two lengths."""

    def overrides(path: Path) -> list[str]:
        return ["dataset=tiff_stack", f"dataset.path={path}", "focus=e_phf2", "experiment.print_table=false"]

    return [
        entry(
            f"stream {n} frames: focus_compare e_phf2 26 dB",
            t,
            frames=n,
            ms_per_frame=1e3 * t.median_s / n,
            stack_mb=round(n * 640 * 480 * 8 / 2**20, 1),
        )
        for n, t in time_streams(quick, "bench-stream-", _write_long_tiff, overrides)
    ]


def run(quick: bool = False) -> list[Entry]:
    """Every focus entry of ``bench.json`` (see the module docstring)."""
    frame = default_frame()
    repeats, number = (3, 5) if quick else (9, 20)
    frame8 = Camera().quantise(frame)
    return [
        *wavelet_entries(frame, repeats, number),
        *uint8_entries(frame8, frame, repeats, number),
        *stack_entries(quick),
        *stream_entries(quick),
    ]


def per_frame_table() -> pd.DataFrame:
    """Time every registry measure on a 640 x 480 float frame (ms per frame).

    Both paths of the wavelet ones, and the 8-bit path, on the same frame quantised, of
    those that have one.
    """
    frame = default_frame()
    frame8 = Camera().quantise(frame)
    rows = []
    for name in focus.available_measures():
        measure = focus.get_measure(name)
        paths = ["fast", "reference"] if "method" in measure.options else ["default"]
        for path in paths:
            kwargs = {} if path == "default" else {"method": path}
            t = time_call(lambda m=measure, kw=kwargs: m.function(frame, **kw), repeats=7, number=10)
            rows.append({"measure": name, "path": path, "ms_per_frame": round(t.median_s * 1e3, 4)})
        if measure.takes_uint8:
            t = time_call(lambda m=measure: m.function(frame8), repeats=7, number=10)
            rows.append({"measure": name, "path": "8-bit", "ms_per_frame": round(t.median_s * 1e3, 4)})
    scene = default_scene(np.random.default_rng([0, 0]))
    t = time_call(lambda: synth_focus_stack(scene), repeats=3)
    rows.append(
        {
            "measure": "synth_focus_stack (29 frames)",
            "path": "render",
            "ms_per_frame": round(t.median_s * 1e3 / 29, 3),
        }
    )
    return pd.DataFrame(rows)


def main() -> int:
    """Run the focus benchmark from the command line; return the exit status."""
    parser = argparse.ArgumentParser(description="ms per frame of every focus measure")
    parser.add_argument("--out", type=Path, default=Path("results/bench"), help="folder for bench_focus.csv")
    out = parser.parse_args().out
    table = per_frame_table()
    out.mkdir(parents=True, exist_ok=True)
    table.to_csv(out / "bench_focus.csv", index=False)
    print("focus measures on one 640 x 480 float64 frame, 8-bit paths on it quantised (median of 7 x 10)")
    print(table.to_string(index=False))
    print(f"written {out / 'bench_focus.csv'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
