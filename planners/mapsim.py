"""`MapSimulator`: the map an agent's `EgoMap` would build, made from the house's geometry instead of rendered
depth, for simulating (and learning) exploration without MuJoCo.

`MapSimulator.observe(pose)` is the counterpart of ``EgoMap.integrate(depth, pose)``: it writes into a real
`EgoMap` (so `layers`, `window`, `explored_box`, the planners and the frontier searches read it unchanged)
what one depth frame taken at ``pose`` would give, by ray casting through a ground-truth grid:

* one ray per image column that ``integrate`` reads (every ``stride``-th column of the camera: the same
  horizontal directions, so the same horizontal field of view and the same angular gaps between obstacle
  returns), from the camera (``EgoMap.camera_pose``), sampled every ``step`` with one ``cv2.remap`` per
  frame; where a ray first meets an obstacle is refined by bisection to a fraction of the step;
* range as the depth camera has it: ``max_depth`` is *planar* depth along the optical axis, so a ray ``ru``
  off the axis reaches ``max_depth * sqrt(1 + ru^2)`` horizontally; nothing beyond is a return;
* free space as ``integrate`` frees it: per column from where the steepest row enters the obstacle band to
  half a cell short of the column's nearest obstacle return (its occlusion cut) or to the range, rasterised
  as one fan polygon by the same ``DepthMapper`` rasteriser, never over OCCUPIED cells, and the disc of
  ``free_radius`` around the camera; writes only inside the window ``integrate`` writes;
* obstacles: the map cell each obstacle return falls in becomes OCCUPIED, as ``integrate`` marks the cell a
  depth return falls in.

The ground truth should be the geometry, finer than the map: `sensed_grid` rasterises what the robot's camera
renders in the body band (`mjhot.robot.BODY_BAND`, the band `EgoMap` maps returns in) at 1 cm. The house's
own grid (``House.grid``, 5 cm, a cell occupied when its centre is) works too, but its walls' faces lie up to
half a cell from the real ones: a depth map marks the cell a face lies in, often the free cell before the
house grid's wall (the houses' 12 cm walls, centred on cell edges, put every face 1 cm into such a cell).

2D (the default): a ray stops at the first obstacle. With ``heights`` (`sensed_tops`) the camera also sees
over obstacles lower than itself, as a depth camera does: the tops of beds, tables and sofas, and the walls
behind them, are obstacle returns too (`cast_heights`); free space still stops at a column's nearest return.
What neither gives (see `planners.mapsim_check` for the figures): what a depth camera sees under a table top
(the ground truth's prisms stand on the floor), props (masked out of the depth map, absent here), and cells
the two rasterisations round to either side of an obstacle's edge. Poses are in the truth's frame (no
odometry noise). Everything per frame is vectorised (numpy and OpenCV); nothing is random.
"""

from __future__ import annotations

import math
from dataclasses import replace

import cv2
import numpy as np

from mjhot.grid import OCCUPIED, UNKNOWN, OccupancyGrid
from mjhot.house import House
from mjhot.house.occupancy import MARGIN, rasterize
from mjhot.house.solids import GROUP_CEILING
from mjhot.robot.body import CameraConfig
from planners.egomap import EgoMap
from planners.mapping import CameraIntrinsics, MapUpdate, cells_on

HEIGHT_UNIT = 0.01  # metres per unit of the quantised heights image (uint8: up to 2.55 m, above any camera band)
# Range windows (m) rays are cast in: a ray that is done in one (it met a wall) skips the rest (most are done in
# the first, a room's size); the last reaches every ray's range.
WINDOWS_M = (3.0, math.inf)


def _seen_solids(house: House) -> list:
    """The solids the robot's camera renders (groups 0-3: walls, furniture, decor, lamps), as colliding ones
    (`rasterize` skips the others): the camera sees decor the robot passes through."""
    return [replace(s, collide=True) for s in house.solids if s.group <= GROUP_CEILING]


def sensed_grid(house: House, supersample: int = 5) -> OccupancyGrid:
    """The house as a depth camera sees it in the body band, ``supersample`` times finer than ``house.grid``:
    a fine cell is OCCUPIED when its centre lies inside, between the band's heights, a solid the robot's camera
    renders (collides or not), by the house's own rasteriser (`mjhot.house.occupancy.rasterize`).

    :param house: a generated house (`mjhot.house.generate_house`).
    :param supersample: fine cells per ``house.grid`` cell side (5: 1 cm cells at 5 cm; about 0.3 s for a
        large house, ~10 MB).
    """
    spec = house.spec
    k = int(supersample)
    if k < 1:
        raise ValueError(f"supersample must be >= 1, got {supersample}")
    return rasterize(_seen_solids(house), spec.length, spec.width, house.grid.resolution / k, spec.body_band)


