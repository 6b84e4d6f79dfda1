"""The frame-to-frame linking engine of ``nearest``, ``pcss`` and ``enhanced_pcss``.

One pass over the frames: each frame pair is assigned one-to-one (nearest neighbour on
distances, or PCSS on the similarity of the particles' neighbour patterns, Eqs. 10-11);
the tracks PCSS cannot place fall back to the nearest free detection around the
position predicted by the accepted matches' flow, or, for ``enhanced_pcss``, to ZNCC
template matching there (Eqs. 12-13, Figure 10). :func:`link_frame_to_frame` runs it on
a detections table, :func:`link_as_detected` on each frame's detections as they come.
"""

from __future__ import annotations

import itertools
from collections.abc import Iterable
from dataclasses import dataclass, field

import numpy as np
import pandas as pd
from numpy.typing import ArrayLike
from scipy.optimize import linear_sum_assignment
from scipy.spatial import cKDTree

from workbench.errors import ConfigError, InvalidImageError
from workbench.imaging import as_float_image, as_float_stack
from workbench.io.sequences import SequenceFrames
from workbench.tracking.detect import refine_centres
from workbench.tracking.pcss import FramePatterns, frame_patterns, similarity_above
from workbench.tracking.template import Match, match_template
from workbench.tracking.trackers import TRACK_COLUMNS, TrackerSpec

__all__ = ["FRAME_TO_FRAME_KINDS", "as_frames", "link_as_detected", "link_frame_to_frame"]

#: The trackers this engine runs.
FRAME_TO_FRAME_KINDS = ("nearest", "pcss", "enhanced_pcss")
_BIG = 1e9


def _assign(cost: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """One-to-one pairs of a cost matrix with ``_BIG`` for forbidden pairs."""
    if cost.size == 0:
        return np.zeros(0, np.int64), np.zeros(0, np.int64)
    rows, cols = linear_sum_assignment(cost)
    keep = cost[rows, cols] < _BIG / 2
    return rows[keep], cols[keep]


@dataclass
class _Tracks:
    """Active tracks of the frame-to-frame engine."""

    ids: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int64))
    pos: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    vel: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    # One template (or None) per track, an object array so tracks are kept by one mask.
    templates: np.ndarray = field(default_factory=lambda: np.zeros(0, object))
    offsets: np.ndarray = field(
        default_factory=lambda: np.zeros((0, 2))
    )  # bead centre minus template centre (px)
    next_id: int = 0


def as_frames(frames: ArrayLike | SequenceFrames) -> np.ndarray | SequenceFrames:
    """Return the frames as a (n, H, W) array: integer and bool stacks as given, others float64 in [0, 1].

    Integer frames are converted only where the linker reads pixels (templates,
    search windows), each window by the rule of :func:`~workbench.imaging.as_float_image`,
    so a long uint8 sequence is never copied to float64 as a whole. A recording opened
    to stream (:class:`~workbench.io.sequences.SequenceFrames`, already on [0, 1] or
    integer, checked as it is read) is read frame by frame as the linker moves on.
    """
    if isinstance(frames, SequenceFrames):
        return frames
    arr = frames if isinstance(frames, np.ndarray) else None
    if (
        arr is not None
        and arr.ndim == 3
        and arr.size
        and (arr.dtype == np.bool_ or np.issubdtype(arr.dtype, np.integer))
    ):
        return arr
    return as_float_stack(frames, min_frames=1, name="frames")


def _cut_template(frame: np.ndarray, x: float, y: float, half: int) -> tuple[np.ndarray | None, np.ndarray]:
    cx, cy = round(x), round(y)
    rows, cols = frame.shape
    if cx - half < 0 or cy - half < 0 or cx + half >= cols or cy + half >= rows:
        return None, np.zeros(2)
    window = as_float_image(frame[cy - half : cy + half + 1, cx - half : cx + half + 1], name="frame")
    return window.copy(), np.array([x - cx, y - cy])


