"""The house's ground-truth occupancy grid: a cell is occupied when its centre lies inside the cross-section,
between the heights of the robot's body, of a solid the robot collides with.

The centre rule matches a vertical ray cast through the cell centre exactly, which is how the tests check
the grid against MuJoCo (`mj_ray`).
"""

from __future__ import annotations

import numpy as np

from mjhot.grid import FREE, OCCUPIED, OccupancyGrid
from mjhot.house.solids import Solid

MARGIN = 0.5  # grid margin around the footprint (m)


def _mark_polygon(occ: np.ndarray, grid: OccupancyGrid, xs: np.ndarray, ys: np.ndarray, poly: np.ndarray) -> None:
    """Set cells whose centres lie inside the convex counter-clockwise polygon ``poly``."""
    res, (ox, oy) = grid.resolution, grid.origin
    c0 = max(int(np.floor((poly[:, 0].min() - ox) / res)), 0)
    c1 = min(int(np.ceil((poly[:, 0].max() - ox) / res)) + 1, occ.shape[1])
    r0 = max(int(np.floor((poly[:, 1].min() - oy) / res)), 0)
    r1 = min(int(np.ceil((poly[:, 1].max() - oy) / res)) + 1, occ.shape[0])
    if c1 <= c0 or r1 <= r0:
        return
    px, py = xs[None, c0:c1], ys[r0:r1, None]
    inside = np.ones((r1 - r0, c1 - c0), dtype=bool)
    nxt = np.roll(poly, -1, axis=0)
    for (ax, ay), (bx, by) in zip(poly, nxt, strict=True):
        inside &= (bx - ax) * (py - ay) - (by - ay) * (px - ax) >= 0.0
    occ[r0:r1, c0:c1] |= inside


def _mark_disc(
    occ: np.ndarray, grid: OccupancyGrid, xs: np.ndarray, ys: np.ndarray, cx: float, cy: float, r: float
) -> None:
    res, (ox, oy) = grid.resolution, grid.origin
    c0, c1 = (
        max(int(np.floor((cx - r - ox) / res)), 0),
        min(int(np.ceil((cx + r - ox) / res)) + 1, occ.shape[1]),
    )
    r0, r1 = (
        max(int(np.floor((cy - r - oy) / res)), 0),
        min(int(np.ceil((cy + r - oy) / res)) + 1, occ.shape[0]),
    )
    if c1 <= c0 or r1 <= r0:
        return
    occ[r0:r1, c0:c1] |= (xs[None, c0:c1] - cx) ** 2 + (ys[r0:r1, None] - cy) ** 2 <= r * r


def rasterize(
    solids: list[Solid],
    length: float,
    width: float,
    resolution: float,
    band: tuple[float, float],
) -> OccupancyGrid:
    """Ground-truth grid over the footprint plus MARGIN; everything outside the footprint is occupied."""
    grid = OccupancyGrid.covering((-MARGIN, -MARGIN), (length + MARGIN, width + MARGIN), resolution, FREE)
    xs, ys = grid.cell_centres()
    occ = np.zeros(grid.shape, dtype=bool)
    outside = (xs[None, :] < 0) | (xs[None, :] > length) | (ys[:, None] < 0) | (ys[:, None] > width)
    occ |= outside
    for s in solids:
        if not s.collide:
            continue
        if s.kind == "cylinder":
            lo, hi = s.z_range()
            if hi > band[0] and lo < band[1]:
                _mark_disc(occ, grid, xs, ys, s.pos[0], s.pos[1], s.size[0])
            continue
        poly = s.footprint_in_band(band)
        if poly is not None and len(poly) >= 3:
            _mark_polygon(occ, grid, xs, ys, poly)
    grid.data[occ] = OCCUPIED
    return grid


def reachable_mask(grid: OccupancyGrid, robot_radius: float) -> np.ndarray:
    """Cells where the robot's centre can be and that connect to the largest such region."""
    inflated = grid.inflate(robot_radius)
    count, labels = inflated.components()
    if count == 0:
        return np.zeros(grid.shape, dtype=bool)
    sizes = np.bincount(labels.ravel())
    sizes[0] = 0
    return labels == int(sizes.argmax())
