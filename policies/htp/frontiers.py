"""Frontiers with parent node-directions (paper section 4.2, "Weighted Frontier Exploration").

Every step the frontier clusters of the agent's map are recomputed (`find_frontiers_fast`, or
`planners.find_frontiers` with ``fast=False``, on the window around the explored part of the map). A cluster
that overlaps (within ``inherit_cells``) the cells of a frontier of the previous step is the same frontier
and keeps its parent; a new one gets the parent ``(i, theta_n)``: the current node ``i`` and, of
``theta - 1, theta, theta + 1`` (the 90 degree field of view spans three 30 degree node-directions), the one
nearest the bearing of its centroid from the robot. The representative frontier of a node-direction is,
among the frontiers whose parent it is, the one nearest their centre (the mean of their points). Frontiers
whose point is blacklisted (a goal the robot could not reach or resolve) or that the robot cannot reach
through known free space are left out.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import partial

import cv2
import numpy as np

from mjhot.geometry import bearing
from mjhot.grid import OccupancyGrid
from mjhot.robot import RADIUS
from planners.frontiers import Frontier, find_frontiers, frontier_mask, standable_cells
from policies.htp.graph import Localisation, TopoGraph


def find_frontiers_fast(
    grid: OccupancyGrid,
    min_size: int = 10,
    robot_radius: float = RADIUS,
    robot_xy: np.ndarray | tuple[float, float] | None = None,
    factor: int = 2,
    layers: tuple[np.ndarray, np.ndarray] | None = None,
) -> list[Frontier]:
    """`planners.find_frontiers` with its two connected-component passes run on cells ``factor`` times
    coarser: a step's cost is dominated by them on a large house's map, while the frontier cells, their sizes
    and the representative points stay at full resolution.

    Frontier cells are the same (FREE, 4-adjacent to UNKNOWN). Clusters are the 8-connected components of the
    coarse cells holding frontier cells, so frontier cells up to ``factor`` cells apart join one cluster;
    ``size`` counts fine cells. A cell is standable as in planners (FREE, farther than ``robot_radius`` from
    an occupied cell); it is reachable when its coarse cell lies in the robot's 4-connected component of
    coarse cells holding a standable cell (standable cells on two sides of a wall are at least two body radii
    apart, so pooling cannot join them through it). ``layers``: the frontier and standable masks of ``grid``
    already computed (`planners.EgoMap.layers`, cut to this window), else computed here.
    """
    if layers is not None and (layers[0].shape != grid.shape or layers[1].shape != grid.shape):
        raise ValueError(f"layers must have the grid's shape {grid.shape}, got {layers[0].shape}, {layers[1].shape}")
    mask = frontier_mask(grid) if layers is None else layers[0]
    pts = cv2.findNonZero(mask.view(np.uint8))  # (col, row) points; faster than np.nonzero here
    if pts is None:
        return []
    pts = pts.reshape(-1, 2).astype(np.int64)
    rr, cc = pts[:, 1], pts[:, 0]
    f = int(factor)
    h, w = mask.shape
    hc, wc = -(-h // f), -(-w // f)
    coarse = np.zeros((hc, wc), dtype=np.uint8)
    coarse[rr // f, cc // f] = 1
    _, labels = cv2.connectedComponents(coarse, connectivity=8, ltype=cv2.CV_32S)
    lab = labels[rr // f, cc // f]
    sizes = np.bincount(lab)
    keep = sizes[lab] >= max(int(min_size), 1)
    rr, cc, lab = rr[keep], cc[keep], lab[keep]
    if rr.size == 0:
        return []
    standable = standable_cells(grid, robot_radius) if layers is None else layers[1]
    ok = standable[rr, cc]
    if robot_xy is not None:
        pad = np.zeros((hc * f, wc * f), dtype=bool)
        pad[:h, :w] = standable
        pooled = np.zeros((hc, wc), dtype=bool)
        for dr in range(f):  # strided ORs: a reshape-and-any costs ten times more here
            for dc in range(f):
                pooled |= pad[dr::f, dc::f]
        pooled = pooled.astype(np.uint8)
        _, comp = cv2.connectedComponents(pooled, connectivity=4, ltype=cv2.CV_32S)
        r, c = (int(v) // f for v in grid.world_to_cell(np.asarray(robot_xy, dtype=np.float64)))
        mine = comp[r, c] if 0 <= r < hc and 0 <= c < wc else 0
        ok &= (comp[rr // f, cc // f] == mine) & (mine > 0)
    order = np.argsort(lab, kind="stable")
    rr, cc, lab, ok = rr[order], cc[order], lab[order], ok[order]
    starts = np.flatnonzero(np.r_[True, lab[1:] != lab[:-1]])
    ends = np.r_[starts[1:], lab.size]
    counts = ends - starts
    # Per cluster at once: the centroid (integer sums are exact, so this is each cluster's mean), each
    # cell's squared distance to it, and the nearest standable cell (the nearest cell where none is):
    # a Python loop over a large map's clusters cost more than the rest of the search.
    cen = np.stack([np.add.reduceat(rr, starts), np.add.reduceat(cc, starts)], axis=-1) / counts[:, None]
    group = np.repeat(np.arange(starts.size), counts)
    d2 = (rr - cen[group, 0]) ** 2 + (cc - cen[group, 1]) ** 2
    any_ok = np.logical_or.reduceat(ok, starts)
    key = np.where(ok | ~any_ok[group], d2, np.inf)
    best = np.lexsort((np.arange(lab.size), key, group))[starts]  # first minimum of each cluster
    cells_all = np.stack([rr, cc], axis=-1)
    centroids = grid.cell_to_world(cen)
    representatives = grid.cell_to_world(cells_all[best])
    out = [
        Frontier(
            cells=cells_all[a:b],
            size=int(b - a),
            centroid=centroids[n],
            representative=representatives[n],
            reachable=bool(any_ok[n]),
        )
        for n, (a, b) in enumerate(zip(starts.tolist(), ends.tolist(), strict=True))
    ]
    out.sort(key=lambda fr: -fr.size)
    return out


@dataclass(frozen=True)
class TrackedFrontier:
    point: np.ndarray  # world (x, y): the cluster's representative (standable) cell
    centroid: np.ndarray
    size: int
    parent: tuple[int, int]  # (node, direction)
    new: bool  # first seen this step


class FrontierTracker:
    def __init__(
        self,
        d: int = 12,
        min_size: int = 10,
        robot_radius: float = RADIUS,
        inherit_cells: int = 3,
        blacklist_radius: float = 0.6,
        fast: bool = True,
    ) -> None:
        self.d = int(d)
        self.min_size = int(min_size)
        self.robot_radius = float(robot_radius)
        self.inherit_cells = int(inherit_cells)
        self.blacklist_radius = float(blacklist_radius)
        self.fast = bool(fast)
        self._labels: np.ndarray | None = None  # global map cells -> parent id + 1 (0: no frontier)
        self._marked: np.ndarray = np.zeros((0, 2), dtype=np.int64)
        self.blacklist: list[tuple[float, float]] = []
        self.frontiers: list[TrackedFrontier] = []

    def reset(self, map_shape: tuple[int, int]) -> None:
        self._labels = np.zeros(map_shape, dtype=np.int32)
        self._marked = np.zeros((0, 2), dtype=np.int64)
        self.blacklist = []
        self.frontiers = []

    def ban(self, xy: np.ndarray | tuple[float, float]) -> None:
        """Never pick a frontier within ``blacklist_radius`` of ``xy`` again (this episode)."""
        self.blacklist.append((float(xy[0]), float(xy[1])))

    def banned(self, xy: np.ndarray) -> bool:
        return any(math.hypot(xy[0] - bx, xy[1] - by) < self.blacklist_radius for bx, by in self.blacklist)

    def update(
        self,
        window: OccupancyGrid,
        offset: tuple[int, int],
        loc: Localisation,
        pose: np.ndarray,
        graph: TopoGraph,
        layers: tuple[np.ndarray, np.ndarray] | None = None,
    ) -> list[TrackedFrontier]:
        """Recompute frontiers on ``window`` (whose cell (0, 0) is map cell ``offset``), assign parents and
        write the graph's frontier mask and representative points. ``layers``: the window's frontier and
        standable masks at ``robot_radius`` where the caller keeps them (`planners.EgoMap.layers`)."""
        if self._labels is None:
            raise RuntimeError("FrontierTracker.reset(map_shape) must be called first")
        xy = np.asarray(pose[:2], dtype=np.float64)
        finder = partial(find_frontiers_fast, layers=layers) if self.fast else find_frontiers
        found = finder(window, self.min_size, self.robot_radius, xy)
        if found and not any(f.reachable for f in found):  # the robot stands inside an inflated margin
            found = finder(window, self.min_size, self.robot_radius, None)
        r0, c0 = offset
        yaw = float(pose[2])
        assigned: list[tuple[np.ndarray, int, bool]] = []  # (map cells, parent id, new) per reachable frontier
        kept = [f for f in found if f.reachable]
        offset_rc = np.array([r0, c0])
        map_cells = [f.cells + offset_rc for f in kept]
        near = self._near_labels(map_cells)
        for f, cells in zip(kept, map_cells, strict=True):
            parent_id = self._inherited(cells, near)
            new = parent_id == 0
            if new:
                rel = bearing((xy[0], xy[1], yaw), f.centroid)
                step = int(np.clip(round(rel / (2 * math.pi / self.d)), -1, 1))
                parent_id = loc.node * self.d + (loc.direction + step) % self.d + 1
            assigned.append((cells, parent_id, new))
        # Forget last step's cells, then mark this step's.
        if self._marked.size:
            self._labels[self._marked[:, 0], self._marked[:, 1]] = 0
        out: list[TrackedFrontier] = []
        marked: list[np.ndarray] = []
        for f, (cells, parent_id, new) in zip(kept, assigned, strict=True):
            self._labels[cells[:, 0], cells[:, 1]] = parent_id
            marked.append(cells)
            if self.banned(f.representative):
                continue
            i, j = divmod(parent_id - 1, self.d)
            out.append(TrackedFrontier(f.representative, f.centroid, f.size, (int(i), int(j)), new))
        self._marked = np.concatenate(marked) if marked else np.zeros((0, 2), dtype=np.int64)
        self.frontiers = out
        self._write_graph(graph)
        return out

    def _near_labels(self, clusters: list[np.ndarray]) -> tuple[np.ndarray, int, int] | None:
        """Last step's parent ids dilated by ``inherit_cells`` (each cell: the largest id within that many
        cells), over the bounding box of this step's clusters (map cells) padded by as much, with its corner;
        None when no frontier of last step lies there. One dilation for all clusters: frontiers are sparse on
        a large map, but one per cluster cost more than the search itself."""
        assert self._labels is not None
        if not clusters or not self._marked.size:
            return None
        m = self.inherit_cells
        rows, cols = self._labels.shape
        every = np.concatenate(clusters)
        lo, hi = every.min(axis=0), every.max(axis=0)
        r0, c0 = max(int(lo[0]) - m, 0), max(int(lo[1]) - m, 0)
        r1, c1 = min(int(hi[0]) + m + 1, rows), min(int(hi[1]) + m + 1, cols)
        sub = self._labels[r0:r1, c0:c1]
        top = int(sub.max())
        if top == 0:
            return None
        # A max filter: exact in uint16 (ten times faster than float32 in cv2) while the ids fit.
        dtype = np.uint16 if top <= np.iinfo(np.uint16).max else np.float32
        return cv2.dilate(sub.astype(dtype), np.ones((2 * m + 1, 2 * m + 1), np.uint8)), r0, c0

    @staticmethod
    def _inherited(cells: np.ndarray, near: tuple[np.ndarray, int, int] | None) -> int:
        """The parent id most of last step's frontier cells within ``inherit_cells`` of ``cells`` had (0: none)."""
        if near is None:
            return 0
        dilated, r0, c0 = near
        vals = dilated[cells[:, 0] - r0, cells[:, 1] - c0].astype(np.int64)
        vals = vals[vals > 0]
        return int(np.bincount(vals).argmax()) if vals.size else 0

    def _write_graph(self, graph: TopoGraph) -> None:
        graph.frontier_mask[:] = False
        graph.representative[:] = np.nan
        groups: dict[tuple[int, int], list[np.ndarray]] = {}
        for f in self.frontiers:
            groups.setdefault(f.parent, []).append(f.point)
        for (i, j), pts in groups.items():
            if i >= graph.num_nodes:
                continue
            graph.frontier_mask[i, j] = True
            if len(pts) == 1:  # most node-directions parent one frontier: it is its own centre
                graph.representative[i, j] = pts[0]
                continue
            p = np.asarray(pts)
            centre = p.mean(axis=0)
            graph.representative[i, j] = p[int(np.argmin(np.hypot(*(p - centre).T)))]
