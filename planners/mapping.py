"""Depth images to a top-down occupancy grid: the agent's map, built as it looks around.

Camera model (MuJoCo's): ``depth[v, u]`` is planar depth in metres along the optical axis, row ``v = 0``
at the top; ``f = (H/2) / tan(fovy/2)``; the ray of pixel ``(u, v)`` is ``forward + ru * right + rv * up``
with ``ru = (u - (W-1)/2) / f`` and ``rv = ((H-1)/2 - v) / f``, so a return at depth ``d`` lies at
``camera + d * ray``. ``camera_pose = (x, y, z, yaw)``: the camera looks horizontally along ``yaw`` (no
pitch or roll), ``right = (sin yaw, -cos yaw)``.

Per update (pixels subsampled every ``stride`` rows and columns, default 2: a 256x256 frame uses
128x128 rays, which keeps walls at 5 m continuous at 5 cm cells for a 60 degree field of view):

* a *return* is a pixel with ``min_depth < d < max_depth``; ``d >= max_depth`` (the far plane, or
  beyond the range we trust) is *no return*: the ray saw nothing up to ``max_depth``;
* a return whose height lies in ``obstacle_band`` marks its cell OCCUPIED; a return below the band is
  floor; a return above it says nothing about the band;
* free space is what rays cross *inside the band* (a ray leaves the band when it rises above its top,
  and says nothing about the cells under it after that). All rays of one image column share their
  horizontal direction, so the free part of a column is one interval along it (from where the lowest
  ray enters the band to the farthest point any of its rays stays free); the column intervals form a
  fan polygon that ``cv2.fillPoly`` rasterises in one call -- no per-pixel or per-ray loop. A ray that
  ends on an obstacle stops freeing half a cell short of it, so the fan does not spill onto the wall
  face between two hit points;
* obstacle wins: cells hit by obstacle returns are OCCUPIED even if the fan covers them, and an
  OCCUPIED cell stays OCCUPIED in later updates unless ``clear_obstacles`` is set (static scenes;
  grazing rays would otherwise erode thin walls).

The grid is updated in place and keeps its extent; returns off the grid are dropped.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from mjhot.grid import FREE, OCCUPIED, UNKNOWN, OccupancyGrid
from mjhot.robot.body import BODY_BAND

_SHIFT = 8  # fixed-point bits for cv2.fillPoly vertices (1/256 cell)


@dataclass(frozen=True)
class CameraIntrinsics:
    """A pinhole camera by MuJoCo's convention: image size and vertical field of view."""

    width: int
    height: int
    fovy_deg: float

    @property
    def focal(self) -> float:
        """Focal length in pixels: ``(H/2) / tan(fovy/2)``."""
        return (self.height / 2.0) / float(np.tan(np.deg2rad(self.fovy_deg) / 2.0))

    def ray_offsets(self, stride: int = 1) -> tuple[np.ndarray, np.ndarray]:
        """Right offsets ``ru`` of columns ``0, stride, ...`` and up offsets ``rv`` of rows likewise."""
        f = self.focal
        ru = (np.arange(0, self.width, stride) - (self.width - 1) / 2.0) / f
        rv = ((self.height - 1) / 2.0 - np.arange(0, self.height, stride)) / f
        return ru, rv


@dataclass(frozen=True)
class MapUpdate:
    """What one frame changed: cells that left UNKNOWN, and obstacle returns on the grid."""

    newly_explored: int
    obstacle_points: int


def make_map_grid(lower: tuple[float, float], upper: tuple[float, float], resolution: float = 0.05) -> OccupancyGrid:
    """An all-UNKNOWN grid covering the world rectangle ``lower``-``upper`` (e.g. the house's bounds)."""
    return OccupancyGrid.covering(lower, upper, resolution, UNKNOWN)


