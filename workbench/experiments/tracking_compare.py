"""``experiment=tracking_compare``: trackers x sequences, scored against the truth (Section 4).

For every sequence (the ``experiment.sequences`` variants of a generated
``synth_sequence``, or the one recorded ``tiff_sequence``), detect the beads
once (refined Hough by default), link them with every tracker on the same
detections and frames, and score each result by Chenouard et al. 2014
(eps = ``experiment.eps_px``). A recorded sequence is streamed
(:func:`~workbench.io.sequences.open_sequence`): each detector and the template
linker read it once through, a frame at a time, so memory does not grow with
its length. Writes:

* ``tracks_<tracker>.csv``: frame, particle, x, y (px, frames from 1), then the
  sequence the track belongs to (last, so the first four columns are DESIGN.md's);
* ``tracking_metrics.csv``: sequence, tracker, alpha, beta, jsc, jsc_theta,
  rmse_px, id_switches, target_followed (empty without truth), ms_per_frame
  (detection + linking; for a recording also the reading of its frames, about
  0.1 ms a frame from a TIFF), then n_tracks, mean_track_frames and median_speed_mm_s
  (truth-free: :func:`~workbench.tracking.scores.track_statistics`);
* ``truth.csv`` (synthetic or given truth), ``sequences.csv`` (the parameters
  of each sequence and its measured SNR, Eq. 8; for a recording, its frames and the
  calibration and interval it was tracked with);
* ``detection_metrics.csv`` (with truth): sequence, detector, rmse_px, recall,
  precision, ms_per_frame of the Hough (integer, centroid- and edge-refined), edge
  and ZNCC-template (template learnt from frame 1) detectors, those of
  ``experiment.detector_variants`` (each one more pass over the frames; ``[]``
  skips the comparison, for a long recording);
* ``alpha_vs_drift.png``, ``alpha_vs_density.png`` and ``alpha_jsc_bars.png`` (with truth);
* ``tracks_overlay.png``, the tracks of ``experiment.overlay_tracker`` on frame
  ``experiment.overlay_frame`` (the last frame when the sequence is shorter) of
  ``experiment.overlay_sequence``, or of the first sequence and tracker run when those
  are not (a recording); ``overlay_frame.tif`` holds that frame;
* with ``experiment.save_sequences=true``, ``sequence_<name>.tif`` and
  ``truth_<name>.csv`` of every generated sequence.
"""

from __future__ import annotations

import math
import time
import zlib
from dataclasses import replace
from typing import Any

import numpy as np
import pandas as pd
from omegaconf import OmegaConf
from scipy.optimize import linear_sum_assignment

from workbench.errors import ConfigError, InvalidImageError, require_range
from workbench.experiments.datasets import select_option
from workbench.io import write_stack
from workbench.io.results import RunOutput
from workbench.io.sequences import ImageSequence, SequenceFrames, open_sequence, write_sequence
from workbench.params import build, call
from workbench.synth import Camera, NoiseSpec, Optics
from workbench.synth.motion import drift_px_per_frame
from workbench.synth.sequence import SequenceSpec, synth_sequence
from workbench.tracking.detect import DetectorSpec, bead_template, detect, radius_mismatch
from workbench.tracking.figures import alpha_against_figure, metrics_bar_figure, tracks_overlay_figure
from workbench.tracking.linking import TrackerFailedError, TrackerSpec, link, reach_warning
from workbench.tracking.scores import score_tracks, track_statistics

METRIC_COLUMNS = [
    "sequence",
    "tracker",
    "alpha",
    "beta",
    "jsc",
    "jsc_theta",
    "rmse_px",
    "id_switches",
    "target_followed",
    "ms_per_frame",
    "n_tracks",
    "mean_track_frames",
    "median_speed_mm_s",
]


#: The detectors ``detection_metrics.csv`` compares (``experiment.detector_variants``), as
#: changes to the configured detector.
DETECTOR_VARIANTS: dict[str, dict[str, str]] = {
    "hough_raw": {"kind": "hough", "refine": "none"},
    "hough_centroid": {"kind": "hough", "refine": "centroid"},
    "hough_edges": {"kind": "hough", "refine": "edges"},
    "edges": {"kind": "edges", "refine": "none"},
    "zncc": {"kind": "zncc", "refine": "edges"},
}


