"""The peer trackers as they are: ``trackpy.link`` (with its predictors) and laptrack's LAP linking.

Each takes a checked detections table (``frame`` from 1, ``x``, ``y``; px) and returns
tracks ``frame, particle, x, y`` with particles numbered by first appearance (frame,
then row, then column), so the same input gives the same table. A peer that is not
installed raises :class:`~workbench.tracking.trackers.MissingPeerError`; one that fails
on the data, :class:`~workbench.tracking.trackers.TrackerFailedError` with its reason.
"""

from __future__ import annotations

import warnings

import numpy as np
import pandas as pd

from workbench.tracking.trackers import TRACK_COLUMNS, MissingPeerError, TrackerFailedError, TrackerSpec

__all__ = ["link_laptrack", "link_trackpy"]


def link_trackpy(det: pd.DataFrame, spec: TrackerSpec) -> pd.DataFrame:
    """Link detections with trackpy (its predictor, memory, adaptive stop and link strategy from ``spec``).

    Returns the tracks ``frame, particle, x, y`` (px), particles numbered by first frame,
    then row, then column; raises :class:`MissingPeerError` without trackpy and
    :class:`TrackerFailedError` when trackpy fails on the data.
    """
    try:
        import trackpy
    except ImportError as exc:
        raise MissingPeerError(
            "tracker 'trackpy' needs the trackpy package: pip install 'trackpy>=0.6,<0.8' "
            "(a dependency of the workbench: reinstalling it installs trackpy)"
        ) from exc
    trackpy.quiet()
    df = det[["frame", "x", "y"]].copy()
    if df.empty:
        return pd.DataFrame({c: [] for c in TRACK_COLUMNS})
    kwargs = {
        "memory": spec.trackpy_memory,
        "adaptive_stop": spec.trackpy_adaptive_stop,
        "adaptive_step": 0.9,
        # named, not trackpy's "auto": an installed numba would switch it to "hybrid"
        "link_strategy": spec.trackpy_link_strategy,
    }
    try:
        with warnings.catch_warnings():
            # trackpy 0.7 calls pandas APIs that pandas 3.1 deprecates (trackpy's code, not ours):
            # sort_values(inplace=True) in trackpy.utils and join(lsuffix=, rsuffix=) in trackpy.predict.
            warnings.filterwarnings(
                "ignore", message=r"The inplace keyword in DataFrame\.sort_values", module=r"trackpy\.utils"
            )
            warnings.filterwarnings(
                "ignore", message=r"The 'lsuffix' and 'rsuffix' keywords", module=r"trackpy\.predict"
            )
            if spec.trackpy_predictor == "none":
                linked = trackpy.link(df, spec.search_radius_px, **kwargs)
            elif spec.trackpy_predictor == "drift":
                linked = trackpy.predict.DriftPredict().link_df(df, spec.search_radius_px, **kwargs)
            else:
                linked = trackpy.predict.NearestVelocityPredict().link_df(df, spec.search_radius_px, **kwargs)
    except trackpy.SubnetOversizeException as exc:
        raise TrackerFailedError(f"trackpy could not link: {_first_line(exc)}") from exc
    except (ValueError, ArithmeticError, IndexError, KeyError) as exc:
        # trackpy's own failures on the data, e.g. DriftPredict's "data must be finite" once a
        # frame links no particle: the run records the reason and goes on with the other trackers
        raise TrackerFailedError(f"trackpy failed: {type(exc).__name__}: {_first_line(exc)}") from exc
    return _canonical(linked[["frame", "particle", "x", "y"]].copy())


def _first_line(exc: BaseException) -> str:
    text = str(exc).strip()
    return text.splitlines()[0] if text else "(no message)"


def _canonical(out: pd.DataFrame) -> pd.DataFrame:
    """Return a peer's tracks with particles numbered by first frame, then row, then column.

    trackpy numbers particles in the order its subnetwork solver meets them (sets hashed
    by address), laptrack in its graph's order: relabelled, the same input gives the
    same table.
    """
    out["frame"] = out["frame"].astype(np.int64)
    first = out.sort_values(["frame", "y", "x"], kind="stable").drop_duplicates("particle")
    relabel = {int(p): k for k, p in enumerate(first["particle"].to_numpy())}
    out["particle"] = out["particle"].map(relabel).astype(np.int64)
    return out.sort_values(["particle", "frame"], kind="stable").reset_index(drop=True)


def link_laptrack(det: pd.DataFrame, spec: TrackerSpec, n_frames: int) -> pd.DataFrame:
    """Link detections with laptrack over ``n_frames`` frames (its gap closing from ``spec``).

    Returns the tracks ``frame, particle, x, y`` (px), numbered as :func:`link_trackpy`
    numbers them; raises :class:`MissingPeerError` without laptrack.
    """
    try:
        from laptrack import LapTrack
    except ImportError as exc:
        raise MissingPeerError(
            "tracker 'laptrack' needs the laptrack package: pip install 'laptrack>=0.17,<0.18' "
            "(or the workbench's 'peers' extra)"
        ) from exc
    if det.empty:
        return pd.DataFrame({c: [] for c in TRACK_COLUMNS})
    n = max(n_frames, int(det["frame"].max()))
    frame_col = det["frame"].to_numpy()
    xy = det[["x", "y"]].to_numpy(dtype=np.float64)
    bounds = np.searchsorted(frame_col, np.arange(1, n + 2))
    coords = [xy[bounds[k] : bounds[k + 1]] for k in range(n)]  # frame k + 1; empty frames (0, 2)
    cutoff = float(spec.search_radius_px) ** 2  # squared Euclidean costs, laptrack's default metric
    gaps = int(spec.laptrack_gap_frames)
    tracker = LapTrack(
        cutoff=cutoff,
        gap_closing_cutoff=cutoff if gaps > 0 else False,
        gap_closing_max_frame_count=max(gaps, 1),
        splitting_cutoff=False,
        merging_cutoff=False,
    )
    try:
        tree = tracker.predict(coords)
    except (ValueError, ArithmeticError, IndexError, KeyError) as exc:
        raise TrackerFailedError(f"laptrack failed: {type(exc).__name__}: {_first_line(exc)}") from exc
    import networkx as nx  # laptrack's own dependency

    nodes = sorted(tree.nodes())  # (frame index from 0, detection index in that frame)
    particle = {}
    for pid, component in enumerate(nx.weakly_connected_components(tree)):
        for node in component:
            particle[node] = pid
    out = pd.DataFrame(
        {
            "frame": [f + 1 for f, _ in nodes],
            "particle": [particle[node] for node in nodes],
            "x": [coords[f][i, 0] for f, i in nodes],
            "y": [coords[f][i, 1] for f, i in nodes],
        }
    )
    return _canonical(out)