def _match_near(frame: np.ndarray, tmpl: np.ndarray, levels: int, x: float, y: float, radius: float) -> Match:
    """:func:`match_template` with ``search=(x, y, radius)`` on the frame, reading only the search window.

    The window (the placements the search allows, plus 1 px) is cut and converted
    alone, and the match moved back to frame coordinates: the same search as on
    the whole frame, without converting or checking the whole frame per track.

    Raises
    ------
    InvalidImageError
        When the search window holds no placement of the template inside the frame.
    """
    h, w = tmpl.shape
    rows, cols = frame.shape
    cx_off, cy_off = (w - 1) / 2.0, (h - 1) / 2.0
    u_lo = max(0, int(np.ceil(x - cx_off - radius)) - 1)
    u_hi = min(cols - w, int(np.floor(x - cx_off + radius)) + 1)
    v_lo = max(0, int(np.ceil(y - cy_off - radius)) - 1)
    v_hi = min(rows - h, int(np.floor(y - cy_off + radius)) + 1)
    if u_lo > u_hi or v_lo > v_hi:
        raise InvalidImageError(
            f"search window at ({x:.1f}, {y:.1f}) +/- {radius:.1f} px is outside the frame"
        )
    window = as_float_image(frame[v_lo : v_hi + h, u_lo : u_hi + w], name="frame")
    m = match_template(window, tmpl, levels=levels, search=(x - u_lo, y - v_lo, radius))
    return Match(x=m.x + u_lo, y=m.y + v_lo, score=m.score)


