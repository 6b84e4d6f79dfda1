"""``experiment=tracking_compare``: trackers x sequences, scored against the truth (Section 4).

For every sequence (the ``experiment.sequences`` variants of a generated
``synth_sequence``, or the one recorded ``tiff_sequence``), detect the beads
once (refined Hough by default), link them with every tracker on the same
detections and frames, and score each result by Chenouard et al. 2014
(eps = ``experiment.eps_px``). A recorded sequence is streamed
(:func:`~workbench.io.sequences.open_sequence`): each detector and the template
linker read it once through, a frame at a time, so memory does not grow with
its length. A recording is tracked as it is: ``dataset=tiff_sequence`` selects
``noise=none``, and noise asked for (``noise=paper_26db``) is added to its frames as
they are read, the same at every pass, and recorded (the sequence's notes, run.json's
``recorded_noise``). On a recording, a tracker whose search radius (px per frame)
cannot follow the motion gets a warning: the motion is ``dataset.drift_mm_s`` when
given, else the step measured on the detections
(:func:`~workbench.tracking.linking.measured_step_px`, run.json's ``measured_step_px``).

A recording's calibration and interval are the options' (``dataset.pixel_um_x/y``,
``dataset.dt_s``) or the file's, never a default camera's: one printed line and run.json's
``calibration`` (``pixel_um``, ``pixel_um_source``, ``dt_s``, ``dt_s_source``, as
``experiment=track`` writes it) say where each came from, or which options give them.
Without them the speeds in mm/s stay empty (``median_speed_px_frame`` is there always),
the beads' size in um is not checked against the detector's px, and a
``dataset.drift_mm_s`` is refused (no px per frame without them). A colour recording
converted to grey gets one ``warning:`` line. Writes:

* ``tracks_<tracker>.csv``: frame, particle, x, y (px, frames from 1), then the
  sequence the track belongs to (last, so the first four columns are DESIGN.md's);
* ``tracking_metrics.csv``: sequence, tracker, alpha, beta, jsc, jsc_theta,
  rmse_px, id_switches, target_followed (empty without truth), ms_per_frame
  (detection + linking; for a recording also the reading of its frames, about
  0.1 ms a frame from a TIFF), then n_tracks, mean_track_frames, median_speed_mm_s (empty
  without the calibration and the interval) and median_speed_px_frame (truth-free:
  :func:`~workbench.tracking.scores.track_statistics`; 0 tracks is a result),
  and ``error``: empty, or why the tracker failed (a peer's own error, e.g. trackpy's drift
  predictor on a frame that links nothing), its other values then empty while the other
  trackers' results are written;
* ``detection_counts.csv``: sequence, frame, n_detections (0 included); frames without a
  detection are also said on one line (``warning: sequence S: the detector found no
  particle in frame(s) 2-3 (2 of 5 frames)``) and kept in run.json's ``detector_notes``;
* ``truth.csv`` (synthetic or given truth), ``sequences.csv`` (the parameters
  of each sequence and its measured SNR, Eq. 8; for a recording, its frames; then the
  calibration and interval it was tracked with, pixel_um_x, pixel_um_y, dt_s (empty when
  unknown), pixel_um_source and dt_s_source; then n_detections and
  frames_without_detections);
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
from typing import Any, cast

import numpy as np
import pandas as pd
from omegaconf import OmegaConf
from scipy.optimize import linear_sum_assignment

from workbench.errors import ConfigError, InvalidImageError, require_range
from workbench.experiments.datasets import (
    SequenceSource,
    SynthSequenceSource,
    TiffSequenceSource,
    dataset_source,
    recorded_noise,
    require,
)
from workbench.io import write_stack
from workbench.io.results import RunOutput
from workbench.io.sequences import (
    ImageSequence,
    SequenceFrames,
    write_sequence,
)
from workbench.params import make
from workbench.progress import Bar, progress_bar
from workbench.synth import NoiseSpec, apply_noise
from workbench.synth.motion import drift_px_per_frame
from workbench.tracking.detect import (
    POOLS,
    DetectorSpec,
    bead_template,
    detect_frames,
    joined_by_frame,
    radius_mismatch,
    worker_count,
)
from workbench.tracking.figures import alpha_against_figure, metrics_bar_figure, tracks_overlay_figure
from workbench.tracking.linking import (
    TrackerFailedError,
    measured_step_px,
    reach_warning,
    run_tracker,
)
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
    "median_speed_px_frame",
    "error",
]

#: The detectors ``detection_metrics.csv`` compares (``experiment.detector_variants``), as
#: changes to the configured detector.
DETECTOR_VARIANTS: dict[str, dict[str, Any]] = {
    "hough_raw": {"kind": "hough", "refine": "none"},
    "hough_centroid": {"kind": "hough", "refine": "centroid"},
    "hough_edges": {"kind": "hough", "refine": "edges"},
    "edges": {"kind": "edges", "refine": "none"},
    "zncc": {"kind": "zncc", "refine": "edges"},
}


def _synth_variants(
    cfg: Any, source: SynthSequenceSource
) -> list[tuple[str, SynthSequenceSource, list[str], float | None, float]]:
    """(name, the dataset with the sequence's changes, sweeps, snr_db, drop_detections) of every sequence."""
    seqs = cfg.experiment.sequences
    names = list(seqs.keys()) if seqs else [source.name]
    only = list(cfg.experiment.only_sequences)
    unknown = [n for n in only if n not in names]
    if unknown:
        raise ConfigError(f"only_sequences names unknown sequence(s) {unknown}; known: {', '.join(names)}")
    out = []
    for name in names:
        if only and name not in only:
            continue
        container = OmegaConf.to_container(seqs[name], resolve=True) if seqs else {}
        over: dict[str, Any] = (
            {str(k): v for k, v in container.items()} if isinstance(container, dict) else {}
        )
        sweeps = [str(s) for s in over.pop("sweep", [])]
        snr = over.pop("snr_db", None)
        drop = float(over.pop("drop_detections", 0.0))
        if not 0.0 <= drop < 1.0:
            raise ConfigError(f"sequence {name!r}: drop_detections {drop} must lie in [0, 1)")
        out.append((name, source.variant(name, over), sweeps, None if snr is None else float(snr), drop))
    return out


def recording_lines(seq: ImageSequence, label: str = "") -> list[str]:
    """Return what is printed on opening a sequence: its calibration line, and a colour conversion's warning.

    ``label`` names the sequence in the lines (``"sequence rec"``; empty: the calibration
    line alone, the warning by the sequence's name).
    """
    lines = [f"{label}: {seq.calibration.line()}" if label else seq.calibration.line()]
    colour = [n for n in seq.notes if n.startswith("RGB converted to grey")]
    if colour:
        how = "OpenCV COLOR_BGR2GRAY" if "OpenCV" in colour[0] else "Rec. 709 luma, skimage.color.rgb2gray"
        lines.append(
            f"warning: {label or seq.name}: RGB frames converted to grey on reading ({how}); "
            "the particles are tracked on that grey image"
        )
    return lines


def calibration_record(seqs: list[ImageSequence]) -> dict[str, Any]:
    """run.json's ``calibration``: the sequences' one calibration, or each sequence's when they differ."""
    records = {s.name: s.calibration.record() for s in seqs}
    distinct = {repr(r) for r in records.values()}
    return next(iter(records.values())) if len(distinct) == 1 else records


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


def experiment_workers(exp: Any) -> int:
    """Return ``experiment.workers``, the frames detected at once (1 when the key is absent).

    Raises
    ------
    ConfigError
        A value neither a whole number >= 1 nor -1, naming the key.
    """
    workers = exp.get("workers", 1)
    try:
        worker_count(workers)
    except ConfigError:
        raise ConfigError(
            f"experiment.workers {workers!r} must be a whole number >= 1 (frames detected at once), "
            "or -1 for one per core"
        ) from None
    return int(workers)


def experiment_pool(exp: Any) -> str:
    """Return ``experiment.pool``, where workers detect: ``"threads"`` (when absent) or ``"processes"``.

    Raises
    ------
    ConfigError
        Any other value, naming the key.
    """
    pool = exp.get("pool", "threads")
    if pool not in POOLS:
        raise ConfigError(f"experiment.pool {pool!r} must be one of {POOLS} (where workers detect frames)")
    return str(pool)


def detect_all(
    frames: np.ndarray | SequenceFrames,
    spec: DetectorSpec,
    bar: Bar | None = None,
    workers: int = 1,
    pool: str = "threads",
) -> tuple[pd.DataFrame, float]:
    """Return the detections of every frame and the seconds taken; one pass over the frames.

    Parameters
    ----------
    frames : ndarray, shape (n, H, W), or SequenceFrames
        The sequence, read once through.
    spec : DetectorSpec
        The detector (not ``"auto"``: resolved before); ``zncc`` learns its template from
        the strongest Hough beads of frame 1.
    bar : Bar, optional
        A progress bar whose open step the pass moves frame by frame as frames are detected
        (:meth:`workbench.progress.Bar.within`).
    workers : int
        Frames detected at once (``experiment.workers``; -1: one per core); the
        detections are the same whatever it is
        (:func:`~workbench.tracking.detect.detect_frames`).
    pool : {"threads", "processes"}
        Where the workers detect (``experiment.pool``).

    Returns
    -------
    (DataFrame, float)
        Columns ``frame`` (from 1), ``x``, ``y``, ``r`` (px), and the seconds the pass took.
    """
    start = time.perf_counter()
    # The zncc detector learns its bead template from the strongest Hough beads of frame 1.
    template = bead_template(frames[0], spec) if spec.kind == "zncc" else None
    tables = detect_frames(frames, spec, template=template, workers=workers, pool=pool)
    parts = list(tables if bar is None else bar.within(tables, len(frames)))
    elapsed = time.perf_counter() - start
    det = joined_by_frame(parts) if parts else pd.DataFrame(columns=["x", "y", "r", "frame"])
    return det[["frame", "x", "y", "r"]], elapsed


def _detection_scores(truth: pd.DataFrame, det: pd.DataFrame, eps_px: float) -> tuple[float, float, float]:
    """Localisation RMSE over one-to-one matches within eps, recall and precision."""
    sq, tp, n_truth, n_det = [], 0, len(truth), len(det)
    dets = {int(cast("int", k)): g for k, g in det.groupby("frame")}
    for frame, tg in truth.groupby("frame"):  # one assignment per frame
        dg = dets.get(int(cast("int", frame)))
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


def frame_ranges(frames: Any) -> str:
    """Frame numbers as ranges, ``"3-7, 12"`` (sorted, each once).

    Examples
    --------
    >>> frame_ranges([12, 3, 4, 5, 6, 7])
    '3-7, 12'
    """
    values = sorted({int(f) for f in frames})
    parts: list[str] = []
    start = prev = None
    for f in [*values, None]:
        if start is not None and (f is None or prev is None or f != prev + 1):
            parts.append(str(start) if start == prev else f"{start}-{prev}")
            start = None
        if f is not None and start is None:
            start = f
        prev = f
    return ", ".join(parts)


def _empty_frames_note(det: pd.DataFrame, n_frames: int) -> tuple[pd.Series, str | None]:
    """Return the detections per frame (0 included) and, when some frames hold none, the line that says so."""
    counts = det.groupby("frame").size().reindex(range(1, n_frames + 1), fill_value=0).astype(np.int64)
    empty = counts.index[counts.to_numpy() == 0]
    if empty.size == 0:
        return counts, None
    if empty.size == n_frames:
        return counts, f"the detector found no particle in any of the {n_frames} frames (0 detections)"
    return counts, (
        f"the detector found no particle in frame(s) {frame_ranges(empty)} "
        f"({empty.size} of {n_frames} frames)"
    )


def _noised_frames(
    frames: SequenceFrames, spec: NoiseSpec, seed: int, name: str, snr: dict[int, float]
) -> SequenceFrames:
    """Return a recording's frames with noise added as they are read: the same noise at every pass.

    Frame k's noise comes from its own stream (``seed``, the sequence's name, k), so the
    detectors and the template linker, which read the recording more than once, see the
    same noisy frames; each frame's SNR (Eq. 8) goes into ``snr`` (frame number from 1).
    """
    key = zlib.crc32(name.encode("utf-8"))

    def noised_pass():
        for k, frame in enumerate(frames, start=1):
            noisy, frame_snr = apply_noise(frame[None], spec, np.random.default_rng([seed, 400, key, k]))
            snr[k] = float(frame_snr[0])
            yield noisy[0]

    return SequenceFrames(noised_pass, frames.n_frames, frames.frame_shape, frames.dtype, frames.source)


def run(cfg: Any, out: RunOutput) -> dict[str, Any]:
    """Run the comparison; see the module docstring for what is written."""
    exp = cfg.experiment
    trackers = {str(k): make(v, f"experiment.trackers.{k}") for k, v in exp.trackers.items()}
    only = list(exp.only)
    unknown = [t for t in only if t not in trackers]
    if unknown:
        raise ConfigError(f"experiment.only names unknown tracker(s) {unknown}; known: {', '.join(trackers)}")
    if only:
        trackers = {k: v for k, v in trackers.items() if k in only}
    if not trackers:
        raise ConfigError("no trackers selected; expected at least one in experiment.trackers")
    det_spec = make(exp.detector, "experiment.detector")
    workers, pool = experiment_workers(exp), experiment_pool(exp)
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

    source = require(dataset_source(cfg.dataset), SequenceSource, "a sequence")
    recording = source if isinstance(source, TiffSequenceSource) else None
    seqs: list[tuple[ImageSequence, list[str], dict[str, Any], int | None]] = []
    added: dict[str, Any] | None = None
    noise_snr: dict[int, float] = {}  # per frame, when noise is added to a recording
    if isinstance(source, SynthSequenceSource):
        base_noise = make(cfg.noise, "noise")
        for name, ds, sweeps, snr, drop in _synth_variants(cfg, source):
            noise = base_noise if snr is None else NoiseSpec(kind="snr", snr_db=snr, clip=base_noise.clip)
            seq = ds.sequence(int(cfg.seed), noise, name)
            spec = ds.spec
            pix = (float(ds.optics.pixel_um_x), float(ds.optics.pixel_um_y))
            params = {
                "n_frames": int(spec.n_frames),
                "n_beads": int(spec.n_beads),
                "n_pairs": int(spec.n_pairs),
                "n_clusters": int(spec.n_clusters),
                "drift_mm_s": float(spec.drift_mm_s),
                "drift_px_per_frame": math.hypot(
                    *drift_px_per_frame(
                        float(spec.drift_mm_s), float(spec.drift_angle_deg), float(spec.dt_s), pix
                    )
                ),
                "jitter_px": float(spec.jitter_px),
                "rotation_deg_per_frame": float(spec.rotation_deg_per_frame),
                "shear_per_frame": float(spec.shear_per_frame),
                "with_tips": bool(spec.with_tips),
                "drop_detections": drop,
                **_calibration_columns(seq),
            }
            seqs.append((seq, sweeps, params, _default_target(seq, ds.target)))
    elif recording is not None:
        if recording.drift_mm_s is not None and not recording.drift_mm_s >= 0.0:
            raise ConfigError(
                f"dataset.drift_mm_s = {recording.drift_mm_s} must be a speed >= 0 (mm/s; 0 checks nothing)"
            )
        # streamed: a recording of thousands of frames is never loaded whole
        seq = recording.sequence(int(cfg.seed), make(cfg.noise, "noise"))
        if recording.drift_mm_s:  # a speed in mm/s is px a frame only with the calibration and the interval:
            for tname, spec in trackers.items():  # refused here, before any output, without them
                reach_warning(tname, spec, seq.pixel_um, seq.dt_s, float(recording.drift_mm_s))
        if recording.bead_diameter_um is not None:  # the particles' size in px, for the detector check
            d_um = require_range(recording.bead_diameter_um, "dataset.bead_diameter_um")
            if seq.pixel_um is not None:
                px = 0.5 * (seq.pixel_um[0] + seq.pixel_um[1])  # given or the file's
                seq = replace(seq, bead_diameter_px=(d_um[0] / px, d_um[1] / px))
            else:
                note = "dataset.bead_diameter_um not checked against the detector's px sizes: no calibration"
                seq = replace(seq, notes=(*seq.notes, note))
        for line in recording_lines(seq, f"sequence {seq.name}"):
            print(line)
        # the calibration and interval used (given, the file's, or none), for the record
        used = {"n_frames": seq.n_frames, **_calibration_columns(seq)}
        added = recorded_noise(recording, make(cfg.noise, "noise"))
        if added is not None:  # noise on the user's own recording: an explicit choice, recorded
            assert isinstance(seq.frames, SequenceFrames), "a recording is read as SequenceFrames"
            seq = replace(
                seq,
                frames=_noised_frames(
                    seq.frames, make(cfg.noise, "noise"), int(cfg.seed), seq.name, noise_snr
                ),
                notes=(*seq.notes, added["note"]),
            )
            print(f"sequence {seq.name}: {added['note']}")
        seqs.append((seq, [], used, _default_target(seq, recording.target)))

    overlay_choice = _overlay_choice(exp, [s.name for s, *_ in seqs], list(trackers))
    # the detector's sizes are px: say so where they do not fit the beads (another magnification)
    detector_notes = {}
    for seq, *_ in seqs:
        warning = radius_mismatch(det_spec, seq.bead_diameter_px)
        if warning:
            detector_notes[seq.name] = warning
            print(f"warning: sequence {seq.name}: {warning}")
    tracker_notes: dict[str, list[str]] = {}
    count_tables: list[pd.DataFrame] = []
    measured: dict[str, float | None] = {}
    track_tables: dict[str, list[pd.DataFrame]] = {name: [] for name in trackers}
    metric_rows, det_rows, seq_rows, truth_tables = [], [], [], []
    failures: list[dict[str, str]] = []
    stats: dict[str, dict[str, dict[str, int]]] = {}
    overlay = None
    # the bar's steps: each sequence's detection, its detector comparison (with truth), its trackers
    steps = sum(1 + len(trackers) + (len(variants) if s.truth is not None else 0) for s, *_ in seqs)
    with progress_bar(steps, "tracking_compare", bool(cfg.get("progress", True))) as bar:
        for seq, sweeps, params, target in seqs:
            bar.step(f"{seq.name}: detecting")
            det_all, det_s = detect_all(seq.frames, det_spec, bar, workers, pool)
            det = det_all
            # frames without a detection are a result: counted (0 included), said on one line
            counts, empty_note = _empty_frames_note(det_all, seq.n_frames)
            count_tables.append(
                pd.DataFrame({"sequence": seq.name, "frame": counts.index, "n_detections": counts.to_numpy()})
            )
            if empty_note:
                previous = detector_notes.get(seq.name)
                detector_notes[seq.name] = empty_note if previous is None else f"{previous}; {empty_note}"
                print(f"warning: sequence {seq.name}: {empty_note}")
            if recording is not None:
                # the trackers' radii are px per frame: say which cannot follow the recording's motion, the
                # speed given (dataset.drift_mm_s) or else the step measured on its detections
                drift = recording.drift_mm_s
                step = measured_step_px(det_all)
                measured[seq.name] = step
                for tname, spec in trackers.items():
                    warning = reach_warning(
                        tname,
                        spec,
                        seq.pixel_um,
                        seq.dt_s,
                        None if drift is None else float(drift),
                        measured_px=step,
                        frame_px=max(seq.shape),
                    )
                    if warning:
                        tracker_notes.setdefault(seq.name, []).append(warning)
                        print(f"warning: sequence {seq.name}: {warning}")
            drop = float(params.get("drop_detections", 0.0))
            if drop > 0.0:  # the detector misses beads (faint, occluded, merged): seeded by the name
                rng = np.random.default_rng([int(cfg.seed), 300, zlib.crc32(seq.name.encode("utf-8"))])
                det = det_all[rng.random(len(det_all)) >= drop].reset_index(drop=True)
            snr_values = [s for s in (*seq.snr_db_frames, *noise_snr.values()) if math.isfinite(s)]
            seq_rows.append(
                {
                    "sequence": seq.name,
                    "source": seq.source,
                    **params,
                    "sweeps": ";".join(sweeps),
                    "target": target,
                    "snr_db": float(np.mean(snr_values)) if snr_values else math.nan,
                    "n_detections": int(counts.sum()),
                    "frames_without_detections": int((counts == 0).sum()),
                }
            )
            if exp.save_sequences and not source.recorded and seq.truth is not None:
                write_sequence(out.path(f"sequence_{seq.name}.tif"), seq.frames)
                out.write_csv(f"truth_{seq.name}.csv", seq.truth)
            if seq.truth is not None:
                truth_tables.append(seq.truth.assign(sequence=seq.name))
                for label in variants:
                    variant = replace(det_spec, **DETECTOR_VARIANTS[label])
                    bar.step(f"{seq.name}: detector {label}")
                    try:
                        d, s = (
                            (det_all, det_s)
                            if variant == det_spec
                            else detect_all(seq.frames, variant, bar, workers, pool)
                        )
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
                bar.step(f"{seq.name}: {tname}")
                start = time.perf_counter()
                try:
                    tracks, st = run_tracker(det, spec, frames=seq.frames, n_frames=seq.n_frames)
                except TrackerFailedError as exc:  # recorded in its row; the other trackers go on
                    failures.append({"sequence": seq.name, "tracker": tname, "error": str(exc)})
                    metric_rows.append(
                        {
                            "sequence": seq.name,
                            "tracker": tname,
                            **dict.fromkeys(METRIC_COLUMNS[2:]),
                            "error": str(exc),
                        }
                    )
                    print(f"warning: sequence {seq.name}: tracker {tname} failed: {exc}")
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
                row["error"] = ""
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
    out.write_csv("detection_counts.csv", pd.concat(count_tables, ignore_index=True))
    if truth_tables:
        truth = pd.concat(truth_tables, ignore_index=True)
        out.write_csv("truth.csv", truth[["sequence", *[c for c in truth.columns if c != "sequence"]]])
    if det_rows:
        out.write_csv("detection_metrics.csv", pd.DataFrame(det_rows))
    _figures(out, metrics, sequences, overlay, exp, seqs)
    if exp.print_table:
        if source.recorded:  # how the recording was read (axes, scaling), before the scores
            for seq, *_ in seqs:
                for note in seq.notes:
                    if not _said_on_opening(note):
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
        "recorded": source.recorded,
        "detector_notes": detector_notes,
        "tracker_notes": tracker_notes,
        "trackers": list(trackers),
        "snr_db_mean": {str(r["sequence"]): r["snr_db"] for r in seq_rows},
        "tracker_failures": failures,
        "linker_stats": stats,
        "frames_without_detections": {str(r["sequence"]): r["frames_without_detections"] for r in seq_rows},
        "measured_step_px": measured,
        "recorded_noise": added,
        "calibration": calibration_record([s for s, *_ in seqs]),
    }


