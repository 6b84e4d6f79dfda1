"""Online linear-assignment linking of diffusing particles: :class:`LapLinker` and :func:`link_lap`.

Frame by frame, each frame's detections are assigned one-to-one to the open track ends
(global assignment on the small connected components of the candidate graph), with gap
closing over a bounded memory and a search radius that grows with the gap as diffusion
spreads. The state between frames is bounded (the open track ends only), so a recording
of any length is linked in flat memory, and :meth:`LapLinker.state_key` summarises it
for a runner that links a long recording in pieces.
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
from numpy.typing import ArrayLike
from scipy.optimize import linear_sum_assignment
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree

from workbench.errors import ConfigError
from workbench.tracking.trackers import TRACK_COLUMNS, TrackerSpec

__all__ = ["ADAPTIVE_MAX", "ADAPTIVE_RATIO", "LapLinker", "link_lap"]

#: The adaptive radius: this many root-mean-square steps of the track's own (a 2-D Gaussian
#: step of sd sigma per axis has an rms length of sigma sqrt(2): 3.54 rms is 5 sigma).
ADAPTIVE_RATIO = 5.0 / math.sqrt(2.0)
#: The adaptive radius never exceeds this many times the base search radius.
ADAPTIVE_MAX = 2.0


class LapLinker:
    """Online one-to-one linking of diffusing particles, with gap closing (bounded state).

    Call :meth:`step` once per frame, frames in increasing order, with that frame's
    positions; it returns the track id of each row. Every call:

    1. closes the tracks not seen for more than ``memory_frames`` frames (they are
       forgotten: the state holds the open track ends only);
    2. gives each open track a search radius ``R_i sqrt(g + 1)``, where ``g`` is the
       number of frames it has been missing (0: seen in the previous frame) and ``R_i``
       the base radius ``search_radius_px``, or, with ``step_history`` > 0, the larger
       of that and :data:`ADAPTIVE_RATIO` times the rms of the track's last
       ``step_history`` steps per frame (at most :data:`ADAPTIVE_MAX` times the base);
    3. finds the candidate pairs (track end, detection) within those radii (a k-d tree)
       and costs each ``R^2 d^2 / r_i^2`` (px^2): the squared distance ``d`` scaled by
       the variance the step had over its gap, the negative log-likelihood of a Gaussian
       step up to constants; a track end or a detection left unpaired costs ``R^2``
       (birth and death, the cost of a link at the search radius);
    4. assigns one-to-one by the minimum total cost on each connected component of the
       candidate graph: a component of one track end and one detection is linked at
       once (vectorised), a larger one is solved exactly by
       :func:`scipy.optimize.linear_sum_assignment`;
    5. continues the linked tracks, starts a new track at each detection left over
       (ids counted up from ``first_id`` in row order), and keeps the unlinked open
       tracks as candidates for the next frames.

    The decisions depend only on the positions, the gaps and the tracks' step state,
    never on the ids or the tracks' ages: two linkers whose :meth:`state_key` is equal
    link the frames that follow in the same way.

    Parameters
    ----------
    search_radius_px : float
        Base search radius R (px) for a track seen in the previous frame.
    memory_frames : int
        Frames a track may go unseen and still be continued (0: no gap closing).
    step_history : int
        Steps per track kept for the adaptive radius (0: the radius is R for every track).
    first_id : int
        The id of the first track started.

    Raises
    ------
    ConfigError
        A radius that is not positive, or a negative memory or step history.

    References
    ----------
    K. Jaqaman et al., Nat. Methods 5:695, 2008 (frame-to-frame linking as a linear
    assignment problem, birth and death costs, gap closing); J. C. Crocker and D. G. Grier,
    J. Colloid Interface Sci. 179:298, 1996, and trackpy's ``memory`` (a particle may vanish
    for a few frames); A. Einstein, Ann. Phys. 17:549, 1905 (a diffusive step over g + 1
    frames has sqrt(g + 1) times the spread of one).

    Examples
    --------
    >>> import numpy as np
    >>> from workbench.tracking.lap import LapLinker
    >>> linker = LapLinker(3.0, memory_frames=2)
    >>> linker.step(1, np.array([[10.0, 10.0], [30.0, 10.0]])).tolist()
    [0, 1]
    >>> linker.step(2, np.array([[30.5, 10.2]])).tolist()  # the first particle blinks
    [1]
    >>> linker.step(3, np.array([[11.0, 10.5], [31.0, 10.0]])).tolist()
    [0, 1]
    >>> linker.markov_frames
    3
    """

    def __init__(
        self,
        search_radius_px: float,
        memory_frames: int = 3,
        step_history: int = 0,
        *,
        first_id: int = 0,
    ) -> None:
        if not (math.isfinite(search_radius_px) and search_radius_px > 0):
            raise ConfigError(f"search_radius_px {search_radius_px} must be positive (px)")
        if memory_frames < 0 or step_history < 0:
            raise ConfigError("memory_frames and step_history must be >= 0 (frames)")
        self.search_radius_px = float(search_radius_px)
        self.memory_frames = int(memory_frames)
        self.step_history = int(step_history)
        self.next_id = int(first_id)
        self.last_frame_no: int | None = None
        self._ids = np.zeros(0, np.int64)
        self._frame = np.zeros(0, np.int64)
        self._xy = np.zeros((0, 2))
        self._steps = np.zeros((0, self.step_history))  # squared steps per frame (px^2), NaN: none yet

    @classmethod
    def from_spec(cls, spec: TrackerSpec, *, first_id: int = 0) -> LapLinker:
        """Return the linker of a ``kind="lap"`` spec (its radius, memory and step history)."""
        return cls(spec.search_radius_px, spec.lap_memory_frames, spec.lap_step_history, first_id=first_id)

    @property
    def markov_frames(self) -> int:
        """How many previous frames' links fix the state before a frame.

        A track end is at most ``memory_frames + 1`` frames old, and each of the
        ``step_history`` steps of its state spans at most that many frames:
        ``(memory_frames + 1) (step_history + 1)``.
        """
        return (self.memory_frames + 1) * (self.step_history + 1)

    @property
    def n_open(self) -> int:
        """The open tracks (seen within the last ``memory_frames + 1`` frames)."""
        return int(self._ids.size)

    def state_key(self) -> tuple[tuple[float, ...], ...]:
        """Return a hashable summary of the open track ends, ids left out.

        One tuple ``(last frame, last x, last y, *steps)`` per open track (the steps
        NaN-free: a step not yet made is given as -1.0), sorted: the tracks that the
        next frame may still continue.
        """
        steps = np.where(np.isnan(self._steps), -1.0, self._steps)
        rows = [
            (float(f), float(x), float(y), *map(float, s))
            for f, (x, y), s in zip(self._frame, self._xy, steps, strict=True)
        ]
        return tuple(sorted(rows))

    def step(self, frame_no: int, xy: ArrayLike) -> np.ndarray:
        """Link one frame's positions to the open tracks; return each row's track id.

        Parameters
        ----------
        frame_no : int
            The frame's number, above the previous call's (a skipped number is a frame
            with no detections).
        xy : array_like, shape (n, 2)
            The frame's positions (x, y; px), in a deterministic order (the ids of new
            tracks follow it).

        Returns
        -------
        ndarray of int64, shape (n,)
            The track id of each row.

        Raises
        ------
        ConfigError
            A frame number not above the previous one, or positions not of shape (n, 2).
        """
        pts = np.asarray(xy, dtype=np.float64)
        if pts.size == 0:
            pts = pts.reshape(0, 2)
        if pts.ndim != 2 or pts.shape[1] != 2:
            raise ConfigError(f"positions must have shape (n, 2), not {pts.shape}")
        frame_no = int(frame_no)
        if self.last_frame_no is not None and frame_no <= self.last_frame_no:
            raise ConfigError(f"frame {frame_no} is not after frame {self.last_frame_no}")
        self.last_frame_no = frame_no
        self._forget(frame_no)
        m = len(pts)
        ids = np.full(m, -1, np.int64)
        src, dst, d2 = self._candidates(frame_no, pts)
        if src.size:
            src, dst = self._assign(src, dst, d2)
            span = (frame_no - self._frame[src]).astype(np.float64)
            step2 = ((pts[dst] - self._xy[src]) ** 2).sum(axis=1) / span
            ids[dst] = self._ids[src]
            self._frame[src] = frame_no
            self._xy[src] = pts[dst]
            if self.step_history:
                self._steps[src] = np.column_stack([self._steps[src, 1:], step2])
        born = np.flatnonzero(ids < 0)
        if born.size:
            new_ids = np.arange(self.next_id, self.next_id + born.size, dtype=np.int64)
            self.next_id += int(born.size)
            ids[born] = new_ids
            self._ids = np.concatenate([self._ids, new_ids])
            self._frame = np.concatenate([self._frame, np.full(born.size, frame_no, np.int64)])
            self._xy = np.concatenate([self._xy, pts[born]])
            self._steps = np.concatenate([self._steps, np.full((born.size, self.step_history), np.nan)])
        self._forget(frame_no + 1)
        return ids

    def _forget(self, frame_no: int) -> None:
        """Close the tracks unseen for more than ``memory_frames`` frames before ``frame_no``."""
        keep = frame_no - self._frame - 1 <= self.memory_frames
        if not keep.all():
            self._ids, self._frame = self._ids[keep], self._frame[keep]
            self._xy, self._steps = self._xy[keep], self._steps[keep]

    def _radii(self, frame_no: int) -> np.ndarray:
        """Each open track's search radius at ``frame_no`` (px): its base radius times sqrt(g + 1)."""
        base = np.full(self._ids.size, self.search_radius_px)
        if self.step_history:
            with np.errstate(invalid="ignore"):
                seen = np.isfinite(self._steps)
                count = seen.sum(axis=1)
                mean2 = np.where(seen, self._steps, 0.0).sum(axis=1) / np.maximum(count, 1)
            own = ADAPTIVE_RATIO * np.sqrt(mean2)
            base = np.where(count > 0, np.clip(own, base, ADAPTIVE_MAX * base), base)
        return base * np.sqrt((frame_no - self._frame).astype(np.float64))

    def _candidates(self, frame_no: int, pts: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Return the candidate pairs (track end, detection) within its radius, and their costs (px^2)."""
        n = self._ids.size
        empty = np.zeros(0, np.int64)
        if n == 0 or len(pts) == 0:
            return empty, empty, np.zeros(0)
        radii = self._radii(frame_no)
        pairs = cKDTree(self._xy).sparse_distance_matrix(
            cKDTree(pts), float(radii.max()), output_type="ndarray"
        )
        src = pairs["i"].astype(np.int64)
        dst = pairs["j"].astype(np.int64)
        dist = pairs["v"]
        ok = dist <= radii[src]
        src, dst, dist = src[ok], dst[ok], dist[ok]
        cost = (self.search_radius_px * dist / radii[src]) ** 2
        return src, dst, cost

    def _assign(self, src: np.ndarray, dst: np.ndarray, cost: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Return the one-to-one links of minimum total cost: (track end, detection) index pairs.

        A component of the candidate graph with one track end or one detection (a star)
        takes its cheapest pair; only the others go to ``linear_sum_assignment``, their
        track ends ordered by (last frame, y, x) and their detections by row.
        """
        n, m = self._ids.size, int(dst.max()) + 1
        deg_s = np.bincount(src, minlength=n)
        deg_d = np.bincount(dst, minlength=m)
        single = (deg_s[src] == 1) & (deg_d[dst] == 1)
        link_s, link_d = [src[single]], [dst[single]]
        rest = ~single
        if not rest.any():
            return link_s[0], link_d[0]
        s, d, c = src[rest], dst[rest], cost[rest]
        s_nodes, s_local = np.unique(s, return_inverse=True)
        d_nodes, d_local = np.unique(d, return_inverse=True)
        ns = s_nodes.size
        graph = coo_matrix((np.ones(s.size), (s_local, ns + d_local)), shape=(ns + d_nodes.size,) * 2)
        n_comp, label = connected_components(graph, directed=False)
        comp_s, comp_d = label[:ns], label[ns:]
        rows_in = np.bincount(comp_s, minlength=n_comp)
        cols_in = np.bincount(comp_d, minlength=n_comp)
        comp = comp_s[s_local]
        star = (rows_in[comp] == 1) | (cols_in[comp] == 1)
        if star.any():  # the cheapest pair of each star
            order = np.flatnonzero(star)[np.lexsort((d[star], c[star], comp[star]))]
            first = order[np.r_[True, comp[order][1:] != comp[order][:-1]]]
            link_s.append(s[first])
            link_d.append(d[first])
        if not star.all():
            # the track ends of each component ranked by (last frame, y, x), its detections by row
            o_s = np.lexsort((self._xy[s_nodes, 0], self._xy[s_nodes, 1], self._frame[s_nodes], comp_s))
            o_d = np.lexsort((d_nodes, comp_d))
            rank_s, rank_d = np.empty(ns, np.int64), np.empty(d_nodes.size, np.int64)
            start_s = np.searchsorted(comp_s[o_s], comp_s[o_s])
            start_d = np.searchsorted(comp_d[o_d], comp_d[o_d])
            rank_s[o_s] = np.arange(ns) - start_s
            rank_d[o_d] = np.arange(d_nodes.size) - start_d
            nodes_s, nodes_d = s_nodes[o_s], d_nodes[o_d]
            first_s = np.searchsorted(comp_s[o_s], np.arange(n_comp))
            first_d = np.searchsorted(comp_d[o_d], np.arange(n_comp))
            hard = np.flatnonzero(~star)
            hard = hard[np.argsort(comp[hard], kind="stable")]
            e_comp = comp[hard]
            bounds = np.flatnonzero(np.diff(e_comp)) + 1
            # a link is worth the birth and death it saves, 2 R^2, less its cost
            gain = c[hard] - 2.0 * self.search_radius_px**2
            e_row, e_col = rank_s[s_local[hard]], rank_d[d_local[hard]]
            for lo, hi in zip(np.r_[0, bounds], np.r_[bounds, hard.size], strict=True):
                k = int(e_comp[lo])
                matrix = np.zeros((int(rows_in[k]), int(cols_in[k])))
                matrix[e_row[lo:hi], e_col[lo:hi]] = gain[lo:hi]
                r, q = linear_sum_assignment(matrix)
                keep = matrix[r, q] < 0.0
                link_s.append(nodes_s[first_s[k] + r[keep]])
                link_d.append(nodes_d[first_d[k] + q[keep]])
        return np.concatenate(link_s), np.concatenate(link_d)


def link_lap(det: pd.DataFrame, spec: TrackerSpec) -> pd.DataFrame:
    """Link a checked detections table with :class:`LapLinker` (``spec``'s radius, memory, step history).

    Parameters
    ----------
    det : DataFrame
        ``frame`` (int, from 1), ``x``, ``y`` (px), sorted by frame
        (:func:`~workbench.tracking.trackers.checked_detections`).
    spec : TrackerSpec
        ``kind="lap"``, ``search_radius_px``, ``lap_memory_frames``, ``lap_step_history``.

    Returns
    -------
    DataFrame
        Tracks ``frame, particle, x, y`` sorted by particle then frame; particles
        numbered by first frame, then the detections' order.

    Examples
    --------
    >>> import pandas as pd
    >>> from workbench.tracking.lap import link_lap
    >>> from workbench.tracking.trackers import TrackerSpec
    >>> det = pd.DataFrame({"frame": [1, 1, 2, 4], "x": [10.0, 40.0, 10.5, 11.0],
    ...                     "y": [10.0, 10.0, 10.2, 9.5]})
    >>> link_lap(det, TrackerSpec(kind="lap", search_radius_px=3.0))["particle"].tolist()
    [0, 0, 0, 1]
    """
    if det.empty:
        return pd.DataFrame({c: [] for c in TRACK_COLUMNS})
    linker = LapLinker.from_spec(spec)
    frame = det["frame"].to_numpy(np.int64)
    xy = det[["x", "y"]].to_numpy(np.float64)
    starts = np.flatnonzero(np.r_[True, frame[1:] != frame[:-1]])
    ends = np.r_[starts[1:], frame.size]
    particle = np.empty(frame.size, np.int64)
    for lo, hi in zip(starts, ends, strict=True):
        particle[lo:hi] = linker.step(int(frame[lo]), xy[lo:hi])
    out = pd.DataFrame({"frame": frame, "particle": particle, "x": xy[:, 0], "y": xy[:, 1]})
    return out.sort_values(["particle", "frame"], kind="stable").reset_index(drop=True)