class _Engine:
    """Frame-to-frame linking shared by ``nearest``, ``pcss`` and ``enhanced_pcss``."""

    def __init__(self, spec: TrackerSpec, frames: np.ndarray | SequenceFrames | None) -> None:
        self.spec = spec
        self.frames = frames
        self.rows: list[tuple[int, np.ndarray, np.ndarray]] = []  # (frame, ids, xy) per recorded batch
        self.t = _Tracks()
        self.stats = {"pcss_accepted": 0, "fallback_tried": 0, "fallback_found": 0, "tracks_ended": 0}
        # The last frame's detection patterns: the next frame pair's tracks are mostly those detections.
        self.q_patterns: FramePatterns | None = None

    # -- track bookkeeping --------------------------------------------------------------
    def _start(self, frame_no: int, xy: np.ndarray) -> None:
        n = xy.shape[0]
        ids = np.arange(self.t.next_id, self.t.next_id + n)
        self.t.next_id += n
        self.t.ids = np.concatenate([self.t.ids, ids])
        self.t.pos = np.vstack([self.t.pos, xy])
        self.t.vel = np.vstack([self.t.vel, np.full((n, 2), np.nan)])
        templates, offsets = np.full(n, None, dtype=object), np.zeros((n, 2))
        if self.spec.kind == "enhanced_pcss" and self.frames is not None:
            frame = self.frames[frame_no - 1]
            for i in range(n):
                templates[i], offsets[i] = _cut_template(
                    frame, xy[i, 0], xy[i, 1], self.spec.template_half_px
                )
        self.t.templates = np.concatenate([self.t.templates, templates])
        self.t.offsets = np.vstack([self.t.offsets, offsets])
        self._record(frame_no, ids, xy)

    def _record(self, frame_no: int, ids: np.ndarray, xy: np.ndarray) -> None:
        if ids.size:
            self.rows.append(
                (frame_no, ids.astype(np.int64), np.asarray(xy, dtype=np.float64).reshape(-1, 2))
            )

    def run(self, det: pd.DataFrame, n_frames: int) -> pd.DataFrame:
        # det is sorted by frame: each frame's detections are one slice of the arrays.
        frame_col = det["frame"].to_numpy()
        xy_all = det[["x", "y"]].to_numpy(dtype=np.float64)
        bounds = np.searchsorted(frame_col, np.arange(1, n_frames + 2))
        return self.run_frames(xy_all[bounds[k - 1] : bounds[k]] for k in range(1, n_frames + 1))

    def run_frames(self, frames_xy: Iterable[np.ndarray]) -> pd.DataFrame:
        """Link the detections ``(x, y)`` (px) of frames 1, 2, ... as they come; the tracks table."""
        for frame_no, q in enumerate(frames_xy, 1):
            if frame_no == 1 or self.t.ids.size == 0:
                self._end_all()
                self._start(frame_no, q)
                continue
            self._step(frame_no, q)
        if not self.rows:
            return pd.DataFrame([], columns=TRACK_COLUMNS)
        out = pd.DataFrame(
            {
                "frame": np.concatenate([np.full(ids.size, f, dtype=np.int64) for f, ids, _ in self.rows]),
                "particle": np.concatenate([ids for _, ids, _ in self.rows]),
                "x": np.concatenate([xy[:, 0] for _, _, xy in self.rows]),
                "y": np.concatenate([xy[:, 1] for _, _, xy in self.rows]),
            }
        )
        return out.sort_values(["particle", "frame"], kind="stable").reset_index(drop=True)

    def _end_all(self) -> None:
        self.stats["tracks_ended"] += int(self.t.ids.size)
        self._keep(np.zeros(self.t.ids.size, bool))

    def _keep(self, mask: np.ndarray) -> None:
        self.t.ids, self.t.pos, self.t.vel = self.t.ids[mask], self.t.pos[mask], self.t.vel[mask]
        self.t.templates, self.t.offsets = self.t.templates[mask], self.t.offsets[mask]

    # -- one frame pair -----------------------------------------------------------------
    def _search_centres(self) -> np.ndarray:
        if self.spec.predict == "track":
            return self.t.pos + np.nan_to_num(self.t.vel, nan=0.0)
        return self.t.pos

    def _step(self, frame_no: int, q: np.ndarray) -> None:
        spec = self.spec
        p = self.t.pos
        n, m = p.shape[0], q.shape[0]
        new_pos = np.full((n, 2), np.nan)
        claimed = np.zeros(m, bool)
        centres = self._search_centres()
        if m:
            tree_q = cKDTree(q)
            cand = tree_q.query_ball_point(centres, spec.search_radius_px)
            counts = np.fromiter(map(len, cand), dtype=np.int64, count=n)
            pi = np.repeat(np.arange(n), counts)  # the candidates of each track, in the tree's order
            pj = np.fromiter(itertools.chain.from_iterable(cand), dtype=np.int64, count=pi.size)
        else:
            pi = pj = np.zeros(0, np.int64)

        if spec.kind == "nearest":
            cost = np.full((n, m), _BIG)
            cost[pi, pj] = np.hypot(*(q[pj] - centres[pi]).T) if pi.size else 0.0
            rows, cols = _assign(cost)
            new_pos[rows] = q[cols]
            claimed[cols] = True
        else:
            accepted = self._pcss_pass(p, q, pi, pj, new_pos, claimed)
            self._fallback(frame_no, p, q, accepted, new_pos, claimed)

        found = np.isfinite(new_pos[:, 0])
        self.stats["tracks_ended"] += int((~found).sum())
        vel = new_pos - p
        self.t.vel = np.where(found[:, None], vel, self.t.vel)
        self.t.pos = np.where(found[:, None], new_pos, p)
        if spec.kind == "enhanced_pcss" and self.frames is not None:
            # A track started at the frame edge gets its template once the particle is wholly inside.
            recut = found.copy()
            if spec.template_update != "last":
                recut &= np.fromiter((tm is None for tm in self.t.templates), bool, count=n)
            frame = self.frames[frame_no - 1]
            for i in np.flatnonzero(recut):
                x, y = self.t.pos[i]
                tmpl, off = _cut_template(frame, x, y, spec.template_half_px)
                if tmpl is not None:
                    self.t.templates[i], self.t.offsets[i] = tmpl, off
        self._record(frame_no, self.t.ids[found], self.t.pos[found])
        self._keep(found)
        self._start(frame_no, q[~claimed])

    def _pcss_pass(
        self,
        p: np.ndarray,
        q: np.ndarray,
        pi: np.ndarray,
        pj: np.ndarray,
        new_pos: np.ndarray,
        claimed: np.ndarray,
    ) -> np.ndarray:
        """Assign by PCSS similarity; return the mask of tracks accepted (S > rho, enough neighbours)."""
        spec = self.spec
        n, m = p.shape[0], q.shape[0]
        accepted = np.zeros(n, bool)
        if pi.size == 0:
            return accepted
        pat_p = frame_patterns(p, spec.pattern, previous=self.q_patterns).pattern
        self.q_patterns = frame_patterns(q, spec.pattern)
        pat_q = self.q_patterns.pattern
        # Only pairs scoring above rho are kept, so only those get their score (exact; most are wrong).
        score, m_count, residual = similarity_above(pat_p, pat_q, pi, pj, spec.pattern, spec.rho)
        ok = (m_count >= spec.min_neighbours) & (score > spec.rho)
        cost = np.full((n, m), _BIG)
        # Ties in S are common (S/M takes few values): break them by how closely the matched neighbours
        # agree, scaled below one step of S (residual <= 2, steps of S/M >= 1/M).
        step = 1.0 / max(int(m_count.max()) if m_count.size else 1, 1)
        cost[pi[ok], pj[ok]] = (1.0 - score[ok]) + 0.4 * step * residual[ok]
        rows, cols = _assign(cost)
        new_pos[rows] = q[cols]
        claimed[cols] = True
        accepted[rows] = True
        self.stats["pcss_accepted"] += int(rows.size)
        return accepted

    def _predict(self, p: np.ndarray, accepted: np.ndarray, new_pos: np.ndarray) -> np.ndarray:
        """Predicted positions from the flow of the accepted PCSS matches of this frame pair.

        Drift, solid-body rotation and shear, the flows PCSS is designed for, are all affine in
        position, so an affine displacement field ``d(p) = A p + b`` is fitted by least squares to the
        accepted matches (refitted once without outliers beyond 3 MAD, at least 2 px). With fewer than
        6 matches: their median displacement; with none: the track's own last velocity.
        """
        disp = new_pos[accepted] - p[accepted]
        pred = p + np.nan_to_num(self.t.vel, nan=0.0)
        if disp.shape[0] == 0:
            return pred
        if disp.shape[0] < 6:
            return p + np.median(disp, axis=0)
        design = np.column_stack([p[accepted], np.ones(disp.shape[0])])
        coef = np.linalg.lstsq(design, disp, rcond=None)[0]
        resid = np.hypot(*(design @ coef - disp).T)
        mad = np.median(np.abs(resid - np.median(resid)))
        inlier = resid <= max(3.0 * 1.4826 * mad, 2.0)
        if 6 <= inlier.sum() < inlier.size:
            coef = np.linalg.lstsq(design[inlier], disp[inlier], rcond=None)[0]
        return p + np.column_stack([p, np.ones(p.shape[0])]) @ coef

    def _fallback(
        self,
        frame_no: int,
        p: np.ndarray,
        q: np.ndarray,
        accepted: np.ndarray,
        new_pos: np.ndarray,
        claimed: np.ndarray,
    ) -> None:
        spec = self.spec
        todo = np.flatnonzero(~accepted)
        if todo.size == 0:
            return
        self.stats["fallback_tried"] += int(todo.size)
        pred = self._predict(p, accepted, new_pos)
        if spec.kind == "pcss":
            self._nearest_fallback(todo, pred, q, new_pos, claimed)
            return
        # enhanced PCSS: template matching around the prediction (Figure 10).
        assert self.frames is not None, "enhanced PCSS links with the frames"
        frame = self.frames[frame_no - 1]
        rows_px, cols_px = frame.shape
        matches = []
        for i in todo:  # one coarse-to-fine ZNCC search per unresolved track
            tmpl = self.t.templates[i]
            if tmpl is None:
                continue
            if not (0.0 <= pred[i, 0] <= cols_px - 1 and 0.0 <= pred[i, 1] <= rows_px - 1):
                continue  # predicted outside the frame: the particle has left, the track ends
            try:
                mt = _match_near(
                    frame,
                    tmpl,
                    spec.pyramid_levels,
                    pred[i, 0] - self.t.offsets[i][0],
                    pred[i, 1] - self.t.offsets[i][1],
                    spec.fallback_radius_px,
                )
            except InvalidImageError:  # the template no longer fits around the prediction: left the frame
                continue
            if mt.score >= spec.min_zncc:
                matches.append((mt.score, i, mt.x + self.t.offsets[i][0], mt.y + self.t.offsets[i][1]))
        # Tracks without a template yet (started at the frame edge), or predicted so near the edge that
        # the template cannot be centred on the particle: nearest free detection instead.
        h = spec.template_half_px
        edge = (
            (pred[:, 0] < h)
            | (pred[:, 1] < h)
            | (pred[:, 0] > cols_px - 1 - h)
            | (pred[:, 1] > rows_px - 1 - h)
        )
        no_template = np.array([i for i in todo if self.t.templates[i] is None or edge[i]], dtype=np.int64)
        self._nearest_fallback(no_template, pred, q, new_pos, claimed)
        matches = [mt for mt in matches if not edge[mt[1]]]
        matched = {mt[1] for mt in matches}  # tracks the template found (taken or given up on a conflict)
        matches.sort(key=lambda t: (-t[0], t[1]))
        taken = list(new_pos[np.isfinite(new_pos[:, 0])])
        for _score, i, mx, my in matches:
            free = np.flatnonzero(~claimed)
            pos = None
            if free.size:
                d = np.hypot(q[free, 0] - mx, q[free, 1] - my)
                j = int(np.argmin(d))
                if d[j] <= spec.snap_px:
                    pos = q[free[j]]
                    claimed[free[j]] = True
            if pos is None:
                if claimed.any() and np.min(np.hypot(q[claimed, 0] - mx, q[claimed, 1] - my)) <= spec.snap_px:
                    continue  # the bead there belongs to another track: end this one, never join
                ref = refine_centres(frame, [[mx, my]], spec.template_half_px / 1.6, others=q)
                pos = ref[0]
            if taken and np.min(np.hypot(*(np.array(taken) - pos).T)) <= spec.snap_px:
                continue
            new_pos[i] = pos
            taken.append(pos)
            self.stats["fallback_found"] += 1
        # Templates that scored below min_zncc (noisy frames, a changed look): the nearest free
        # detection around the prediction, as plain PCSS does, before the track is given up.
        weak = np.array(
            [i for i in todo if not np.isfinite(new_pos[i, 0]) and i not in matched], dtype=np.int64
        )
        self._nearest_fallback(weak, pred, q, new_pos, claimed)

    def _nearest_fallback(
        self, todo: np.ndarray, pred: np.ndarray, q: np.ndarray, new_pos: np.ndarray, claimed: np.ndarray
    ) -> None:
        """One-to-one nearest free detection within ``fallback_radius_px`` of the prediction."""
        free = np.flatnonzero(~claimed)
        if free.size == 0 or todo.size == 0:
            return
        d = np.hypot(pred[todo, None, 0] - q[None, free, 0], pred[todo, None, 1] - q[None, free, 1])
        cost = np.where(d <= self.spec.fallback_radius_px, d, _BIG)
        rows, cols = _assign(cost)
        new_pos[todo[rows]] = q[free[cols]]
        claimed[free[cols]] = True
        self.stats["fallback_found"] += int(rows.size)