def _synth_variants(cfg: Any) -> list[tuple[str, Any, list[str], float | None, float]]:
    """(name, merged dataset config, sweeps, snr_db, drop_detections) of every sequence."""
    seqs = cfg.experiment.sequences
    names = list(seqs.keys()) if seqs else [str(cfg.dataset.name)]
    only = list(cfg.experiment.only_sequences)
    unknown = [n for n in only if n not in names]
    if unknown:
        raise ConfigError(f"only_sequences names unknown sequence(s) {unknown}; known: {', '.join(names)}")
    out = []
    for name in names:
        if only and name not in only:
            continue
        over = OmegaConf.to_container(seqs[name], resolve=True) if seqs else {}
        over = dict(over or {})
        sweeps = [str(s) for s in over.pop("sweep", [])]
        snr = over.pop("snr_db", None)
        drop = float(over.pop("drop_detections", 0.0))
        if not 0.0 <= drop < 1.0:
            raise ConfigError(f"sequence {name!r}: drop_detections {drop} must lie in [0, 1)")
        base = OmegaConf.create(OmegaConf.to_container(cfg.dataset, resolve=True))
        OmegaConf.set_struct(base, True)
        try:
            merged = OmegaConf.merge(base, over)
        except Exception as exc:  # omegaconf's ConfigKeyError for a mistyped key
            raise ConfigError(f"sequence {name!r}: {str(exc).splitlines()[0]}") from exc
        out.append((name, merged, sweeps, None if snr is None else float(snr), drop))
    return out


def _generate(name: str, ds: Any, seed: int, noise: NoiseSpec) -> ImageSequence:
    # Streams keyed by the sequence's name, so a sequence is the same whichever others run beside it.
    key = zlib.crc32(name.encode("utf-8"))
    scene_seed = seed if ds.scene_seed is None else int(ds.scene_seed)
    return call(
        synth_sequence,
        ds,
        build(SequenceSpec, ds),
        rng=np.random.default_rng([scene_seed, 100, key]),
        noise=noise,
        noise_rng=np.random.default_rng([seed, 200, key]),
        optics=build(Optics, ds.optics),
        camera=build(Camera, ds.camera),
        name=name,
    )


def _given_calibration(ds: Any) -> tuple[float, float] | None:
    """``(dataset.pixel_um_x, dataset.pixel_um_y)``, or None when neither is given (the file's)."""
    x, y = ds.pixel_um_x, ds.pixel_um_y
    if x is None and y is None:
        return None
    if x is None or y is None:
        raise ConfigError("give both dataset.pixel_um_x and dataset.pixel_um_y (um/px), or neither")
    return float(x), float(y)


def _default_target(seq: ImageSequence, target: int | None) -> int | None:
    truth = seq.truth
    if truth is None or truth.empty:
        return None
    if target is not None:
        if int(target) not in set(truth["particle"]):
            raise ConfigError(f"target particle {target} is not in the truth of sequence {seq.name}")
        return int(target)
    first = truth[truth["frame"] == truth["frame"].min()]
    rows, cols = seq.shape
    d = np.hypot(first["x"] - (cols - 1) / 2.0, first["y"] - (rows - 1) / 2.0).to_numpy()
    return int(first["particle"].to_numpy()[int(np.argmin(d))])


def _detect_all(frames: np.ndarray | SequenceFrames, spec: DetectorSpec) -> tuple[pd.DataFrame, float]:
    """Detections of every frame (``frame`` from 1) and the seconds taken; one pass over the frames."""
    start = time.perf_counter()
    # The zncc detector learns its bead template from the strongest Hough beads of frame 1.
    template = bead_template(frames[0], spec) if spec.kind == "zncc" else None
    parts = [detect(f, spec, template=template).assign(frame=k + 1) for k, f in enumerate(frames)]
    elapsed = time.perf_counter() - start
    det = pd.concat(parts, ignore_index=True) if parts else pd.DataFrame(columns=["x", "y", "r", "frame"])
    return det[["frame", "x", "y", "r"]], elapsed


def _detection_scores(truth: pd.DataFrame, det: pd.DataFrame, eps_px: float) -> tuple[float, float, float]:
    """Localisation RMSE over one-to-one matches within eps, recall and precision."""
    sq, tp, n_truth, n_det = [], 0, len(truth), len(det)
    dets = {int(k): g for k, g in det.groupby("frame")}
    for frame, tg in truth.groupby("frame"):  # one assignment per frame
        dg = dets.get(int(frame))
        if dg is None:
            continue
        d = np.hypot(tg["x"].to_numpy()[:, None] - dg["x"].to_numpy()[None, :],
                     tg["y"].to_numpy()[:, None] - dg["y"].to_numpy()[None, :])  # fmt: skip
        cost = np.where(d < eps_px, d, 1e9)
        r, c = linear_sum_assignment(cost)
        ok = cost[r, c] < 1e9
        tp += int(ok.sum())
        sq.extend((d[r[ok], c[ok]] ** 2).tolist())
    rmse = float(np.sqrt(np.mean(sq))) if sq else math.nan
    return rmse, tp / n_truth if n_truth else math.nan, tp / n_det if n_det else math.nan


