"""``experiment=track_long``: a recording longer than memory, tracked in chunks of time; its tracks.

A recording of tens of thousands of frames, read from its file a chunk at a time
(``experiment.chunk_frames`` frames, each chunk detected and linked from
``experiment.overlap_frames`` frames before it; :func:`~workbench.tracking.chunks.track_in_chunks`),
in this process, on a local process pool (``experiment.backend=process``) or on a Ray
cluster (``experiment.backend=ray``, the ``ray`` extra), ``experiment.workers`` chunks at
a time. The chunks are joined exactly: ``tracks.csv`` is the one pass's. Memory stays
flat with the recording's length: no table of the whole recording is held.

``experiment=track`` does more with a recording (the MSD, the drift, the overlay movie),
from every track held in memory at once; this experiment writes what streams: the
tracks, chunk by chunk, and the features per frame. The detector is chosen as
``experiment=track`` chooses it (``detector=auto``: size and polarity from the first
frames); the linker too, from the displacements of the first frames
(:func:`~workbench.tracking.motion.choose_linker`: ``experiment.linker``,
``memory_frames``, ``reach_sigmas``), unless a tracker is given whole
(``+tracker@experiment.tracker=trackpy``). The units are the recording's own, as
``experiment=track`` says. Writes:

* ``tracks.csv``: frame (from 1), particle, x, y (px), x_um, y_um (empty without a
  calibration), sorted by frame then particle (``experiment=track``'s is by particle);
* ``features.csv``: frame, n_features;
* ``run.json``: the detector, the linker and why, the chunks, the reruns of a chunk
  whose overlap was too short to join, and the throughput (``chunks``: frames/s, per
  worker, and the tasks' own frames/s).
"""

from __future__ import annotations

from typing import Any

import pandas as pd

from workbench.errors import ConfigError
from workbench.experiments.datasets import SequenceSource, dataset_source, require
from workbench.experiments.tracking_compare import recording_lines
from workbench.io.results import RunOutput
from workbench.params import build, make
from workbench.progress import progress_bar
from workbench.tracking.chunks import ChunkSpec, backend_problem, track_in_chunks
from workbench.tracking.detect import detect
from workbench.tracking.linking import TrackerSpec
from workbench.tracking.motion import TrackSpec, choose_linker, measure_displacements
from workbench.tracking.spots import resolve

#: Frames the linker's choice measures the motion on (:func:`measure_displacements`'s pairs + 1).
CHOICE_FRAMES = 11


def run(cfg: Any, out: RunOutput) -> dict[str, Any]:
    """Track one long recording in chunks; see the module docstring for what is written."""
    exp = cfg.experiment
    chunks = build(ChunkSpec, exp, "experiment")
    problem = backend_problem(chunks)
    if problem:
        raise ConfigError(f"experiment.{problem}")
    track_spec = TrackSpec(
        linker=str(exp.linker), memory_frames=int(exp.memory_frames), reach_sigmas=float(exp.reach_sigmas)
    )
    given: TrackerSpec | None = make(exp.tracker, "experiment.tracker") if exp.get("tracker") else None
    source = require(dataset_source(cfg.dataset), SequenceSource, "a sequence")
    seq = source.sequence(int(cfg.seed), make(cfg.noise, "noise"))
    notes = list(seq.notes)
    for line in recording_lines(seq):
        print(line)
    det_spec = make(exp.detector, "experiment.detector").in_px(seq.pixel_um)
    det_spec, chosen = resolve(det_spec, seq.frames)
    if chosen:
        notes.append(chosen)
        print(chosen)
    if given is None:
        n = min(CHOICE_FRAMES, seq.n_frames)
        first = pd.concat(
            [detect(seq.frames[k], det_spec).assign(frame=k + 1) for k in range(n)], ignore_index=True
        )
        tracker, why = choose_linker(measure_displacements(first), track_spec)
    else:
        tracker, why = given, f"uses {given.kind} as given (experiment.tracker)"
    notes.append(why)
    print(why)
    with progress_bar(seq.n_frames, f"track_long {seq.name}: frames", bool(cfg.get("progress", True))) as bar:
        done = track_in_chunks(
            seq.frames,
            det_spec,
            tracker,
            chunks,
            out=out.path("tracks.csv"),
            pixel_um=seq.pixel_um,
            bar=bar,
            echo=print,
        )
    notes.extend(done.notes)
    counts = done.features_per_frame
    out.write_csv("features.csv", pd.DataFrame({"frame": range(1, seq.n_frames + 1), "n_features": counts}))
    record = done.record()
    print(
        f"{seq.name}: {seq.n_frames} frames in {done.chunks} chunks ({chunks.backend}, {chunks.workers} "
        f"worker(s), linking {done.linking}), {done.n_tracks} tracks; {record['frames_per_s']:.1f} frames/s, "
        f"{record['frames_per_s_per_worker']:.1f} per worker"
    )
    return {
        "sequence": seq.name,
        "source": seq.source,
        "n_frames": seq.n_frames,
        "calibration": seq.calibration.record(),
        "detector": {
            "kind": det_spec.kind,
            "polarity": det_spec.polarity,
            "radius_px": list(det_spec.radius_px),
        },
        "detector_choice": chosen,
        "linker": {
            "kind": tracker.kind,
            "search_radius_px": tracker.search_radius_px,
            "memory_frames": {"trackpy": tracker.trackpy_memory, "lap": tracker.lap_memory_frames}.get(
                tracker.kind
            ),
        },
        "linker_choice": why,
        "n_tracks": done.n_tracks,
        "n_rows": done.n_rows,
        "chunks": record,
        "sequence_notes": notes,
    }