def link_frame_to_frame(
    det: pd.DataFrame, spec: TrackerSpec, frames: np.ndarray | SequenceFrames | None, n_frames: int
) -> tuple[pd.DataFrame, dict[str, int]]:
    """Link a checked detections table frame pair by frame pair: the tracks and the counters.

    Parameters
    ----------
    det : DataFrame
        Detections as :func:`~workbench.tracking.trackers.checked_detections` gives them.
    spec : TrackerSpec
        A tracker of kind ``nearest``, ``pcss`` or ``enhanced_pcss`` (which needs ``frames``).
    frames : ndarray, shape (n, H, W), or SequenceFrames, optional
        The frames (:func:`as_frames`), read in frame order.
    n_frames : int
        Frames to link over.

    Returns
    -------
    (DataFrame, dict)
        Tracks ``frame, particle, x, y`` sorted by particle then frame, and the counters
        ``pcss_accepted``, ``fallback_tried``, ``fallback_found``, ``tracks_ended``.

    References
    ----------
    R.-J. Chang and Y.-C. Chien, Actuators 7(2):27, 2018, Eqs. 10-13 and Figure 10.

    Examples
    --------
    >>> import pandas as pd
    >>> from workbench.tracking.engine import link_frame_to_frame
    >>> from workbench.tracking.trackers import TrackerSpec, checked_detections
    >>> det = checked_detections(pd.DataFrame({"frame": [1, 2], "x": [5.0, 6.0], "y": [5.0, 5.0]}))
    >>> tracks, stats = link_frame_to_frame(det, TrackerSpec(kind="nearest"), None, 2)
    >>> tracks["particle"].tolist(), stats["tracks_ended"]
    ([0, 0], 0)
    """
    engine = _Engine(spec, frames)
    tracks = engine.run(det, n_frames)
    return tracks, engine.stats