def run(cfg: Any, out: RunOutput) -> dict[str, Any]:
    """Run the comparison; see the module docstring for what is written."""
    exp = cfg.experiment
    trackers = {str(k): build(TrackerSpec, v) for k, v in exp.trackers.items()}
    only = list(exp.only)
    unknown = [t for t in only if t not in trackers]
    if unknown:
        raise ConfigError(f"experiment.only names unknown tracker(s) {unknown}; known: {', '.join(trackers)}")
    if only:
        trackers = {k: v for k, v in trackers.items() if k in only}
    if not trackers:
        raise ConfigError("no trackers selected; expected at least one in experiment.trackers")
    det_spec = build(DetectorSpec, exp.detector)
    eps = float(exp.eps_px)
    variants = list(exp.detector_variants)
    unknown = [v for v in variants if v not in DETECTOR_VARIANTS]
    if unknown:
        known = ", ".join(DETECTOR_VARIANTS)
        raise ConfigError(f"experiment.detector_variants names unknown detector(s) {unknown}; known: {known}")
    if int(exp.overlay_frame) < 1:
        raise ConfigError(
            f"experiment.overlay_frame {exp.overlay_frame} must be >= 1 (frames are numbered from 1)"
        )

    kind = cfg.dataset.kind
    seqs: list[tuple[ImageSequence, list[str], dict[str, Any], int | None]] = []
    if kind == "synth_sequence":
        base_noise = build(NoiseSpec, cfg.noise)
        for name, ds, sweeps, snr, drop in _synth_variants(cfg):
            noise = base_noise if snr is None else NoiseSpec(kind="snr", snr_db=snr, clip=base_noise.clip)
            seq = _generate(name, ds, int(cfg.seed), noise)
            pix = (float(ds.optics.pixel_um_x), float(ds.optics.pixel_um_y))
            params = {
                "n_frames": int(ds.n_frames),
                "n_beads": int(ds.n_beads),
                "n_pairs": int(ds.n_pairs),
                "n_clusters": int(ds.n_clusters),
                "drift_mm_s": float(ds.drift_mm_s),
                "drift_px_per_frame": math.hypot(
                    *drift_px_per_frame(float(ds.drift_mm_s), float(ds.drift_angle_deg), float(ds.dt_s), pix)
                ),
                "jitter_px": float(ds.jitter_px),
                "rotation_deg_per_frame": float(ds.rotation_deg_per_frame),
                "shear_per_frame": float(ds.shear_per_frame),
                "with_tips": bool(ds.with_tips),
                "drop_detections": drop,
            }
            seqs.append((seq, sweeps, params, _default_target(seq, ds.target)))
    elif kind == "tiff_sequence":
        ds = cfg.dataset
        if not ds.drift_mm_s >= 0.0:
            raise ConfigError(
                f"dataset.drift_mm_s = {ds.drift_mm_s} must be a speed >= 0 (mm/s; 0 checks nothing)"
            )
        seq = call(  # streamed: a recording of thousands of frames is never loaded whole
            open_sequence, ds, ds.path, pixel_um=_given_calibration(ds), select=select_option(ds.select)
        )
        if ds.bead_diameter_um is not None:  # the particles' size in px, for the detector check
            d_um = require_range(ds.bead_diameter_um, "dataset.bead_diameter_um")
            px = 0.5 * (seq.pixel_um[0] + seq.pixel_um[1])  # given, the file's, or the paper's
            seq = replace(seq, bead_diameter_px=(d_um[0] / px, d_um[1] / px))
        # the calibration and interval used (given, the file's or the paper's), for the record
        used = {
            "n_frames": seq.n_frames,
            "dt_s": seq.dt_s,
            "pixel_um_x": seq.pixel_um[0],
            "pixel_um_y": seq.pixel_um[1],
        }
        seqs.append((seq, [], used, _default_target(seq, ds.target)))
    else:
        raise ConfigError(
            f"dataset kind {kind!r} is not a sequence; expected synth_sequence or tiff_sequence"
        )

    overlay_choice = _overlay_choice(exp, [s.name for s, *_ in seqs], list(trackers))
    # the detector's sizes are px: say so where they do not fit the beads (another magnification)
    detector_notes = {}
    for seq, *_ in seqs:
        warning = radius_mismatch(det_spec, seq.bead_diameter_px)
        if warning:
            detector_notes[seq.name] = warning
            print(f"warning: sequence {seq.name}: {warning}")
    # the trackers' radii are px per frame: say which cannot follow the recording's expected drift
    tracker_notes: dict[str, list[str]] = {}
    if kind == "tiff_sequence":
        for seq, *_ in seqs:
            for tname, spec in trackers.items():
                warning = reach_warning(tname, spec, seq.pixel_um, seq.dt_s, cfg.dataset.drift_mm_s)
                if warning:
                    tracker_notes.setdefault(seq.name, []).append(warning)
                    print(f"warning: sequence {seq.name}: {warning}")
    track_tables: dict[str, list[pd.DataFrame]] = {name: [] for name in trackers}
    metric_rows, det_rows, seq_rows, truth_tables = [], [], [], []
    failures: list[dict[str, str]] = []
    stats: dict[str, dict[str, dict[str, int]]] = {}
    overlay = None
    for seq, sweeps, params, target in seqs:
        det_all, det_s = _detect_all(seq.frames, det_spec)
        det = det_all
        drop = float(params.get("drop_detections", 0.0))
        if drop > 0.0:  # the detector misses beads (faint, occluded, merged): seeded by the name
            rng = np.random.default_rng([int(cfg.seed), 300, zlib.crc32(seq.name.encode("utf-8"))])
            det = det_all[rng.random(len(det_all)) >= drop].reset_index(drop=True)
        snr = [s for s in seq.snr_db_frames if math.isfinite(s)]
        seq_rows.append(
            {
                "sequence": seq.name,
                "source": seq.source,
                **params,
                "sweeps": ";".join(sweeps),
                "target": target,
                "snr_db": float(np.mean(snr)) if snr else math.nan,
            }
        )
        if exp.save_sequences and kind == "synth_sequence":
            write_sequence(out.path(f"sequence_{seq.name}.tif"), seq.frames)
            out.write_csv(f"truth_{seq.name}.csv", seq.truth)
        if seq.truth is not None:
            truth_tables.append(seq.truth.assign(sequence=seq.name))
            for label in variants:
                spec = replace(det_spec, **DETECTOR_VARIANTS[label])
                try:
                    d, s = (det_all, det_s) if spec == det_spec else _detect_all(seq.frames, spec)
                except InvalidImageError:  # no bead in frame 1 to learn the zncc template from
                    d, s = det.iloc[0:0], math.nan
                rmse, recall, precision = _detection_scores(seq.truth, d, eps)
                det_rows.append(
                    {
                        "sequence": seq.name,
                        "detector": label,
                        "rmse_px": rmse,
                        "recall": recall,
                        "precision": precision,
                        "ms_per_frame": 1000.0 * s / seq.n_frames,
                    }
                )
        for tname, spec in trackers.items():
            start = time.perf_counter()
            try:
                tracks, st = link(det, spec, frames=seq.frames, n_frames=seq.n_frames)
            except TrackerFailedError as exc:
                failures.append({"sequence": seq.name, "tracker": tname, "error": str(exc)})
                metric_rows.append(
                    {"sequence": seq.name, "tracker": tname, **dict.fromkeys(METRIC_COLUMNS[2:])}
                )
                continue
            link_s = time.perf_counter() - start
            stats.setdefault(seq.name, {})[tname] = st
            track_tables[tname].append(tracks.assign(sequence=seq.name))
            row: dict[str, Any] = {"sequence": seq.name, "tracker": tname}
            if seq.truth is not None:
                sc = score_tracks(seq.truth, tracks, eps_px=eps, target=target)
                row.update(
                    alpha=sc.alpha,
                    beta=sc.beta,
                    jsc=sc.jsc,
                    jsc_theta=sc.jsc_theta,
                    rmse_px=sc.rmse_px,
                    id_switches=sc.id_switches,
                    target_followed=sc.target_followed,
                )
            row["ms_per_frame"] = 1000.0 * (det_s + link_s) / seq.n_frames
            row.update(track_statistics(tracks, seq.pixel_um, seq.dt_s))
            metric_rows.append(row)
            if (seq.name, tname) == overlay_choice:
                overlay = (seq, tname, tracks)

    metrics = pd.DataFrame(metric_rows, columns=METRIC_COLUMNS)
    sequences = pd.DataFrame(seq_rows)
    for tname, parts in track_tables.items():
        cols = ["frame", "particle", "x", "y", "sequence"]
        table = pd.concat(parts, ignore_index=True)[cols] if parts else pd.DataFrame(columns=cols)
        out.write_csv(f"tracks_{tname}.csv", table)
    out.write_csv("tracking_metrics.csv", metrics)
    out.write_csv("sequences.csv", sequences)
    if truth_tables:
        truth = pd.concat(truth_tables, ignore_index=True)
        out.write_csv("truth.csv", truth[["sequence", *[c for c in truth.columns if c != "sequence"]]])
    if det_rows:
        out.write_csv("detection_metrics.csv", pd.DataFrame(det_rows))
    _figures(out, metrics, sequences, overlay, exp, seqs)
    if exp.print_table:
        if kind == "tiff_sequence":  # how the recording was read (axes, scaling), before the scores
            for seq, *_ in seqs:
                for note in seq.notes:
                    print(f"sequence {seq.name}: {note}")
        _print_table(metrics)
    overlay_info = None
    if overlay is not None:
        overlay_info = {
            "sequence": overlay[0].name,
            "tracker": overlay[1],
            "frame": min(int(exp.overlay_frame), overlay[0].n_frames),
        }
    return {
        "overlay": overlay_info,
        "sequences": [s.name for s, *_ in seqs],
        "sequence_notes": {s.name: list(s.notes) for s, *_ in seqs},
        "recorded": kind == "tiff_sequence",
        "detector_notes": detector_notes,
        "tracker_notes": tracker_notes,
        "trackers": list(trackers),
        "snr_db_mean": {str(r["sequence"]): r["snr_db"] for r in seq_rows},
        "tracker_failures": failures,
        "linker_stats": stats,
    }


