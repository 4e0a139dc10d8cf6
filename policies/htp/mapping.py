"""`AgentMap`: the occupancy map HTP builds from its own depth frames and odometry (never the house's grid).

A fixed square of ``size_m`` centred on the episode's first pose, at ``resolution``, updated through
`planners.DepthMapper` on the window of cells within ``max_depth`` of the camera. Free space is stricter than
DepthMapper's default because a ray crossing a cell at one height proves nothing about the band below it:

* only rays at or below the camera free cells (the mapper's band is topped just under the camera, so rays
  rising through the band's top slice do not free counter tops);
* in each image column, pixels farther than the column's nearest obstacle return are withheld, so free space
  stops at the first obstacle a column sees (rays over a bed or under a table would free its footprint);
* pixels the segmenter labels as props are withheld too: props do not collide (`mjhot.props`), and a
  picked object must not leave an obstacle behind on the map.

``explored_box`` (row0, col0, row1, col1, end exclusive) bounds every explored cell; frontiers and plans work
on the window around it, which keeps their cost to the explored part of a large house.
"""

from __future__ import annotations

import math

import numpy as np

from mjhot.grid import OCCUPIED, UNKNOWN, OccupancyGrid
from mjhot.robot import RADIUS, CameraConfig
from mjhot.robot.entity import CAMERA_FORWARD
from planners.mapping import CameraIntrinsics, DepthMapper


