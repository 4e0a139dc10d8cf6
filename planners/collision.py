"""Where the robot's centre may go on one grid, and exact segment checks both planners share.

A grid cell is *traversable* when the grid inflated by the robot radius has it FREE (or UNKNOWN too, for
an optimistic explorer). A point is *valid* when the square of half-side ``margin`` (a quarter cell)
centred on it lies in traversable cells -- certified by one lookup in a raster of quarter-cell sub-cells
(see ``FreeSpace.__init__``). A segment is valid when points sampled on it less than ``2 * margin`` apart
are valid: every point of it then lies within ``margin`` (Chebyshev) of a sample, inside that sample's
square, so the whole segment -- not just the samples -- stays in traversable cells. Hence a path made of
valid segments (or pieces of them) passes the plain 1 cm re-check (:meth:`FreeSpace.path_clear`) at any
sampling offset. The margin is the price of that guarantee; a point-sampled check at 2.5 cm clipped
corners of inflated cells in a probe.

Failure reasons for bad endpoints are decided here once (:meth:`FreeSpace.resolve_endpoints`) so that
A* and OMPL answer the same query with the same reason.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np

from mjhot.grid import OCCUPIED, UNKNOWN, OccupancyGrid
from planners.path import NoPathError, PlanFailure


@dataclass(frozen=True)
class Endpoint:
    """A query endpoint after snapping: world point, its cell, and whether it moved."""

    xy: np.ndarray
    cell: tuple[int, int]
    snapped: bool


class FreeSpace:
    """The traversable cells of one grid for one robot radius, with validity checks and snapping.

    Built from a *copy* of the grid's cells, so mutating the grid afterwards cannot change (or be hidden
    by) this object; :meth:`matches` tells whether a grid still has the content this was built from,
    which is how planners key their caches (no state from one map can reach a plan on another).
    """

    def __init__(
        self,
        grid: OccupancyGrid,
        robot_radius: float,
        unknown_is_free: bool = False,
        subdivision: int = 4,
    ) -> None:
        if robot_radius < 0:
            raise ValueError(f"robot_radius must be >= 0, got {robot_radius}")
        self.raw = grid.data.copy()
        self.origin = grid.origin
        self.resolution = grid.resolution
        self.robot_radius = float(robot_radius)
        self.unknown_is_free = bool(unknown_is_free)
        if int(subdivision) < 3:
            raise ValueError(f"subdivision must be >= 3 (margin < half a cell), got {subdivision}")
        self.subdivision = int(subdivision)
        self.margin = self.resolution / self.subdivision
        # A fresh grid so a stale inflation cache on the caller's grid can never be used.
        self.inflated = OccupancyGrid(self.raw.copy(), self.origin, self.resolution).inflate(self.robot_radius)
        inflated = self.inflated.data
        self.traversable = (inflated != OCCUPIED) if self.unknown_is_free else (inflated == 0)
        # Validity raster: sub-cells of side ``margin``; one is valid when its 3x3 sub-cell block lies in
        # traversable cells. A point in sub-cell q has its margin square inside q's block, so a valid
        # sub-cell certifies the square with one lookup (conservative by at most one margin). Cell
        # centres sit on sub-cell corners with their block inside their own cell, so every traversable
        # cell's centre is valid. The border sub-cells are invalid (their block leaves the grid), so
        # clamping an off-grid point onto the border reads "invalid".
        k = self.subdivision
        fine = np.repeat(np.repeat(self.traversable.astype(np.uint8), k, axis=0), k, axis=1)
        block = np.ones((3, 3), np.uint8)
        self._valid = cv2.erode(fine, block, borderType=cv2.BORDER_CONSTANT, borderValue=0).astype(bool)
        self._valid_flat = self._valid.ravel()
        rows, cols = self.traversable.shape
        x0, y0 = self.origin
        self.extent: tuple[float, float, float, float] = (
            x0,
            y0,
            x0 + cols * self.resolution,
            y0 + rows * self.resolution,
        )
        self._step = 1.9 * self.margin  # sample spacing < 2 * margin, with room for rounding
        self._labels: np.ndarray | None = None

    # ------------------------------------------------------------------------------------------
    @property
    def shape(self) -> tuple[int, int]:
        return self.traversable.shape  # type: ignore[return-value]

    def matches(self, grid: OccupancyGrid) -> bool:
        """Whether ``grid`` has exactly the cells, origin and resolution this was built from."""
        return (
            grid.origin == self.origin
            and grid.resolution == self.resolution
            and grid.data.shape == self.raw.shape
            and np.array_equal(grid.data, self.raw)
        )

    # ------------------------------------------------------------------------------------------
    # Cells
    def cell_of(self, xy: np.ndarray) -> np.ndarray:
        """``(..., 2)`` world points -> ``(..., 2)`` ``(row, col)`` (may be off the grid)."""
        xy = np.asarray(xy, dtype=np.float64)
        col = np.floor((xy[..., 0] - self.origin[0]) / self.resolution).astype(np.int64)
        row = np.floor((xy[..., 1] - self.origin[1]) / self.resolution).astype(np.int64)
        return np.stack([row, col], axis=-1)

    def centre_of(self, rc: np.ndarray) -> np.ndarray:
        rc = np.asarray(rc, dtype=np.float64)
        x = self.origin[0] + (rc[..., 1] + 0.5) * self.resolution
        y = self.origin[1] + (rc[..., 0] + 0.5) * self.resolution
        return np.stack([x, y], axis=-1)

    def in_bounds(self, rc: np.ndarray) -> np.ndarray:
        rc = np.asarray(rc)
        rows, cols = self.shape
        return (rc[..., 0] >= 0) & (rc[..., 0] < rows) & (rc[..., 1] >= 0) & (rc[..., 1] < cols)

    def labels(self) -> np.ndarray:
        """4-connected components of the traversable cells (0 = not traversable).

        4-connectivity because the search forbids cutting a blocked cell's corner: a diagonal move needs
        both side cells traversable, so 8-moves connect exactly what 4-moves connect.
        """
        if self._labels is None:
            _, self._labels = cv2.connectedComponents(
                self.traversable.astype(np.uint8), connectivity=4, ltype=cv2.CV_32S
            )
        return self._labels

    # ------------------------------------------------------------------------------------------
    # Validity
    def points_valid(self, xy: np.ndarray) -> np.ndarray:
        """Per point: valid (its margin square lies in traversable cells); off-grid points are invalid."""
        xy = np.asarray(xy, dtype=np.float64).reshape(-1, 2)
        inv = 1.0 / self.margin
        h, w = self._valid.shape
        c = np.floor((xy[:, 0] - self.origin[0]) * inv).astype(np.int64)
        r = np.floor((xy[:, 1] - self.origin[1]) * inv).astype(np.int64)
        np.clip(c, 0, w - 1, out=c)
        np.clip(r, 0, h - 1, out=r)
        return self._valid_flat[r * w + c]

    def point_valid(self, x: float, y: float) -> bool:
        """Scalar :meth:`points_valid` without numpy overhead (OMPL calls this per state)."""
        inv = 1.0 / self.margin
        h, w = self._valid.shape
        c = math.floor((x - self.origin[0]) * inv)
        r = math.floor((y - self.origin[1]) * inv)
        if not (0 <= c < w and 0 <= r < h):
            return False
        return bool(self._valid_flat[r * w + c])

    def segments_valid(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """Per segment ``a[i] -> b[i]`` (``(N, 2)`` each): valid along its whole length.

        Samples no more than ``1.9 * margin`` apart (see the module docstring). Long candidate segments
        usually fail early, so a pass at 8x the spacing first rejects most of them cheaply; only the
        survivors are sampled at full density.
        """
        a = np.asarray(a, dtype=np.float64).reshape(-1, 2)
        b = np.asarray(b, dtype=np.float64).reshape(-1, 2)
        ok = np.ones(a.shape[0], dtype=bool)
        if a.shape[0] == 0:
            return ok
        for step in (8.0 * self._step, self._step):
            live = np.flatnonzero(ok)
            if live.size == 0:
                break
            pts, seg = _sample_segments(a[live], b[live], step)
            bad = np.bincount(seg[~self.points_valid(pts)], minlength=live.size) > 0
            ok[live[bad]] = False
        return ok

    def segment_valid(self, a: np.ndarray | tuple[float, float], b: np.ndarray | tuple[float, float]) -> bool:
        """One segment, with less overhead than :meth:`segments_valid` (OMPL's motion checks)."""
        ax, ay, bx, by = float(a[0]), float(a[1]), float(b[0]), float(b[1])
        n = int(math.hypot(bx - ax, by - ay) / self._step) + 2
        t = np.linspace(0.0, 1.0, n)
        pts = np.empty((n, 2))
        pts[:, 0] = ax + t * (bx - ax)
        pts[:, 1] = ay + t * (by - ay)
        return bool(self.points_valid(pts).all())

    def path_valid(self, points: np.ndarray) -> bool:
        """Every segment of the polyline valid (the guarantee planners give before returning)."""
        pts = np.asarray(points, dtype=np.float64).reshape(-1, 2)
        if pts.shape[0] == 1:
            return bool(self.points_valid(pts)[0])
        return bool(self.segments_valid(pts[:-1], pts[1:]).all())

    def path_clear(self, points: np.ndarray, step: float = 0.01) -> bool:
        """The plain independent re-check: points every ``step`` metres lie in traversable cells."""
        pts = np.asarray(points, dtype=np.float64).reshape(-1, 2)
        if pts.shape[0] > 1:
            seg_len = np.linalg.norm(np.diff(pts, axis=0), axis=1)
            counts = np.ceil(seg_len / step).astype(np.int64) + 1
            seg = np.repeat(np.arange(seg_len.size), counts)
            starts = np.cumsum(counts) - counts
            t = (np.arange(seg.size) - starts[seg]) / np.maximum(counts[seg] - 1, 1)
            pts = pts[seg] + t[:, None] * (pts[seg + 1] - pts[seg])
        rc = self.cell_of(pts)
        inside = self.in_bounds(rc)
        if not inside.all():
            return False
        return bool(self.traversable[rc[:, 0], rc[:, 1]].all())

    # ------------------------------------------------------------------------------------------
    # Endpoints
    def snap(self, xy: np.ndarray, radius: float) -> tuple[int, int] | None:
        """The traversable cell whose centre is nearest ``xy`` within ``radius`` metres, if any.

        Searches only a (2k+1)^2 window around the point, so it costs the same on any map size.
        """
        r0, c0 = (int(v) for v in self.cell_of(xy))
        k = int(np.ceil(radius / self.resolution)) + 1
        rows, cols = self.shape
        rlo, rhi = max(r0 - k, 0), min(r0 + k + 1, rows)
        clo, chi = max(c0 - k, 0), min(c0 + k + 1, cols)
        if rlo >= rhi or clo >= chi:
            return None
        window = self.traversable[rlo:rhi, clo:chi]
        rr, cc = np.nonzero(window)
        if rr.size == 0:
            return None
        centres = self.centre_of(np.stack([rr + rlo, cc + clo], axis=-1))
        d = np.linalg.norm(centres - np.asarray(xy, dtype=np.float64), axis=1)
        i = int(np.argmin(d))
        if d[i] > radius:
            return None
        return (int(rr[i] + rlo), int(cc[i] + clo))

    def _endpoint(self, xy: np.ndarray, snap_radius: float, is_start: bool) -> Endpoint:
        what = "start" if is_start else "goal"
        rc = self.cell_of(xy)
        if not bool(self.in_bounds(rc)):
            reason = PlanFailure.START_OUT_OF_BOUNDS if is_start else PlanFailure.GOAL_OUT_OF_BOUNDS
            raise NoPathError(reason, f"{what} {tuple(np.round(xy, 3))} lies outside the map {self.extent}")
        cell = (int(rc[0]), int(rc[1]))
        raw = int(self.raw[cell])
        if raw == OCCUPIED:
            reason = PlanFailure.START_IN_OBSTACLE if is_start else PlanFailure.GOAL_IN_OBSTACLE
            raise NoPathError(reason, f"{what} {tuple(np.round(xy, 3))} (cell {cell}) is an obstacle")
        if raw == UNKNOWN and not self.unknown_is_free and not is_start:
            raise NoPathError(PlanFailure.GOAL_IN_UNKNOWN, f"goal {tuple(np.round(xy, 3))} (cell {cell}) is unexplored")
        if self.traversable[cell]:
            return Endpoint(np.asarray(xy, dtype=np.float64).copy(), cell, False)
        snapped = self.snap(xy, snap_radius)
        if snapped is None:
            if raw == UNKNOWN and not self.unknown_is_free:
                raise NoPathError(
                    PlanFailure.START_IN_UNKNOWN,
                    f"start {tuple(np.round(xy, 3))} is unexplored with no traversable cell within {snap_radius:.3f} m",
                )
            reason = PlanFailure.START_IN_OBSTACLE if is_start else PlanFailure.GOAL_IN_OBSTACLE
            raise NoPathError(
                reason,
                f"{what} {tuple(np.round(xy, 3))} is closer than the robot radius {self.robot_radius:.3f} m "
                f"to an obstacle, with no traversable cell within {snap_radius:.3f} m",
            )
        return Endpoint(self.centre_of(np.asarray(snapped)), snapped, True)

    def resolve_endpoints(self, start: np.ndarray, goal: np.ndarray, snap_radius: float) -> tuple[Endpoint, Endpoint]:
        """Check and snap both endpoints, or raise :class:`NoPathError` with the reason.

        * off the map -> ``*_OUT_OF_BOUNDS``; a raw obstacle cell -> ``*_IN_OBSTACLE`` (never snapped:
          the caller asked for a point inside a wall);
        * a goal in unknown space (unless ``unknown_is_free``) -> ``GOAL_IN_UNKNOWN``. A start in unknown
          space is where the robot stands, so it is snapped like an inflated one instead;
        * a traversable cell -> the point itself; an inflated (within robot radius of an obstacle) or
          unknown start cell -> the centre of the nearest traversable cell within ``snap_radius``;
        * endpoints in different 4-connected components -> ``GOAL_IN_OTHER_COMPONENT``.
        """
        s = self._endpoint(start, snap_radius, True)
        g = self._endpoint(goal, snap_radius, False)
        labels = self.labels()
        if labels[s.cell] != labels[g.cell]:
            raise NoPathError(
                PlanFailure.GOAL_IN_OTHER_COMPONENT,
                f"goal {tuple(np.round(goal, 3))} is not connected to start {tuple(np.round(start, 3))} "
                f"through free space for a robot of radius {self.robot_radius:.3f} m",
            )
        return s, g

    def start_prefix(self, ep: Endpoint) -> np.ndarray:
        """A valid point to begin the search from: the endpoint if valid, else its cell centre.

        An unsnapped endpoint in a traversable cell may still be within ``margin`` of a blocked cell; the
        segment from it to its own cell centre lies inside that (traversable, convex) cell, so prepending
        it keeps the path clear.
        """
        return ep.xy if bool(self.points_valid(ep.xy)[0]) else self.centre_of(np.asarray(ep.cell))


def shortcut(space: FreeSpace, points: np.ndarray, probes: int = 16) -> np.ndarray:
    """Greedy line-of-sight shortcutting: from each kept vertex jump to the farthest visible one.

    "Farthest" is searched in batches to keep numpy calls few: first the jumps 2, 4, 8, ... (and the last
    vertex), then ``probes`` evenly spaced jumps between the last visible and first blocked one, until
    they are adjacent. Visibility is not monotone in the jump, so this may keep a vertex that a
    sequential scan would skip; every kept segment is still checked with :meth:`FreeSpace.segments_valid`.
    ``points`` must already be a clear path (each segment valid or a piece of a valid one); the result
    keeps that property.
    """
    pts = np.asarray(points, dtype=np.float64)
    n = pts.shape[0]
    if n <= 2:
        return pts.copy()
    keep = [0]
    i = 0
    while i < n - 1:
        jumps = 2 ** np.arange(1, max(int(np.log2(n - 1 - i)), 1) + 1)
        cand = np.unique(np.minimum(i + np.append(jumps, n - 1 - i), n - 1))
        lo, hi = _last_visible(space, pts, i, cand, i + 1)
        while hi is not None and hi - lo > 1:
            cand = np.unique(np.linspace(lo + 1, hi - 1, min(probes, hi - lo - 1)).round().astype(np.int64))
            lo, hi = _last_visible(space, pts, i, np.append(cand, hi), lo)
        keep.append(lo)
        i = lo
    return pts[keep]


def _sample_segments(a: np.ndarray, b: np.ndarray, step: float) -> tuple[np.ndarray, np.ndarray]:
    """Points on each segment ``a[i] -> b[i]`` no more than ``step`` apart, endpoints included, and the
    index of the segment each point belongs to."""
    lengths = np.linalg.norm(b - a, axis=1)
    counts = np.ceil(lengths / step).astype(np.int64) + 1
    seg = np.repeat(np.arange(a.shape[0]), counts)
    starts = np.cumsum(counts) - counts
    t = (np.arange(seg.size) - starts[seg]) / np.maximum(counts[seg] - 1, 1)
    return a[seg] + t[:, None] * (b[seg] - a[seg]), seg


def densify(points: np.ndarray, step: float) -> np.ndarray:
    """Insert vertices so that no segment is longer than ``step`` (original vertices kept)."""
    pts = np.asarray(points, dtype=np.float64)
    if pts.shape[0] < 2:
        return pts.copy()
    seg = np.linalg.norm(np.diff(pts, axis=0), axis=1)
    counts = np.maximum(np.ceil(seg / step).astype(np.int64), 1)  # sub-segments per segment
    idx = np.repeat(np.arange(seg.size), counts)
    starts = np.cumsum(counts) - counts
    t = (np.arange(idx.size) - starts[idx]) / counts[idx]
    out = pts[idx] + t[:, None] * (pts[idx + 1] - pts[idx])
    return np.vstack([out, pts[-1:]])


def relax(space: FreeSpace, points: np.ndarray, iterations: int = 10, tol: float = 1e-3) -> np.ndarray:
    """Pull interior vertices toward their neighbours' midpoint, like a string tightening.

    Red-black sweeps: odd vertices move while even ones hold still, then the reverse, so each accepted
    move is checked against fixed neighbours (both new segments via :meth:`FreeSpace.segments_valid`).
    A vertex tries the full step to the midpoint, then half, then a quarter, and stays put if all
    collide. Endpoints never move. Stops early once no vertex moves more than ``tol`` metres.
    """
    pts = np.asarray(points, dtype=np.float64).copy()
    n = pts.shape[0]
    if n < 3:
        return pts
    for _ in range(iterations):
        biggest = 0.0
        for parity in (1, 2):
            idx = np.arange(parity, n - 1, 2)
            target = 0.5 * (pts[idx - 1] + pts[idx + 1])
            todo = np.arange(idx.size)
            for frac in (1.0, 0.5, 0.25):
                if todo.size == 0:
                    break
                i = idx[todo]
                cand = pts[i] + frac * (target[todo] - pts[i])
                ok = space.segments_valid(np.vstack([pts[i - 1], cand]), np.vstack([cand, pts[i + 1]]))
                ok = ok[: i.size] & ok[i.size :]
                if ok.any():
                    biggest = max(biggest, float(np.abs(cand[ok] - pts[i[ok]]).max()))
                    pts[i[ok]] = cand[ok]
                todo = todo[~ok]
        if biggest < tol:
            break
    return pts


def tighten(space: FreeSpace, points: np.ndarray, step: float = 0.3, iterations: int = 10) -> np.ndarray:
    """Shortcut, densify to ``step``, :func:`relax`, shortcut again: a near-taut path in the same corridors.

    Shortcuts from :func:`shortcut` may only start and end at existing vertices, so a path with sparse
    vertices (a roadmap route that swings wide through a bend) keeps its swing; densifying and relaxing
    moves the vertices themselves. Every segment of the result is either checked valid or a piece of a
    segment that was, so the whole path stays in traversable cells (it passes :meth:`FreeSpace.path_clear`
    at any step) though a piece need not pass :meth:`FreeSpace.segments_valid` itself (its samples'
    squares differ). The shortcuts never lengthen the path.
    """
    pts = shortcut(space, points)
    if pts.shape[0] <= 2:
        return pts
    return shortcut(space, relax(space, densify(pts, step), iterations))


def _last_visible(space: FreeSpace, pts: np.ndarray, i: int, cand: np.ndarray, lo: int) -> tuple[int, int | None]:
    """Among increasing candidate indices: the last visible from ``i`` before the first blocked one."""
    ok = space.segments_valid(np.broadcast_to(pts[i], (cand.size, 2)), pts[cand])
    blocked = np.flatnonzero(~ok)
    if blocked.size == 0:
        return int(cand[-1]), None
    first = int(blocked[0])
    return (int(cand[first - 1]) if first > 0 else lo), int(cand[first])