class DepthMapper:
    """Integrates depth frames from one camera into occupancy grids (see the module docstring).

    ``free_radius`` (metres, default 0) marks UNKNOWN cells within that distance of the camera FREE on
    every update: a horizontal camera never sees the floor right under the robot, which the robot
    itself stands on.
    """

    def __init__(
        self,
        intrinsics: CameraIntrinsics,
        obstacle_band: tuple[float, float] = BODY_BAND,
        max_depth: float = 10.0,
        min_depth: float = 0.02,
        stride: int = 2,
        free_radius: float = 0.0,
        clear_obstacles: bool = False,
    ) -> None:
        lo, hi = obstacle_band
        if not lo < hi:
            raise ValueError(f"obstacle_band must be (low, high) with low < high, got {obstacle_band}")
        if not 0 <= min_depth < max_depth:
            raise ValueError(f"need 0 <= min_depth < max_depth, got {min_depth}, {max_depth}")
        if stride < 1:
            raise ValueError(f"stride must be >= 1, got {stride}")
        self.intrinsics = intrinsics
        self.obstacle_band = (float(lo), float(hi))
        self.max_depth = float(max_depth)
        self.min_depth = float(min_depth)
        self.stride = int(stride)
        self.free_radius = float(free_radius)
        self.clear_obstacles = bool(clear_obstacles)
        self._ru, self._rv = intrinsics.ray_offsets(self.stride)
        self._scale = np.sqrt(1.0 + self._ru**2)  # horizontal distance per unit planar depth, per column

    def update(
        self, grid: OccupancyGrid, depth: np.ndarray, camera_pose: tuple[float, float, float, float]
    ) -> MapUpdate:
        """Integrate one ``(H, W)`` planar depth frame taken from ``camera_pose`` into ``grid``."""
        h, w = self.intrinsics.height, self.intrinsics.width
        depth = np.asarray(depth)
        if depth.shape != (h, w):
            raise ValueError(f"depth must have shape {(h, w)} for these intrinsics, got {depth.shape}")
        return self.update_sampled(grid, depth[:: self.stride, :: self.stride], camera_pose)

    def update_sampled(
        self, grid: OccupancyGrid, depth: np.ndarray, camera_pose: tuple[float, float, float, float]
    ) -> MapUpdate:
        """:meth:`update` with the frame already sampled every ``stride`` rows and columns (a caller that
        works on those pixels anyway saves the full frame's copy)."""
        ru, rv, scale = self._ru, self._rv[:, None], self._scale
        shape = (rv.shape[0], ru.shape[0])
        if np.shape(depth) != shape:
            raise ValueError(
                f"sampled depth must have shape {shape} (every {self.stride} pixels), got {np.shape(depth)}"
            )
        x, y, zc, yaw = (float(v) for v in camera_pose)
        lo, hi = self.obstacle_band
        d = np.asarray(depth).astype(np.float64)
        valid = np.isfinite(d) & (d > self.min_depth)
        ret = valid & (d < self.max_depth)
        z = zc + rv * d
        obstacle = ret & (z >= lo) & (z <= hi)

        # Free interval of each ray in planar depth: [d_in, d_end], inside the band and before its end.
        with np.errstate(divide="ignore", invalid="ignore"):
            d_top = np.where(rv > 0, (hi - zc) / rv, np.inf)  # where a rising ray leaves the band
            d_in = np.where(zc <= hi, 0.0, np.where(rv < 0, (zc - hi) / -rv, np.inf))
        half_cell = 0.5 * grid.resolution / scale[None, :]
        d_end = np.where(ret, d - np.where(obstacle, half_cell, 0.0), self.max_depth)
        d_end = np.minimum(d_end, d_top)
        d_in = np.broadcast_to(d_in, d.shape)
        freeing = valid & (d_in < d_end)
        t_out = np.where(freeing, d_end, 0.0).max(axis=0) * scale  # per column, horizontal metres
        t_in = np.where(freeing, d_in, np.inf).min(axis=0)
        t_in = np.where(np.isfinite(t_in), t_in * scale, 0.0)

        fwd = np.array([np.cos(yaw), np.sin(yaw)])
        right = np.array([np.sin(yaw), -np.cos(yaw)])
        dirs = (fwd[None, :] + ru[:, None] * right[None, :]) / scale[:, None]  # unit, per column
        cam = np.array([x, y])
        before = grid.data == UNKNOWN  # full-grid mask only for the explored count, cheap
        self._fill_free(grid, np.vstack([cam + t_out[:, None] * dirs, (cam + t_in[:, None] * dirs)[::-1]]))

        # Floor returns are free; obstacle returns occupied (after the fan: obstacle wins).
        floor = ret & (z < lo)
        for mask, value in ((floor, FREE), (obstacle, OCCUPIED)):
            if not mask.any():
                continue
            dm = d[mask]
            cols = np.broadcast_to(ru[None, :], d.shape)[mask]
            px = x + dm * (fwd[0] + cols * right[0])
            py = y + dm * (fwd[1] + cols * right[1])
            r, c = cells_on(grid, px, py)
            if value == FREE and not self.clear_obstacles:
                keep = grid.data[r, c] != OCCUPIED
                r, c = r[keep], c[keep]
            grid.data[r, c] = value
        n_obstacle = int(obstacle.sum())
        if self.free_radius > 0:
            self._free_disc(grid, cam)
        newly = int(np.count_nonzero(before & (grid.data != UNKNOWN)))
        # The grid changed in place: drop its cached inflations (mjhot.grid caches them per radius and
        # has no public invalidation).
        grid.invalidate()
        return MapUpdate(newly, n_obstacle)

    def _fill_free(self, grid: OccupancyGrid, polygon_xy: np.ndarray) -> None:
        """Rasterise the free fan into the grid (within its bounding box only)."""
        rows, cols = grid.shape
        # Pixel coordinates: cell (r, c)'s centre at (c, r).
        pc = (polygon_xy - np.asarray(grid.origin)) / grid.resolution - 0.5
        c0 = max(int(np.floor(pc[:, 0].min())), 0)
        c1 = min(int(np.ceil(pc[:, 0].max())) + 1, cols)
        r0 = max(int(np.floor(pc[:, 1].min())), 0)
        r1 = min(int(np.ceil(pc[:, 1].max())) + 1, rows)
        if c1 <= c0 or r1 <= r0:
            return
        window = np.zeros((r1 - r0, c1 - c0), dtype=np.uint8)
        pts = np.round((pc - [c0, r0]) * (1 << _SHIFT)).astype(np.int32)
        cv2.fillPoly(window, [pts], 1, lineType=cv2.LINE_8, shift=_SHIFT)
        sub = grid.data[r0:r1, c0:c1]
        target = window.astype(bool)
        if not self.clear_obstacles:
            target &= sub != OCCUPIED
        sub[target] = FREE

    def _free_disc(self, grid: OccupancyGrid, cam: np.ndarray) -> None:
        k = int(np.ceil(self.free_radius / grid.resolution)) + 1
        r0, c0 = (int(v) for v in grid.world_to_cell(cam))
        rows, cols = grid.shape
        rlo, rhi, clo, chi = max(r0 - k, 0), min(r0 + k + 1, rows), max(c0 - k, 0), min(c0 + k + 1, cols)
        if rlo >= rhi or clo >= chi:
            return
        xs, ys = grid.cell_centres()
        dx = xs[clo:chi][None, :] - cam[0]
        dy = ys[rlo:rhi][:, None] - cam[1]
        sub = grid.data[rlo:rhi, clo:chi]
        sub[(dx**2 + dy**2 <= self.free_radius**2) & (sub == UNKNOWN)] = FREE


def cells_on(grid: OccupancyGrid, px: np.ndarray, py: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Rows and columns of the world points (``px``, ``py``) that fall on ``grid`` (``grid.world_to_cell``
    and ``grid.in_bounds`` without stacking the points: this runs on every return of every frame)."""
    col = np.floor((px - grid.origin[0]) / grid.resolution).astype(np.int64)
    row = np.floor((py - grid.origin[1]) / grid.resolution).astype(np.int64)
    rows, cols = grid.shape
    on = (row >= 0) & (row < rows) & (col >= 0) & (col < cols)
    return row[on], col[on]


def update_map(
    grid: OccupancyGrid,
    depth: np.ndarray,
    intrinsics: CameraIntrinsics,
    camera_pose: tuple[float, float, float, float],
    **kwargs: float | tuple[float, float] | bool | int,
) -> MapUpdate:
    """One-off :meth:`DepthMapper.update` (keyword arguments go to :class:`DepthMapper`)."""
    return DepthMapper(intrinsics, **kwargs).update(grid, depth, camera_pose)  # type: ignore[arg-type]