def sensed_tops(house: House, supersample: int = 5) -> np.ndarray:
    """Heights (m) on `sensed_grid`'s cells (the same shape): the top of the tallest solid the camera renders
    there among those reaching into the body band, 0 where none (floor), the walls' height off the footprint.
    For `MapSimulator`'s ``heights``: each cell a prism standing on the floor (the space under a table top
    counts as solid).

    :param house: a generated house (`mjhot.house.generate_house`).
    :param supersample: as for `sensed_grid`.
    """
    spec = house.spec
    k = int(supersample)
    if k < 1:
        raise ValueError(f"supersample must be >= 1, got {supersample}")
    res = house.grid.resolution / k
    grid = OccupancyGrid.covering((-MARGIN, -MARGIN), (spec.length + MARGIN, spec.width + MARGIN), res, 0)
    tops = np.zeros(grid.shape, dtype=np.float32)
    (x0, y0), (rows, cols) = grid.origin, grid.shape
    lo, hi = spec.body_band
    # Lowest first: a taller solid sharing a cell overwrites, so each cell ends with the tallest.
    for s in sorted(_seen_solids(house), key=lambda s: s.z_range()[1]):
        z_lo, z_top = s.z_range()
        if z_top <= lo or z_lo >= hi:
            continue
        if s.kind == "cylinder":
            r = s.size[0]
            box = (s.pos[0] - r, s.pos[1] - r, s.pos[0] + r, s.pos[1] + r)
        else:
            poly = s.footprint_in_band(spec.body_band)
            if poly is None or len(poly) < 3:
                continue
            box = (*poly.min(axis=0), *poly.max(axis=0))
        c0, r0 = max(int(math.floor((box[0] - x0) / res)), 0), max(int(math.floor((box[1] - y0) / res)), 0)
        c1 = min(int(math.ceil((box[2] - x0) / res)) + 1, cols)
        r1 = min(int(math.ceil((box[3] - y0) / res)) + 1, rows)
        if c1 <= c0 or r1 <= r0:
            continue
        px = x0 + (np.arange(c0, c1) + 0.5)[None, :] * res  # cell centres, as rasterize tests them
        py = y0 + (np.arange(r0, r1) + 0.5)[:, None] * res
        if s.kind == "cylinder":
            inside = (px - s.pos[0]) ** 2 + (py - s.pos[1]) ** 2 <= s.size[0] ** 2
        else:
            inside = np.ones((r1 - r0, c1 - c0), dtype=bool)
            for (ax, ay), (bx, by) in zip(poly, np.roll(poly, -1, axis=0), strict=True):
                inside &= (bx - ax) * (py - ay) - (by - ay) * (px - ax) >= 0.0
        tops[r0:r1, c0:c1][inside] = z_top
    xs, ys = grid.cell_centres()
    outside = (xs[None, :] < 0) | (xs[None, :] > spec.length) | (ys[:, None] < 0) | (ys[:, None] > spec.width)
    tops[outside] = spec.wall_height  # rasterize marks the margin occupied: the house's shell
    return tops


def _running_max(a: np.ndarray) -> None:
    """``a[k] = max(a[:k + 1])`` along axis 0, in place, by doubling shifts: log2(K) whole-array maxima, about
    half the time of ``np.maximum.accumulate`` along the samples here (it steps one row at a time)."""
    d = 1
    while d < a.shape[0]:
        np.maximum(a[d:], a[:-d], out=a[d:])  # numpy buffers the overlapping operands
        d *= 2