class AgentMap:
    def __init__(
        self,
        camera: CameraConfig | None = None,
        resolution: float = 0.05,
        size_m: float = 100.0,
        max_depth: float = 8.0,
        stride: int = 2,
        obstacle_band: tuple[float, float] = (0.05, 1.0),
    ) -> None:
        self.camera = camera or CameraConfig()
        self.resolution = float(resolution)
        self.size_m = float(size_m)
        self.max_depth = float(max_depth)
        self.stride = int(stride)
        self.obstacle_band = (float(obstacle_band[0]), float(obstacle_band[1]))
        intrinsics = CameraIntrinsics(self.camera.width, self.camera.height, self.camera.fovy)
        self._ru, self._rv = intrinsics.ray_offsets(1)
        self._scale = np.sqrt(1.0 + self._ru**2)  # horizontal distance per unit planar depth, per column
        free_top = min(self.obstacle_band[1], self.camera.mount_height - 0.02)
        self.mapper = DepthMapper(
            intrinsics,
            obstacle_band=(self.obstacle_band[0], free_top),
            max_depth=max_depth,
            stride=stride,
            free_radius=RADIUS + 0.05,
        )
        self.grid: OccupancyGrid | None = None
        self.explored_box: tuple[int, int, int, int] | None = None

    def reset(self, centre_xy: tuple[float, float]) -> None:
        n = int(math.ceil(self.size_m / self.resolution))
        res = self.resolution
        origin = tuple(math.floor((c - n * res / 2) / res) * res for c in centre_xy)
        self.grid = OccupancyGrid.empty(origin, (n, n), res, UNKNOWN)  # type: ignore[arg-type]
        self.explored_box = None

    def require(self) -> OccupancyGrid:
        if self.grid is None:
            raise RuntimeError("AgentMap.reset(centre_xy) must be called before the map is used")
        return self.grid

    # -- windows ------------------------------------------------------------------------------------
    def window(self, box: tuple[int, int, int, int]) -> OccupancyGrid:
        """A view (shared cells) of rows box[0]:box[2], columns box[1]:box[3], clipped to the map."""
        grid = self.require()
        rows, cols = grid.shape
        r0, c0, r1, c1 = max(box[0], 0), max(box[1], 0), min(box[2], rows), min(box[3], cols)
        res = grid.resolution
        return OccupancyGrid(grid.data[r0:r1, c0:c1], (grid.origin[0] + c0 * res, grid.origin[1] + r0 * res), res)

    def box_around(self, points: np.ndarray, pad: float, explored: bool = True) -> tuple[int, int, int, int]:
        """The cell box covering ``points`` (and the explored box) padded by ``pad`` metres, clipped."""
        grid = self.require()
        rc = grid.world_to_cell(np.asarray(points, dtype=np.float64).reshape(-1, 2))
        k = int(math.ceil(pad / grid.resolution))
        r0, c0 = int(rc[:, 0].min()), int(rc[:, 1].min())
        r1, c1 = int(rc[:, 0].max()) + 1, int(rc[:, 1].max()) + 1
        if explored and self.explored_box is not None:
            e = self.explored_box
            r0, c0, r1, c1 = min(r0, e[0]), min(c0, e[1]), max(r1, e[2]), max(c1, e[3])
        rows, cols = grid.shape
        return (max(r0 - k, 0), max(c0 - k, 0), min(r1 + k, rows), min(c1 + k, cols))

    # -- updates ------------------------------------------------------------------------------------
    def camera_pose(self, pose: np.ndarray) -> tuple[float, float, float, float]:
        x, y, yaw = (float(v) for v in pose[:3])
        return (x + CAMERA_FORWARD * math.cos(yaw), y + CAMERA_FORWARD * math.sin(yaw), self.camera.mount_height, yaw)

    def integrate(self, depth: np.ndarray, pose: np.ndarray, ignore: np.ndarray | None = None) -> int:
        """Add one depth frame taken at base pose (x, y, yaw); ``ignore`` masks pixels to leave out (props).
        Returns the number of newly explored cells."""
        grid = self.require()
        cam = self.camera_pose(pose)
        rc = grid.world_to_cell(np.array(cam[:2]))
        k = int(math.ceil((self.max_depth + 0.1) / grid.resolution))
        box = (int(rc[0]) - k, int(rc[1]) - k, int(rc[0]) + k + 1, int(rc[1]) + k + 1)
        view = self.window(box)
        d = np.array(depth, dtype=np.float64)
        if ignore is not None and ignore.any():
            d[ignore] = np.nan
        z = cam[2] + self._rv[:, None] * d
        lo, hi = self.obstacle_band
        with np.errstate(invalid="ignore"):
            hit = np.isfinite(d) & (d > self.mapper.min_depth) & (d < self.max_depth) & (z >= lo) & (z <= hi)
        masked = d
        if hit.any():
            t = d * self._scale[None, :]
            nearest = np.where(hit, t, np.inf).min(axis=0)
            with np.errstate(invalid="ignore"):
                masked = np.where(t > nearest[None, :] + 1e-6, np.nan, d)
        update = self.mapper.update(view, masked, cam)
        self._mark_obstacles(view, d, hit, cam)
        self._grow_box(view, box)
        return update.newly_explored

    def _mark_obstacles(self, view: OccupancyGrid, d: np.ndarray, hit: np.ndarray, cam: tuple) -> None:
        """Obstacle returns beyond a column's nearest one (cut from the mapper's input) still mark cells."""
        s = self.stride
        d, hit = d[::s, ::s], hit[::s, ::s]
        if not hit.any():
            return
        x, y, _, yaw = cam
        dm = d[hit]
        ru = np.broadcast_to(self._ru[::s][None, :], d.shape)[hit]
        c, sn = math.cos(yaw), math.sin(yaw)
        rc = view.world_to_cell(np.stack([x + dm * (c + ru * sn), y + dm * (sn - ru * c)], axis=-1))
        rc = rc[view.in_bounds(rc)]
        view.data[rc[:, 0], rc[:, 1]] = OCCUPIED
        view.invalidate()

    def _grow_box(self, view: OccupancyGrid, box: tuple[int, int, int, int]) -> None:
        known = view.data != UNKNOWN
        rows = np.flatnonzero(known.any(axis=1))
        if rows.size == 0:
            return
        cols = np.flatnonzero(known.any(axis=0))
        r0, c0 = max(box[0], 0), max(box[1], 0)
        new = (r0 + int(rows[0]), c0 + int(cols[0]), r0 + int(rows[-1]) + 1, c0 + int(cols[-1]) + 1)
        old = self.explored_box
        self.explored_box = (
            new if old is None else (min(old[0], new[0]), min(old[1], new[1]), max(old[2], new[2]), max(old[3], new[3]))
        )

    def mark_bump(self, pose: np.ndarray, reach: float = 0.12, half_angle_deg: float = 30.0) -> None:
        """Mark OCCUPIED the arc just ahead of the body after a FORWARD that did not move: obstacles the
        camera cannot see (low, or right under it) still stop the robot."""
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