def link_as_detected(
    frames_xy: Iterable[np.ndarray], spec: TrackerSpec, frames: np.ndarray | SequenceFrames | None
) -> tuple[pd.DataFrame, dict[str, int]]:
    """Link each frame's detections as they come, frame 1 first: the tracks and the counters.

    The tracks and counters of :func:`link_frame_to_frame` on the same detections (one
    array a frame, rows sorted by y then x as the detectors give them), linked while the
    next frames are still being detected: frame k is linked once its detections and
    those of the frames before it have come.

    Parameters
    ----------
    frames_xy : iterable of ndarray, each (n_k, 2)
        Each frame's detections ``(x, y)`` (px), frame 1 first; an empty array for a frame
        without any.
    spec : TrackerSpec
        A tracker of kind ``nearest``, ``pcss`` or ``enhanced_pcss`` (which needs ``frames``).
    frames : ndarray, shape (n, H, W), or SequenceFrames, optional
        The frames (:func:`as_frames`), read in frame order.

    Returns
    -------
    (DataFrame, dict)
        As :func:`link_frame_to_frame`.

    Raises
    ------
    ConfigError
        A tracker of another kind (a peer, or ``lap``), or ``enhanced_pcss`` without frames.

    Examples
    --------
    >>> import numpy as np
    >>> from workbench.tracking.engine import link_as_detected
    >>> from workbench.tracking.trackers import TrackerSpec
    >>> xy = [np.array([[5.0, 5.0]]), np.array([[6.0, 5.0]])]
    >>> tracks, stats = link_as_detected(iter(xy), TrackerSpec(kind="nearest"), None)
    >>> tracks["particle"].tolist(), stats["tracks_ended"]
    ([0, 0], 0)
    """
    if spec.kind not in FRAME_TO_FRAME_KINDS:
        raise ConfigError(
            f"tracker {spec.kind!r} links a whole detections table; frame by frame: {FRAME_TO_FRAME_KINDS}"
        )
    if spec.kind == "enhanced_pcss" and frames is None:
        raise ConfigError("tracker 'enhanced_pcss' needs the frames for template matching; pass frames=")
    engine = _Engine(spec, frames)
    tracks = engine.run_frames(np.asarray(q, dtype=np.float64).reshape(-1, 2) for q in frames_xy)
    return tracks, engine.stats