def _calibration_columns(seq: ImageSequence) -> dict[str, Any]:
    """sequences.csv's calibration columns: the values (NaN when unknown) and where they came from."""
    cal = seq.calibration
    return {
        "pixel_um_x": cal.pixel_um[0] if cal.pixel_um is not None else math.nan,
        "pixel_um_y": cal.pixel_um[1] if cal.pixel_um is not None else math.nan,
        "dt_s": cal.dt_s if cal.dt_s is not None else math.nan,
        "pixel_um_source": cal.pixel_um_source or "",
        "dt_s_source": cal.dt_s_source or "",
    }


def _said_on_opening(note: str) -> bool:
    """Return whether :func:`recording_lines` already printed a note (calibration, colour conversion)."""
    return note.startswith("RGB converted to grey") or (
        note.startswith(("calibration ", "frame interval ")) and "from the file's metadata" in note
    )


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
    # a speed in mm/s needs the calibration and the interval; without them, px a frame
    speed = "median_speed_mm_s" if metrics["median_speed_mm_s"].notna().any() else "median_speed_px_frame"
    cols += ["alpha", "jsc", "rmse_px", "id_switches"] if scored else ["n_tracks", "mean_track_frames", speed]
    table = metrics[[*cols, "ms_per_frame"]]
    print(table.to_string(index=False, float_format=lambda v: f"{v:.3f}", na_rep="-"))
