"""`EgoMap`: the occupancy map an agent builds from its own depth frames and odometry (never the house's
grid), shared by `policies.pointnav.PointNavAgent` and HTP (`policies.htp`)."""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from mjhot.grid import FREE, OCCUPIED, UNKNOWN, OccupancyGrid
from mjhot.robot.body import BODY_BAND, CAMERA_FORWARD, RADIUS, CameraConfig
from planners.frontiers import frontier_mask, standable_cells
from planners.mapping import CameraIntrinsics, DepthMapper, MapUpdate, cells_on
from planners.path import Path


class EgoMap:
    """The agent's occupancy map from depth frames and odometry poses, built with `planners.DepthMapper`.

    A ``size_m`` square at ``resolution`` centred on the first pose given to `reset` (its origin snapped
    to multiples of ``resolution``, so its cells line up with any grid whose origin lies on that lattice,
    such as a house's). Each frame updates only the window of cells within ``max_depth`` of the camera.
    ``explored_box`` is the bounding box (row0, col0, row1, col1), end exclusive, of every explored cell.

    Obstacles are returns in ``obstacle_band`` (the robot's body, 0.05-1.0 m), as the ground truth's. Free
    space is stricter than DepthMapper's default, because a ray crossing a cell at one height proves nothing
    about the band below it:

    * ``free_below_camera``: only rays at or below the camera free cells (DepthMapper runs with its band
      topped just under the camera; rays rising through the band's top slice would free counter tops);
    * ``occlusion_cut``: in each image column, pixels farther (horizontally) than the column's nearest
      obstacle return are withheld from DepthMapper, so free space stops at the first obstacle a column
      sees (rays passing over a bed or a table top would otherwise free its footprint, and rays under a
      table the floor beneath it). Their obstacle returns still count. Cells beyond a low obstacle stay
      unknown until seen from elsewhere, which costs an optimistic planner nothing.

    ``integrate(..., ignore=mask)`` leaves out the masked pixels (HTP's prop pixels: props do not collide,
    and a picked object must not leave an obstacle behind). `window` / `box_around` give views of the
    shared cells; planners and frontier searches work on the window around ``explored_box``, which keeps
    their cost to the explored part of a large house.
    """

    def __init__(
        self,
        camera: CameraConfig | None = None,
        resolution: float = 0.05,
        size_m: float = 100.0,
        max_depth: float = 8.0,
        stride: int = 2,
        obstacle_band: tuple[float, float] = BODY_BAND,
        free_radius: float = RADIUS + 0.05,
        free_below_camera: bool = True,
        occlusion_cut: bool = True,
    ) -> None:
        self.camera = camera or CameraConfig()
        self.resolution = float(resolution)
        self.size_m = float(size_m)
        self.max_depth = float(max_depth)
        self.stride = int(stride)
        lo, hi = (float(v) for v in obstacle_band)
        self.obstacle_band = (lo, hi)
        self.occlusion_cut = bool(occlusion_cut)
        free_top = min(hi, self.camera.mount_height - 0.02) if free_below_camera else hi
        intrinsics = CameraIntrinsics(self.camera.width, self.camera.height, self.camera.fovy)
        self._ru, self._rv = intrinsics.ray_offsets(1)
        self._scale = np.sqrt(1.0 + self._ru**2)  # horizontal distance per unit planar depth, per column
        self.mapper = DepthMapper(
            intrinsics,
            obstacle_band=(lo, free_top),
            max_depth=max_depth,
            stride=stride,
            free_radius=free_radius,
        )
        self.grid: OccupancyGrid | None = None
        self.explored_box: tuple[int, int, int, int] | None = None
        self._touched: tuple[int, int, int, int] | None = None  # every cell written since reset lies in it
        self._layers: dict[float, _Layers] = {}

    def reset(self, centre_xy: tuple[float, float]) -> None:
        n = int(math.ceil(self.size_m / self.resolution))
        res = self.resolution
        origin = tuple(math.floor((c - n * res / 2) / res) * res for c in centre_xy)
        self.grid = OccupancyGrid.empty(origin, (n, n), res, UNKNOWN)  # type: ignore[arg-type]
        self.explored_box = None
        self._touched = None
        self._layers = {}

    def layers(self, robot_radius: float = RADIUS) -> tuple[np.ndarray, np.ndarray]:
        """The whole map's frontier cells (`planners.frontiers.frontier_mask`) and the cells the robot's
        centre may occupy (`planners.frontiers.standable_cells` at ``robot_radius``, without the
        reachability test): boolean arrays of the map's shape, the same as those functions give on the
        map, kept up to date by recomputing only around the cells written since they were last asked for
        (a frame changes the cells within ``max_depth`` of the camera; the map is far larger). Read-only; after
        writing ``grid`` directly, call `invalidate`."""
        grid = self.require()
        key = float(robot_radius)
        layer = self._layers.get(key)
        if layer is None:  # an all-UNKNOWN map has neither: start empty, then bring in what was written
            layer = self._layers[key] = _Layers(np.zeros(grid.shape, bool), np.zeros(grid.shape, bool), self._touched)
        if layer.stale is not None:
            self._refresh(layer.frontier, layer.stale, 1, frontier_mask)
            k = max(int(math.floor(key / grid.resolution)), 0)
            self._refresh(layer.standable, layer.stale, k, lambda g: standable_cells(g, key))
            layer.stale = None
        return _read_only(layer.frontier), _read_only(layer.standable)

    def _refresh(
        self, out: np.ndarray, box: tuple[int, int, int, int], reach: int, layer: Callable[[OccupancyGrid], np.ndarray]
    ) -> None:
        """Recompute ``out`` = ``layer(grid)`` where it may have changed: a layer whose cells depend on the cells
        within ``reach`` of them changes only within ``reach`` of ``box``, and is computed there from the cells
        within ``2 * reach`` (the map's own edge bounds both, as it bounds ``layer`` on the whole map)."""
        rows, cols = self.require().shape
        r0, c0, r1, c1 = box
        i0, j0 = max(r0 - 2 * reach, 0), max(c0 - 2 * reach, 0)
        o0, p0, o1, p1 = max(r0 - reach, 0), max(c0 - reach, 0), min(r1 + reach, rows), min(c1 + reach, cols)
        computed = layer(self.window((i0, j0, r1 + 2 * reach, c1 + 2 * reach)))
        out[o0:o1, p0:p1] = computed[o0 - i0 : o1 - i0, p0 - j0 : p1 - j0]

    def invalidate(self, box: tuple[int, int, int, int] | None = None) -> None:
        """Cells of ``grid`` were written directly, not by `integrate` or `mark_bump` (a test's or a user's
        map): recompute the layers there next time (``box``: map rows r0:r1, columns c0:c1; None: the whole
        map). `integrate` and `mark_bump` track what they write themselves."""
        grid = self.require()
        self._wrote((0, 0, *grid.shape) if box is None else box)

    def _wrote(self, box: tuple[int, int, int, int]) -> None:
        """Cells in ``box`` (map rows r0:r1, columns c0:c1) may have changed."""
        self._touched = _union(self._touched, box)
        for layer in self._layers.values():
            layer.stale = _union(layer.stale, box)

    def require(self) -> OccupancyGrid:
        if self.grid is None:
            raise RuntimeError("EgoMap.reset(centre_xy) must be called before the map is used")
        return self.grid

    def window(self, box: tuple[int, int, int, int]) -> OccupancyGrid:
        """A view (shared cells) of rows box[0]:box[2] and columns box[1]:box[3], clipped to the map."""
        grid = self.require()
        rows, cols = grid.shape
        r0, c0, r1, c1 = max(box[0], 0), max(box[1], 0), min(box[2], rows), min(box[3], cols)
        res = grid.resolution
        return OccupancyGrid(grid.data[r0:r1, c0:c1], (grid.origin[0] + c0 * res, grid.origin[1] + r0 * res), res)

    def box_around(self, points: np.ndarray, pad: float, explored: bool = True) -> tuple[int, int, int, int]:
        """The cell box covering ``points`` (world, (N, 2)), and with ``explored`` the explored box too,
        padded by ``pad`` metres and clipped to the map."""
        grid = self.require()
        pts = np.asarray(points, dtype=np.float64).reshape(-1, 2)
        k = int(math.ceil(pad / grid.resolution))
        if pts.shape[0] == 1:  # the robot's position, every step: no reductions over one row
            r0, c0 = (int(v) for v in grid.world_to_cell(pts[0]))
            r1, c1 = r0 + 1, c0 + 1
        else:
            rc = grid.world_to_cell(pts)
            r0, c0 = int(rc[:, 0].min()), int(rc[:, 1].min())
            r1, c1 = int(rc[:, 0].max()) + 1, int(rc[:, 1].max()) + 1
        if explored and self.explored_box is not None:
            e = self.explored_box
            r0, c0, r1, c1 = min(r0, e[0]), min(c0, e[1]), max(r1, e[2]), max(c1, e[3])
        rows, cols = grid.shape
        return (max(r0 - k, 0), max(c0 - k, 0), min(r1 + k, rows), min(c1 + k, cols))

    def window_around(self, points: np.ndarray, pad: float) -> tuple[OccupancyGrid, tuple[int, int, int, int]]:
        """The view covering ``points`` (world, (N, 2)) padded by ``pad`` metres, and its cell box."""
        box = self.box_around(points, pad, explored=False)
        return self.window(box), box

    def camera_pose(self, pose: np.ndarray) -> tuple[float, float, float, float]:
        x, y, yaw = (float(v) for v in pose[:3])
        h = self.camera.mount_height
        return (x + CAMERA_FORWARD * math.cos(yaw), y + CAMERA_FORWARD * math.sin(yaw), h, yaw)

    def integrate(self, depth: np.ndarray, pose: np.ndarray, ignore: np.ndarray | None = None) -> MapUpdate:
        """Add one depth frame taken at base pose ``pose`` (x, y, yaw); ``ignore`` masks pixels to leave out."""
        cam = self.camera_pose(pose)
        view, box = self.window_around(np.array([cam[:2]]), self.max_depth + 2 * self.resolution)
        depth = np.asarray(depth)
        if depth.shape != (self.camera.height, self.camera.width):
            raise ValueError(
                f"depth must be {self.camera.height}x{self.camera.width} for this map's camera, got {depth.shape}"
            )
        # DepthMapper reads every `stride`-th row and column; the occlusion cut needs every row of those
        # columns (a column's nearest obstacle), and nothing reads the other columns.
        k = self.stride
        d = np.array(depth[:, ::k], dtype=np.float64)
        if ignore is not None and ignore.any():
            d[ignore[:, ::k]] = np.nan
        z = cam[2] + self._rv[:, None] * d
        lo, hi = self.obstacle_band
        with np.errstate(invalid="ignore"):
            hit = np.isfinite(d) & (d > self.mapper.min_depth) & (d < self.max_depth) & (z >= lo) & (z <= hi)
        masked = d
        if self.occlusion_cut and hit.any():
            t = d * self._scale[None, ::k]
            nearest = np.where(hit, t, np.inf).min(axis=0)
            with np.errstate(invalid="ignore"):
                masked = np.where(t > nearest[None, :] + 1e-6, np.nan, d)
        before = view.data.copy() if self._layers else None
        update = self.mapper.update_sampled(view, masked[::k], cam)
        self._mark_obstacles(view, d[::k], hit[::k], cam)
        self._grow_box(view, box)
        # The mapper and the obstacles write inside the view only; the layers need only the cells that
        # changed, a fraction of the view (the part of the field of view the last move revealed).
        changed = _nonzero_box(view.data != before) if before is not None else (0, 0, *view.shape)
        if changed is not None:
            self._wrote(_shift(changed, box))
        return update

    def _mark_obstacles(
        self, view: OccupancyGrid, d: np.ndarray, hit: np.ndarray, cam: tuple[float, float, float, float]
    ) -> None:
        """Obstacle returns (``hit``, on the pixels DepthMapper samples: ``d`` and ``hit`` are every
        ``stride``-th row and column) mark their cells OCCUPIED."""
        if not hit.any():
            return
        x, y, _, yaw = cam
        dm = d[hit]
        ru = np.broadcast_to(self._ru[:: self.stride][None, :], d.shape)[hit]
        c, s = math.cos(yaw), math.sin(yaw)
        row, col = cells_on(view, x + dm * (c + ru * s), y + dm * (s - ru * c))
        view.data[row, col] = OCCUPIED
        view.invalidate()

    def _grow_box(self, view: OccupancyGrid, box: tuple[int, int, int, int]) -> None:
        known = _nonzero_box(view.data != UNKNOWN)
        if known is not None:
            self.explored_box = _union(self.explored_box, _shift(known, box))

    def path_blocked(self, path: Path, xy: np.ndarray, radius: float, points_ahead: int | None = None) -> bool:
        """Whether the map now shows an obstacle within ``radius`` (the clearance ``path`` was planned with)
        of the rest of ``path`` from its point nearest ``xy`` (the next ``points_ahead`` 5 cm points, or all).
        Points within 0.3 m of the robot, or of a goal the planner snapped, are skipped: they may sit in the
        inflated margin."""
        if self.grid is None:
            return False
        pts = path.resampled(0.05)
        i = int(np.argmin(np.hypot(*(pts - xy[:2]).T)))
        rest = pts[i:] if points_ahead is None else pts[i : i + points_ahead]
        rest = rest[np.hypot(*(rest - xy[:2]).T) > 0.3]
        if path.goal_snapped:
            rest = rest[np.hypot(*(rest - path.goal).T) > 0.3]
        if rest.shape[0] == 0:
            return False
        view, _ = self.window_around(rest, radius + 0.1)
        if not (view.data == OCCUPIED).any():
            return False
        rc = view.world_to_cell(rest)
        return bool((view.clearance()[rc[:, 0], rc[:, 1]] < radius).any())

    def mark_bump(self, pose: np.ndarray, reach: float = 0.12, half_angle_deg: float = 30.0) -> int:
        """Mark OCCUPIED the arc of cells just ahead of the robot's body (after a FORWARD that did not
        move): from the body's edge to ``reach`` beyond it, ``half_angle_deg`` either side of the heading."""
        grid = self.require()
        x, y, yaw = (float(v) for v in pose[:3])
        radii = np.arange(RADIUS + 0.02, RADIUS + reach + 1e-9, grid.resolution / 2)
        angles = yaw + np.radians(np.linspace(-half_angle_deg, half_angle_deg, 13))
        pts = np.stack(
            [x + radii[:, None] * np.cos(angles)[None, :], y + radii[:, None] * np.sin(angles)[None, :]], axis=-1
        ).reshape(-1, 2)
        rc = grid.world_to_cell(pts)
        rc = rc[grid.in_bounds(rc)]
        grid.data[rc[:, 0], rc[:, 1]] = OCCUPIED
        grid.invalidate()
        if rc.size:
            lo, hi = rc.min(axis=0), rc.max(axis=0)
            self._wrote((int(lo[0]), int(lo[1]), int(hi[0]) + 1, int(hi[1]) + 1))
        return int(rc.shape[0])

    def observed_agreement(self, truth: OccupancyGrid, lenient_boundary: bool = True) -> dict[str, float]:
        """How the cells this map calls FREE or OCCUPIED agree with ``truth`` (a ground-truth grid).

        Cells are compared at their centres. With ``lenient_boundary`` a mapped cell also agrees when any
        ground-truth cell in its 3x3 neighbourhood has the mapped value (a cell within one cell of a
        ground-truth free/occupied boundary: the rasterisers of the two grids may round an edge to
        either side). Mapped cells off ``truth`` count as disagreeing.
        """
        grid = self.require()
        rr, cc = np.nonzero(grid.data != UNKNOWN)
        vals = grid.data[rr, cc]
        xy = grid.cell_to_world(np.stack([rr, cc], axis=-1))
        trc = truth.world_to_cell(xy)
        inside = truth.in_bounds(trc)
        agree = np.zeros(rr.size, dtype=bool)
        t = truth.data == OCCUPIED
        tr, tc = trc[inside, 0], trc[inside, 1]
        mapped_occ = vals[inside] == OCCUPIED
        agree_in = t[tr, tc] == mapped_occ
        if lenient_boundary:
            pad_occ = np.pad(t, 1, constant_values=False)
            any_occ = np.zeros(tr.size, dtype=bool)
            any_free = np.zeros(tr.size, dtype=bool)
            for dr in (-1, 0, 1):
                for dc in (-1, 0, 1):
                    v = pad_occ[tr + 1 + dr, tc + 1 + dc]
                    any_occ |= v
                    any_free |= ~v
            agree_in = np.where(mapped_occ, any_occ, any_free)
        agree[inside] = agree_in
        free = vals == FREE
        occ = vals == OCCUPIED
        return {
            "observed_cells": int(rr.size),
            "agreement": float(agree.mean()) if rr.size else float("nan"),
            "free_agreement": float(agree[free].mean()) if free.any() else float("nan"),
            "occupied_agreement": float(agree[occ].mean()) if occ.any() else float("nan"),
            "off_truth_cells": int((~inside).sum()),
        }