class MapSimulator:
    """Fills an `EgoMap` from a ground-truth grid by ray casting (see the module docstring).

    :param truth: the ground truth: `sensed_grid` (the geometry at 1 cm), or any grid in the same world frame
        (``House.grid``; `planners.synthetic`'s maps); any resolution, any origin.
    :param ego: the map to fill; by default a new ``EgoMap(camera, max_depth=max_depth)`` (5 cm cells). Its
        camera, ``max_depth``, ``stride``, obstacle band and ``free_radius`` set what a frame reveals, as they
        do for ``integrate``.
    :param camera: the camera whose columns the rays follow (default: the map's); a different one models a
        camera the map was not built for (the tests' deliberately wrong field of view).
    :param max_depth: the range when ``ego`` is not given (HTP's ``HTPConfig.max_depth`` is 8 m).
    :param ray_stride: cast one ray every this many image columns (default: the map's ``stride``, the columns
        ``integrate`` reads; 1 casts one per image column, closing the gaps between far obstacle returns).
    :param free_margin: free space ends this many map cells short of a column's nearest return (``integrate``:
        half a cell).
    :param heights: optional truth-shaped prism heights, metres (`sensed_tops`): the camera then sees over
        obstacles lower than itself (`cast_heights`); the obstacles are the cells with a height above 0.
    :param step: metres between samples along a ray (default: half a map cell, or two truth cells if finer:
        2 cm with `sensed_grid`; the houses' thinnest obstacles, chair backs, are 5 cm across).
    :param refine: bisection steps that place where a ray first meets an obstacle (each halves the error:
        3 give ``step / 8``, so the return falls in the cell the real face lies in).
    """

    def __init__(
        self,
        truth: OccupancyGrid,
        ego: EgoMap | None = None,
        *,
        camera: CameraConfig | None = None,
        max_depth: float = 8.0,
        ray_stride: int | None = None,
        free_margin: float = 0.5,
        heights: np.ndarray | None = None,
        step: float | None = None,
        refine: int = 3,
    ) -> None:
        self.truth = truth
        self.map = ego if ego is not None else EgoMap(camera, max_depth=max_depth)
        res = self.map.resolution
        self.camera = camera or self.map.camera
        self.free_margin = float(free_margin)
        self.ray_stride = int(ray_stride or self.map.stride)
        if self.ray_stride < 1:
            raise ValueError(f"ray_stride must be >= 1, got {ray_stride}")
        self.step = float(step) if step is not None else min(0.5 * res, 2.0 * truth.resolution)
        if not 0 < self.step <= res:
            raise ValueError(f"step must be in (0, {res}] (the map's cell), got {step}")
        self.refine = int(refine)
        cam = self.camera
        self._ru = CameraIntrinsics(cam.width, cam.height, cam.fovy).ray_offsets(self.ray_stride)[0]
        self._scale = np.sqrt(1.0 + self._ru**2)  # horizontal metres per metre of planar depth, per ray
        self._t_max = self.map.max_depth * self._scale  # each ray's horizontal range
        mapper = self.map.mapper
        # Where a column's free interval starts: DepthMapper frees a ray only inside its band (topped just under
        # the camera), so the steepest downward row of the map's camera enters it a little ahead of the lens.
        mcam = self.map.camera
        rv = CameraIntrinsics(mcam.width, mcam.height, mcam.fovy).ray_offsets(mapper.stride)[1]
        zc, top = mcam.mount_height, mapper.obstacle_band[1]
        d_in = 0.0 if zc <= top else (zc - top) / -float(rv.min()) if rv.min() < 0 else math.inf
        self._t_in = d_in * self._scale
        # Samples along every ray, the same distances for all: t_k = (k + 1/2) step, up to the longest range.
        # Samples past a ray's own range (planar depth max_depth; min_depth before it) count for nothing.
        n = int(math.ceil(float(self._t_max.max()) / self.step))
        self._t = ((np.arange(n) + 0.5) * self.step).astype(np.float32)
        self._within = (self._t[:, None] <= self._t_max[None, :]) & (
            self._t[:, None] > (mapper.min_depth * self._scale)[None, :]
        )  # (K, R), sample-major as the casts scan
        self._t_cells = self._t / np.float32(truth.resolution)  # sample distances in truth cells
        self.heights: np.ndarray | None = None
        if heights is None:
            self._image = (np.asarray(truth.data) == OCCUPIED).astype(np.uint8)
        else:
            h = np.asarray(heights, dtype=np.float64)
            if h.shape != truth.shape:
                raise ValueError(f"heights must have the truth's shape {truth.shape}, got {h.shape}")
            self.heights = h
            # Quantised up (a positive height stays an obstacle); clipped at 2.55 m, above any band and camera.
            self._image = np.clip(np.ceil(h / HEIGHT_UNIT - 1e-6), 0, 255).astype(np.uint8)
            # The map camera's rows as slopes per unit planar depth, ascending (a column's rows are these over
            # its scale), the camera's height, and the band whose returns are obstacles.
            self._rv = np.sort(rv)
            self._zc = float(zc)
            self._band = (mapper.obstacle_band[0], self.map.obstacle_band[1])
            # A prism above the camera stops rays by its near side (where the ray enters the sample's cell),
            # one below by its top (where the ray leaves it): 1/t at either end of each sample.
            t = self._t.astype(np.float64)
            self._inv_near = (1.0 / np.maximum(t - 0.5 * self.step, 0.25 * self.step)).astype(np.float32)
            self._inv_far = (1.0 / (t + 0.5 * self.step)).astype(np.float32)
        self._outside = 255.0 if heights is not None else 1.0  # off the truth: an obstacle no ray sees over

    def reset(self, centre_xy: tuple[float, float]) -> None:
        """Start a new, all-UNKNOWN map centred on ``centre_xy`` (`EgoMap.reset`)."""
        self.map.reset(centre_xy)

    def directions(self, yaw: float) -> np.ndarray:
        """(R, 2) unit horizontal directions of the rays for a camera looking along ``yaw`` (left column first,
        as ``integrate`` reads the image: ``forward + ru * right``, ``right = (sin yaw, -cos yaw)``)."""
        fwd = np.array([math.cos(yaw), math.sin(yaw)])
        right = np.array([math.sin(yaw), -math.cos(yaw)])
        return (fwd[None, :] + self._ru[:, None] * right[None, :]) / self._scale[:, None]

    def _lookup(self, xy: tuple[float, float] | np.ndarray, dirs: np.ndarray, t_cells: np.ndarray) -> np.ndarray:
        """The truth image at the points ``xy + t * dirs`` (``t_cells``: (K, R) or broadcastable, in truth
        cells), by one nearest-cell ``cv2.remap``; off the truth, the outside value."""
        res = self.truth.resolution
        # remap's nearest pixel of coordinate p is round(p): p = u - 1/2 picks the cell floor(u) contains.
        u0 = np.float32((float(xy[0]) - self.truth.origin[0]) / res - 0.5)
        v0 = np.float32((float(xy[1]) - self.truth.origin[1]) / res - 0.5)
        u = u0 + t_cells * dirs[None, :, 0]
        v = v0 + t_cells * dirs[None, :, 1]
        return cv2.remap(
            self._image, u, v, cv2.INTER_NEAREST, borderMode=cv2.BORDER_CONSTANT, borderValue=self._outside
        )

    def _windows(self) -> list[tuple[int, int]]:
        """Sample ranges rays are cast in, nearest first (`WINDOWS_M`): rays done in one skip the rest."""
        n = self._t.size
        ends = [n if math.isinf(w) else min(int(math.ceil(w / self.step)), n) for w in WINDOWS_M]
        out, k0 = [], 0
        for k1 in ends:
            if k1 > k0:
                out.append((k0, k1))
                k0 = k1
        return out

    def _bisect(self, xy: tuple[float, float] | np.ndarray, dirs: np.ndarray, inside: np.ndarray) -> np.ndarray:
        """Where each ray (``dirs``, (M, 2)) enters an obstacle, given ``inside`` (M,), the distance of its
        first sample in one (the sample before is not): ``refine`` halvings of that step, the last inside."""
        hi = inside.astype(np.float64)
        if hi.size == 0:
            return hi
        lo = np.maximum(hi - self.step, 0.0)
        d32 = dirs.astype(np.float32)
        for _ in range(self.refine):
            mid = 0.5 * (lo + hi)
            hit = self._lookup(xy, d32, (mid / self.truth.resolution).astype(np.float32)[None, :])[0] > 0
            hi = np.where(hit, mid, hi)
            lo = np.where(hit, lo, mid)
        return hi

    def cast(self, xy: tuple[float, float] | np.ndarray, yaw: float) -> tuple[np.ndarray, np.ndarray]:
        """Where each ray from ``xy`` (the camera) looking along ``yaw`` first meets an obstacle, in 2D.

        :param xy: the camera's world position.
        :param yaw: the camera's heading (radians).
        :returns: ``t`` (R,), horizontal metres to the first obstacle (inf when none within the ray's range),
            and ``points`` (R, 2), the world points there (NaN where none). Off the truth counts as obstacle.
        """
        dirs = self.directions(yaw)
        d32 = dirs.astype(np.float32)
        n = dirs.shape[0]
        first_t = np.full(n, np.inf)
        active = np.arange(n)
        for k0, k1 in self._windows():
            occ = (self._lookup(xy, d32[active], self._t_cells[k0:k1, None]) > 0) & self._within[k0:k1, active]
            first = occ.argmax(axis=0)
            hit = occ[first, np.arange(active.size)]
            first_t[active[hit]] = self._t[k0 + first[hit]]
            active = active[~hit & (self._t_max[active] > self._t[k1 - 1])]
            if active.size == 0:
                break
        t = np.full(n, np.inf)
        ok = np.isfinite(first_t)
        t[ok] = self._bisect(xy, dirs[ok], first_t[ok])
        points = np.asarray(xy, dtype=np.float64)[None, :2] + t[:, None] * dirs
        return t, points

    def cast_heights(self, xy: tuple[float, float] | np.ndarray, yaw: float) -> tuple[np.ndarray, np.ndarray]:
        """The obstacle returns a depth camera at ``xy`` (height: the map camera's mount) looking along ``yaw``
        gets in a world of prisms (``heights``) on a floor, and each column's nearest one.

        A column's rays share its horizontal direction and differ in slope; a ray is stopped by the first
        prism it meets below its height. At each sample (distance ``t``) a prism of height ``h`` stops the
        rays of slope at most ``S = (h - z) / t`` (``t`` where the ray enters the sample's cell when ``h`` is
        above the camera, where it leaves it when below: side and top; the floor is a prism of height 0). The
        running maximum ``M`` of ``S`` along the column blocks every slope below it, so an obstacle sample is
        seen by the column's rows whose slopes lie in ``(M_before, S]`` and meet it inside the band. A column
        is done once ``M`` passes every slope still inside the band (a wall, or the range).

        :returns: ``t`` (R,), horizontal metres to each column's nearest obstacle return (inf: none within
            range), and ``points`` (N, 2), the world points of every obstacle return (one per seen sample; the
            nearest of each column placed by bisection).
        """
        dirs = self.directions(yaw)
        d32 = dirs.astype(np.float32)
        n = dirs.shape[0]
        zc = np.float32(self._zc)
        lo, hi = self._band
        first_t = np.full(n, np.inf)
        m_prev = np.full(n, -np.inf, dtype=np.float32)  # each column's running maximum so far
        found_ray: list[np.ndarray] = []
        found_t: list[np.ndarray] = []
        active = np.arange(n)
        for k0, k1 in self._windows():
            h = self._lookup(xy, d32[active], self._t_cells[k0:k1, None]).astype(np.float32) * np.float32(HEIGHT_UNIT)
            slope = (h - zc) * np.where(h > zc, self._inv_near[k0:k1, None], self._inv_far[k0:k1, None])
            slope[~self._within[k0:k1, active]] = -np.inf
            before = np.empty_like(slope)  # the running maximum before each sample
            before[0] = m_prev[active]
            before[1:] = slope[:-1]
            _running_max(before)
            kk, ai = np.nonzero((h > 0) & (slope > before))
            if ai.size:
                tt = self._t[k0 + kk].astype(np.float64)
                ray = active[ai]
                sc = self._scale[ray]
                # The rows (slopes per unit planar depth: horizontal slope x scale) that reach the sample
                # unblocked, below its top, and meet it inside the band.
                a = np.maximum(before[kk, ai], (lo - self._zc) / tt) * sc
                b = np.minimum(slope[kk, ai], (hi - self._zc) / tt) * sc
                seen = np.searchsorted(self._rv, b, side="right") > np.searchsorted(self._rv, a, side="right")
                if seen.any():
                    np.minimum.at(first_t, ray[seen], tt[seen])
                    found_ray.append(ray[seen])
                    found_t.append(tt[seen])
            m_end = np.maximum(before[-1], slope[-1])
            m_prev[active] = m_end
            t_end = float(self._t[k1 - 1])
            active = active[(m_end < (hi - self._zc) / t_end) & (self._t_max[active] > t_end)]
            if active.size == 0:
                break
        t = np.full(n, np.inf)
        ok = np.isfinite(first_t)
        t[ok] = self._bisect(xy, dirs[ok], first_t[ok])
        xy0 = np.asarray(xy, dtype=np.float64)[None, :2]
        if found_ray:
            rays, ts = np.concatenate(found_ray), np.concatenate(found_t)
            # Each column's nearest return where bisection put it; the others at their samples.
            ts = np.where(ts == first_t[rays], t[rays], ts)
            points = xy0 + ts[:, None] * dirs[rays]
        else:
            points = np.zeros((0, 2))
        return t, points

    def observe(self, pose: np.ndarray | tuple[float, float, float]) -> MapUpdate:
        """Add what a depth frame at base pose ``pose`` (x, y, yaw, in the truth's frame) would add to the map
        (``EgoMap.integrate`` without the frame): free fan, obstacle cells, the body's disc."""
        ego = self.map
        grid = ego.require()
        res = grid.resolution
        cam = ego.camera_pose(np.asarray(pose, dtype=np.float64))
        cam_xy = np.array(cam[:2])
        view, box = ego.window_around(cam_xy[None, :], ego.max_depth + 2 * res)
        dirs = self.directions(cam[3])
        if self.heights is None:
            t_hit, points = self.cast(cam_xy, cam[3])
            points = points[np.isfinite(t_hit)]
        else:
            t_hit, points = self.cast_heights(cam_xy, cam[3])
        ret = np.isfinite(t_hit)
        t_out = np.where(ret, t_hit - self.free_margin * res, self._t_max)
        freeing = t_out > self._t_in
        t_out = np.where(freeing, t_out, 0.0)
        t_in = np.where(freeing, self._t_in, 0.0)
        polygon = np.concatenate([cam_xy + t_out[:, None] * dirs, (cam_xy + t_in[:, None] * dirs)[::-1]])
        hr, hc = cells_on(view, points[:, 0], points[:, 1])

        # Every write lies in the box of the fan, the return cells and the body's disc: compare only there for
        # what changed (the layers' refresh and the explored box need it; the whole window is far larger).
        lo_xy, hi_xy = polygon.min(axis=0), polygon.max(axis=0)
        reach = ego.mapper.free_radius + res
        r0 = int(math.floor((min(lo_xy[1], cam_xy[1] - reach) - view.origin[1]) / res)) - 2
        r1 = int(math.ceil((max(hi_xy[1], cam_xy[1] + reach) - view.origin[1]) / res)) + 3
        c0 = int(math.floor((min(lo_xy[0], cam_xy[0] - reach) - view.origin[0]) / res)) - 2
        c1 = int(math.ceil((max(hi_xy[0], cam_xy[0] + reach) - view.origin[0]) / res)) + 3
        if hr.size:  # obstacles seen over lower ones lie beyond the fan
            r0, r1 = min(r0, int(hr.min())), max(r1, int(hr.max()) + 1)
            c0, c1 = min(c0, int(hc.min())), max(c1, int(hc.max()) + 1)
        r0, c0, r1, c1 = max(r0, 0), max(c0, 0), min(r1, view.shape[0]), min(c1, view.shape[1])
        if r1 <= r0 or c1 <= c0:
            return MapUpdate(0, 0)
        before = view.data[r0:r1, c0:c1].copy()

        # The same rasteriser and body disc as integrate's DepthMapper, so a simulated fan covers the cells a
        # rendered one would (the polygon, not the rasteriser, is what the simulator replaces). integrate
        # also frees the cells of floor returns; those lie inside the fan but for slivers along its edges (a
        # few cells a house in the check), not worth their cost here.
        if freeing.any():
            ego.mapper._fill_free(view, polygon)
        view.data[hr, hc] = OCCUPIED
        if ego.mapper.free_radius > 0:
            ego.mapper._free_disc(view, cam_xy)
        grid.invalidate()  # cached inflations of the map are stale

        after = view.data[r0:r1, c0:c1]
        changed = before != after
        rows = np.flatnonzero(changed.any(axis=1))
        if rows.size == 0:
            return MapUpdate(0, int(hr.size))
        newly = int(np.count_nonzero(changed & (before == UNKNOWN)))
        cols = np.flatnonzero(changed.any(axis=0))
        wrote = (
            box[0] + r0 + int(rows[0]),
            box[1] + c0 + int(cols[0]),
            box[0] + r0 + int(rows[-1]) + 1,
            box[1] + c0 + int(cols[-1]) + 1,
        )
        ego.invalidate(wrote)
        # Every changed cell is now known, and cells known before are in the box already.
        e = ego.explored_box
        ego.explored_box = (
            wrote if e is None else (min(e[0], wrote[0]), min(e[1], wrote[1]), max(e[2], wrote[2]), max(e[3], wrote[3]))
        )
        return MapUpdate(newly, int(hr.size))