def _figures(out: RunOutput, metrics: pd.DataFrame, sequences: pd.DataFrame, overlay: Any, exp: Any,
             seqs: list) -> None:  # fmt: skip
    if overlay is not None:  # with or without truth: on a recording it is the one picture of the tracks
        seq, tname, tracks = overlay
        k = min(int(exp.overlay_frame), seq.n_frames)
        fig = tracks_overlay_figure(
            seq.frames[k - 1],
            tracks,
            frame_no=k,
            truth=seq.truth,
            title=f"{tname} on {seq.name}, frame {k}" + (" (rings: truth)" if seq.truth is not None else ""),
        )
        out.save_figure("tracks_overlay.png", fig)
        # The frame itself is stored so that the report can redraw the overlay from stored results.
        write_stack(out.path("overlay_frame.tif"), np.asarray(seq.frames[k - 1])[None])
    scored = metrics.dropna(subset=["alpha"])
    if scored.empty:
        return
    for sweep, x, xlabel in (
        ("drift", "drift_mm_s", "platform drift (mm/s)"),
        ("density", "n_beads", "beads per field of view"),
    ):
        if "sweeps" in sequences and x in sequences and sequences["sweeps"].str.contains(sweep).any():
            fig = alpha_against_figure(
                scored, sequences, x=x, sweep=sweep, xlabel=xlabel, title=f"Tracking accuracy against {sweep}"
            )
            out.save_figure(f"alpha_vs_{sweep}.png", fig)
    names = [s.name for s, *_ in seqs][:6]
    out.save_figure("alpha_jsc_bars.png", metrics_bar_figure(scored, names, title="Chenouard alpha and JSC"))


def _overlay_choice(exp: Any, sequences: list[str], trackers: list[str]) -> tuple[str, str] | None:
    """(sequence, tracker) of ``tracks_overlay.png``: the configured ones when they run, else the first.

    A recorded sequence has its own name, and ``experiment.only`` may leave out the
    configured tracker; the overlay then shows the first that runs rather than none.
    """
    if not sequences or not trackers:
        return None
    seq = exp.overlay_sequence if exp.overlay_sequence in sequences else sequences[0]
    tracker = exp.overlay_tracker if exp.overlay_tracker in trackers else trackers[0]
    return seq, tracker


def _print_table(metrics: pd.DataFrame) -> None:
    scored = metrics["alpha"].notna().any()
    cols = ["sequence", "tracker"]
    cols += (
        ["alpha", "jsc", "rmse_px", "id_switches"]
        if scored
        else ["n_tracks", "mean_track_frames", "median_speed_mm_s"]
    )
    table = metrics[[*cols, "ms_per_frame"]]
    print(table.to_string(index=False, float_format=lambda v: f"{v:.3f}", na_rep="-"))
