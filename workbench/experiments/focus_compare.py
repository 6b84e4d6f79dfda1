"""``experiment=focus_compare``: the paper's comparison of focus functions (Section 3.2).

Generate or read a focus stack, add the configured noise, score every measure of
the ``focus`` group on every frame, and write (a recorded ``dataset=tiff_stack`` is
scored as it is, ``noise=none``; noise asked for on it is recorded in the stack's
notes and run.json's ``recorded_noise``):

* ``focus_curves.csv`` and ``focus_summary.csv`` (columns in DESIGN.md);
* ``fig5_common.png``: E_THF1, E_PHF2 and the common functions (Figure 5);
* ``fig6_wavelet.png``: E_THF1, E_PHF2 and the wavelet functions (Figure 6);
* optionally ``stack.tif``, the noisy stack that was scored.

``experiment.roi_px=[x, y, width, height]`` scores a region of every frame instead
of the whole frame (px; x = column, y = row of its top-left pixel): a bead, the
tips, the part of a recording that is in the sample. The region is cut before the
noise is added, and the SNR (Eq. 8) is measured on it.

Frames stream: a recorded stack is read, noised, scored (and written) one frame at
a time, so memory does not grow with the number of frames (``make bench`` measures
it for two stack lengths). The noise is drawn frame after frame from one generator,
the same numbers as noising the whole stack at once.
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from typing import Any

import numpy as np

from workbench.datatypes import FocusStack
from workbench.errors import ConfigError
from workbench.experiments.datasets import open_focus_stack, recorded_noise, rng_for
from workbench.figures import focus_curves_figure
from workbench.focus import StackScorer, get_measure, summarise_curves
from workbench.focus.crops import crop_notes
from workbench.focus.wavelet import boundary_notes
from workbench.io import StackReader, stack_metadata, write_stack_frames
from workbench.io.results import RunOutput
from workbench.params import build
from workbench.synth import NoiseSpec, apply_noise

WAVELET_OPTIONS = ("wavelet", "method")


def measure_options(focus: Any) -> dict[str, dict[str, object]]:
    """Per-measure keyword options from the ``focus`` config (wavelet, method, Tenenbaum threshold)."""
    options: dict[str, dict[str, object]] = {}
    for name in focus.measures:
        accepted = get_measure(name).options
        opts: dict[str, object] = {k: focus[k] for k in WAVELET_OPTIONS if k in accepted}
        if "threshold" in accepted:
            opts["threshold"] = float(focus.tenenbaum_threshold)
        options[name] = opts
    return options


def _snr_stats(snr: np.ndarray) -> tuple[float, float]:
    finite = snr[np.isfinite(snr)]
    if finite.size == 0:
        return math.inf, math.nan
    return float(finite.mean()), float(finite.std(ddof=1)) if finite.size > 1 else 0.0


def run(cfg: Any, out: RunOutput) -> dict[str, Any]:
    """Run the comparison; see the module docstring for what is written."""
    measures = list(cfg.focus.measures)
    options = measure_options(cfg.focus)  # checks every name before any work
    stack = open_focus_stack(cfg.dataset, cfg.seed)
    roi = region(cfg.experiment.roi_px, stack.frame_shape)
    shape = stack.frame_shape if roi is None else (roi[3], roi[2])
    scorer = StackScorer(measures, options=options, name=stack.name)
    snr: list[float] = []
    noise = build(NoiseSpec, cfg.noise)
    added = recorded_noise(cfg.dataset, noise)  # noise on the user's own stack: recorded as a choice
    frames = _noised_and_scored(stack, noise, rng_for(cfg.seed, 1), scorer, snr, roi)
    if cfg.experiment.save_stack:
        write_stack_frames(
            out.path("stack.tif"),
            frames,
            n_frames=stack.n_frames,
            frame_shape=shape,
            dtype=stack.dtype,
            metadata=stack_metadata(stack),
        )
    else:
        for _ in frames:
            pass
    scores = scorer.result(stack.z_um)
    summary = summarise_curves(scores.curves, true_frame=stack.true_frame, ms_per_frame=scores.ms_per_frame)

    out.write_csv("focus_curves.csv", scores.curves)
    out.write_csv("focus_summary.csv", summary)
    _figures(out, scores.curves, measures, stack)
    snr_mean, snr_sd = _snr_stats(np.asarray(snr))
    roi_note = [] if roi is None else [f"scored the region x={roi[0]}, y={roi[1]}, {roi[2]} x {roi[3]} px"]
    noise_note = [] if added is None else [added["note"]]
    notes = (
        *stack.notes,
        *roi_note,
        *noise_note,
        *crop_notes(shape, options),
        *boundary_notes(shape, options),
    )
    if cfg.experiment.print_table:
        _print_table(summary, snr_mean, snr_sd, notes)
    return {
        "snr_db_mean": snr_mean,
        "snr_db_sd": snr_sd,
        "snr_db_frames": [float(s) for s in snr],
        "stack": {
            "name": stack.name,
            "source": stack.source,
            "n_frames": stack.n_frames,
            "notes": list(notes),
        },
        "true_frame": stack.true_frame,
        "roi_px": None if roi is None else list(roi),
        "recorded_noise": added,
    }


def region(roi_px: Any, frame_shape: tuple[int, int]) -> tuple[int, int, int, int] | None:
    """``experiment.roi_px`` ``[x, y, width, height]`` checked against frames of ``frame_shape`` (rows, cols).

    Raises
    ------
    ConfigError
        Not four whole numbers, a width or height below 2 px, or a region that leaves the frame.
    """
    if roi_px is None:
        return None
    values = list(roi_px)
    if len(values) != 4 or not all(isinstance(v, int) and not isinstance(v, bool) for v in values):
        raise ConfigError(f"roi_px {values} must be four whole numbers [x, y, width, height] (px)")
    x, y, w, h = values
    rows, cols = frame_shape
    if w < 2 or h < 2:
        raise ConfigError(f"roi_px {values}: width and height must be at least 2 px")
    if x < 0 or y < 0 or x + w > cols or y + h > rows:
        raise ConfigError(f"roi_px {values} leaves the {cols} x {rows} px frame (x, y from 0)")
    return x, y, w, h


def _noised_and_scored(
    stack: FocusStack | StackReader,
    spec: NoiseSpec,
    rng: np.random.Generator,
    scorer: StackScorer,
    snr: list[float],
    roi: tuple[int, int, int, int] | None = None,
) -> Iterator[np.ndarray]:
    """Yield each noisy frame (its ``roi`` when given) once scored, adding its Eq. 8 SNR to ``snr``."""
    for frame in stack.iter_frames():
        if roi is not None:
            x, y, w, h = roi
            frame = frame[y : y + h, x : x + w]
        noisy, frame_snr = apply_noise(frame[None], spec, rng)
        scorer.add(noisy[0])
        snr.append(float(frame_snr[0]))
        yield noisy[0]


def _figures(out: RunOutput, curves: Any, measures: list[str], stack: FocusStack | StackReader) -> None:
    common = [m for m in measures if get_measure(m).paper_set == "common" or m in ("e_thf1", "e_phf2")]
    wavelet = [m for m in measures if get_measure(m).paper_set == "wavelet"]
    others = [m for m in measures if get_measure(m).paper_set is None]
    panels = [
        ("fig5_common.png", common, "Wavelet entropies and common focus functions (Fig. 5)"),
        ("fig6_wavelet.png", wavelet, "Wavelet-based focus functions (Fig. 6)"),
        ("focus_other.png", others, "Other focus measures"),
    ]
    if not any(get_measure(m).paper_set == "common" for m in common):
        panels.pop(0)  # the two entropies alone are not the paper's Figure 5
    for filename, members, title in panels:
        if members:
            fig = focus_curves_figure(curves, members, title=title, true_frame=stack.true_frame)
            out.save_figure(filename, fig)


def _print_table(summary: Any, snr_mean: float, snr_sd: float, notes: tuple[str, ...] = ()) -> None:
    for note in notes:  # how the stack was read (axes, calibration, scaling), before the figures
        print(f"stack: {note}")
    cols = ["measure", "peak_frame", "true_frame", "width50_steps", "ms_per_frame"]
    table = summary[cols].copy()
    table["measure"] = [get_measure(m).label for m in table["measure"]]
    if math.isfinite(snr_mean):
        print(f"SNR (Eq. 8) over the frames: {snr_mean:.2f} +/- {snr_sd:.2f} dB")
    else:  # noise=none: the frames are the clean ones, Eq. 8 is infinite
        print("SNR (Eq. 8): no noise added")
    print(table.to_string(index=False, float_format=lambda v: f"{v:.2f}"))