@dataclass
class _Layers:
    frontier: np.ndarray
    standable: np.ndarray
    stale: tuple[int, int, int, int] | None  # the cells written since the arrays were brought up to date


def _nonzero_box(mask: np.ndarray) -> tuple[int, int, int, int] | None:
    """The bounding box (r0, c0, r1, c1), end exclusive, of ``mask``'s true cells; None if there are none."""
    rows = np.flatnonzero(mask.any(axis=1))
    if rows.size == 0:
        return None
    cols = np.flatnonzero(mask.any(axis=0))
    return int(rows[0]), int(cols[0]), int(rows[-1]) + 1, int(cols[-1]) + 1


def _shift(box: tuple[int, int, int, int], window: tuple[int, int, int, int]) -> tuple[int, int, int, int]:
    """``box`` in the cells of ``window`` (a box of the map) -> the same box in map cells."""
    return box[0] + window[0], box[1] + window[1], box[2] + window[0], box[3] + window[1]


def _union(a: tuple[int, int, int, int] | None, b: tuple[int, int, int, int]) -> tuple[int, int, int, int]:
    return b if a is None else (min(a[0], b[0]), min(a[1], b[1]), max(a[2], b[2]), max(a[3], b[3]))


def _read_only(a: np.ndarray) -> np.ndarray:
    view = a.view()
    view.flags.writeable = False
    return view
