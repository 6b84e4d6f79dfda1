"""``experiment=track``: one recording, one detector, one linker; its tracks, drift and MSD.

The everyday path for a recording of one's own: the frames are streamed
(:func:`~workbench.io.sequences.open_sequence`, one frame held at a time; a
``synth_sequence`` dataset is generated whole). The detector is
``experiment.detector`` (``detector=auto`` by default: size and polarity from the first
frames, :func:`~workbench.tracking.spots.choose_detector`; sizes in um through
``experiment.detector.radius_um``). The linker is chosen from the recording's own
measured displacements (:func:`~workbench.tracking.motion.choose_linker`: trackpy with a
measured search radius and a memory for diffusing particles, enhanced PCSS for a drifting
platform), or set by ``experiment.linker``. Both choices are printed and recorded in
``run.json``.

The units are the recording's own: its calibration (um/px) and frame interval (s) come
from ``dataset.pixel_um_x``, ``dataset.pixel_um_y`` and ``dataset.dt_s``, else from the
file (OME, ImageJ, Micro-Manager metadata; a video's frame rate); a synthetic sequence
has its generator's. One printed line and run.json's ``calibration`` (``pixel_um``,
``pixel_um_source``, ``dt_s``, ``dt_s_source``) say where each came from; without them
the um and s columns below are empty, the summary, the MSD figure and the px columns
are in px and frames, and the line names the options that give units. A colour recording
converted to grey gets one ``warning:`` line. Writes:

* ``tracks.csv``: frame (from 1), particle, x, y (px), x_um, y_um (empty without calibration);
* ``motion.csv``, one row: n_tracks, n_long_tracks (at least ``experiment.min_track_frames``
  frames), drift_um_s_x, drift_um_s_y, msd_exponent, msd_A_um2_s, diffusion_um2_s (= A / 4;
  um and s: empty without the calibration and the interval), then drift_px_frame_x,
  drift_px_frame_y, msd_A_px2_frame, diffusion_px2_frame (px and frames, always);
* ``emsd.csv``: lag_s, msd_um2, n, lag_frames, msd_px2; ``drift.csv``: frame, x_um, y_um,
  x_px, y_px (the drift subtracted);
* ``features.csv``: frame, n_features (0 where the detector found nothing: a result);
* ``tracks_overlay.png`` (the tracks over frame ``experiment.overlay_frame``) and
  ``msd.png`` (the ensemble MSD on log-log axes with its power-law fit, in um^2 and s
  when calibrated, else in px^2 and frames);
* ``tracks_overlay.mp4`` (``tracks_overlay.gif`` where OpenCV cannot encode an MP4): the
  recording with each track's last ``experiment.overlay_tail_frames`` positions and a scale
  bar, in um when calibrated, else in px (:func:`~workbench.tracking.movie.write_tracks_movie`),
  at the recording's frame rate (1-30 frames a second; 10 without an interval); run.json's
  ``overlay_movie`` names it.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from workbench.errors import ConfigError
from workbench.experiments.datasets import SequenceSource, dataset_source, require
from workbench.experiments.tracking_compare import (
    detect_all,
    experiment_pool,
    experiment_workers,
    recording_lines,
)
from workbench.io.results import RunOutput
from workbench.params import build, make
from workbench.progress import progress_bar
from workbench.tracking.figures import tracks_overlay_figure
from workbench.tracking.linking import run_tracker
from workbench.tracking.motion import (
    MOTION_COLUMNS,
    TrackSpec,
    choose_linker,
    measure_displacements,
    motion_summary,
)
from workbench.tracking.movie import write_tracks_movie
from workbench.tracking.spots import resolve


def _ranges(frames: list[int]) -> str:
    """``[3, 4, 5, 9]`` as ``"3-5, 9"``."""
    out, start = [], None
    for k, f in enumerate(frames):
        if start is None:
            start = f
        if k + 1 == len(frames) or frames[k + 1] != f + 1:
            out.append(f"{start}" if start == f else f"{start}-{f}")
            start = None
    return ", ".join(out)


def run(cfg: Any, out: RunOutput) -> dict[str, Any]:
    """Track one recording; see the module docstring for what is written."""
    exp = cfg.experiment
    track_spec = build(TrackSpec, exp, "experiment")
    workers, pool = experiment_workers(exp), experiment_pool(exp)
    if int(exp.overlay_frame) < 1:
        raise ConfigError(
            f"experiment.overlay_frame {exp.overlay_frame} must be >= 1 (frames are numbered from 1)"
        )
    tail = int(exp.get("overlay_tail_frames", 10))
    if tail < 1:
        raise ConfigError(
            f"experiment.overlay_tail_frames {tail} must be >= 1 (this frame's position included)"
        )
    source = require(dataset_source(cfg.dataset), SequenceSource, "a sequence")
    seq = source.sequence(int(cfg.seed), make(cfg.noise, "noise"))
    cal = seq.calibration
    notes = list(seq.notes)
    # sizes in um need the calibration
    det_spec = make(exp.detector, "experiment.detector").in_px(seq.pixel_um)
    for line in recording_lines(seq):
        print(line)
    det_spec, chosen = resolve(det_spec, seq.frames)
    if chosen:
        notes.append(chosen)
        print(chosen)
    # a bar of the recording's frames (detection), then the linking: the long part of a long recording
    with progress_bar(seq.n_frames, f"track {seq.name}: frames", bool(cfg.get("progress", True))) as bar:
        features, _ = detect_all(seq.frames, det_spec, bar, workers, pool)
        counts = features.groupby("frame").size().reindex(range(1, seq.n_frames + 1), fill_value=0)
        empty = [int(k) for k in counts.index[counts.to_numpy() == 0]]
        if empty:
            line = f"warning: the detector found no particle in frame(s) {_ranges(empty)} of {seq.n_frames}"
            notes.append(line)
            print(line)
        moves = measure_displacements(features)
        tracker, why = choose_linker(moves, track_spec)
        notes.append(why)
        print(why)
        bar.describe(f"track {seq.name}: linking ({tracker.kind})")
        if len(features):
            tracks, stats = run_tracker(features, tracker, frames=seq.frames, n_frames=seq.n_frames)
        else:
            tracks, stats = pd.DataFrame({"frame": [], "particle": [], "x": [], "y": []}), {}
    tracks = tracks[["frame", "particle", "x", "y"]].astype(
        {"frame": np.int64, "particle": np.int64, "x": np.float64, "y": np.float64}
    )
    px_x, px_y = seq.pixel_um if seq.pixel_um is not None else (math.nan, math.nan)  # empty without
    tracks = tracks.assign(x_um=tracks["x"] * px_x, y_um=tracks["y"] * px_y)
    motion, emsd, drift = motion_summary(tracks, seq.pixel_um, seq.dt_s, track_spec)
    out.write_csv("tracks.csv", tracks)
    out.write_csv("motion.csv", pd.DataFrame([motion], columns=list(MOTION_COLUMNS)))
    out.write_csv("emsd.csv", emsd)
    out.write_csv("drift.csv", drift)
    out.write_csv("features.csv", pd.DataFrame({"frame": counts.index, "n_features": counts.to_numpy()}))
    k = min(int(exp.overlay_frame), seq.n_frames)
    out.save_figure(
        "tracks_overlay.png",
        tracks_overlay_figure(
            np.asarray(seq.frames[k - 1]),
            tracks,
            frame_no=k,
            title=f"{tracker.kind} on {seq.name}, frame {k}",
        ),
    )
    out.save_figure("msd.png", msd_figure(emsd, motion, seq.name, cal.complete))
    pixel_um = None if seq.pixel_um is None else 0.5 * (float(seq.pixel_um[0]) + float(seq.pixel_um[1]))
    fps = 1.0 / seq.dt_s if seq.dt_s is not None and seq.dt_s > 0 else 10.0
    movie = write_tracks_movie(
        out.staging / "tracks_overlay", seq.frames, tracks, fps=fps, tail_frames=tail, pixel_um=pixel_um
    )
    out.path(movie.name)  # staged with the others
    if exp.print_summary:
        per_frame = float(counts.mean()) if len(counts) else 0.0
        if cal.complete:
            d, drift_x, drift_y = motion["diffusion_um2_s"], motion["drift_um_s_x"], motion["drift_um_s_y"]
            d_unit, drift_unit = "um^2/s", "um/s"
        else:  # the recording's own units: no camera is assumed
            d, drift_x, drift_y = (
                motion[k] for k in ("diffusion_px2_frame", "drift_px_frame_x", "drift_px_frame_y")
            )
            d_unit, drift_unit = "px^2/frame", "px/frame"
        print(
            f"{seq.name}: {per_frame:.0f} particles/frame, {motion['n_tracks']} tracks, "
            f"{motion['n_long_tracks']} of >= {track_spec.min_track_frames} frames; "
            f"MSD exponent {motion['msd_exponent']:.3f}, D = {d:.4g} {d_unit}; "
            f"drift ({drift_x:.3g}, {drift_y:.3g}) {drift_unit}"
        )
    return {
        "sequence": seq.name,
        "source": seq.source,
        "n_frames": seq.n_frames,
        "calibration": cal.record(),
        "detector": {
            "kind": det_spec.kind,
            "polarity": det_spec.polarity,
            "radius_px": list(det_spec.radius_px),
        },
        "detector_choice": chosen,
        "linker": {
            "kind": tracker.kind,
            "search_radius_px": tracker.search_radius_px,
            "memory_frames": tracker.gap_memory_frames,
        },
        "linker_choice": why,
        "measured_drift_px_per_frame": list(moves.drift_px),
        "measured_step_sigma_px": moves.step_sigma_px,
        "frames_without_particles": empty,
        "linker_stats": dict(stats),
        "sequence_notes": notes,
        "overlay_movie": movie.name,
        **{k: (None if isinstance(v, float) and math.isnan(v) else v) for k, v in motion.items()},
    }


def msd_figure(emsd: pd.DataFrame, motion: dict[str, float], name: str, calibrated: bool) -> Figure:
    """Return the ensemble MSD and its fit: in um^2 and s when ``calibrated``, else in px^2 and frames.

    Parameters
    ----------
    emsd : DataFrame
        ``emsd.csv``: lag_s, msd_um2, lag_frames, msd_px2.
    motion : dict
        ``motion.csv``'s row: msd_exponent, msd_A_um2_s, msd_A_px2_frame.
    name : str
        The recording's name, for the title.
    calibrated : bool
        Whether the um and s columns are filled.

    Returns
    -------
    Figure
        Log-log axes with the MSD and its power-law fit.
    """
    if calibrated:
        lag, msd, a_key, a_unit = "lag_s", "msd_um2", "msd_A_um2_s", "um^2/s^n"
        xlabel, ylabel = "lag time (s)", "MSD (um^2)"
    else:
        lag, msd, a_key, a_unit = "lag_frames", "msd_px2", "msd_A_px2_frame", "px^2/frame^n"
        xlabel, ylabel = "lag (frames)", "MSD (px^2)"
    fig = Figure(figsize=(5.0, 3.8), layout="constrained")
    ax = fig.subplots()
    if len(emsd):
        ax.loglog(emsd[lag], emsd[msd], "o", markersize=3, label="ensemble MSD")
        n, a = motion["msd_exponent"], motion[a_key]
        if math.isfinite(n) and math.isfinite(a):
            t = emsd[lag].to_numpy(np.float64)
            ax.loglog(t, a * t**n, "-", label=f"fit A t^n: n = {n:.3f}, A = {a:.3g} {a_unit}")
        ax.legend(fontsize=8)
    else:
        ax.text(0.5, 0.5, "no track long enough for an MSD", ha="center", va="center", transform=ax.transAxes)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_title(f"Ensemble MSD, {name}", fontsize=9)
    return fig
