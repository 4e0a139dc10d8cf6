"""Geodesic distances through the robot's reachable free space, by fast marching (scikit-fmm).

A `GeodesicField` holds the distance from one target to every reachable cell; `GeodesicCache` keeps one
per target and hands the same field back while the target stays in its cell, so per-step rewards and
metrics never recompute a field.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from mjhot.grid import OccupancyGrid


class UnreachableError(ValueError):
    """A point lies outside the reachable free space (in an obstacle, or in a cut-off pocket)."""


@dataclass
class GeodesicField:
    """Metres from ``target`` to each cell centre of ``grid`` (inf where unreachable)."""

    grid: OccupancyGrid
    target: tuple[float, float]
    distance: np.ndarray

    def at(self, xy: np.ndarray | tuple[float, float]) -> np.ndarray | float:
        """Distance at world points (nearest cell centre); inf off the grid or outside reachable space."""
        rc = self.grid.world_to_cell(xy)
        flat = rc.reshape(-1, 2)
        inside = self.grid.in_bounds(flat)
        out = np.full(flat.shape[0], np.inf)
        out[inside] = self.distance[flat[inside, 0], flat[inside, 1]]
        out = out.reshape(rc.shape[:-1])
        return float(out) if out.ndim == 0 else out

    def at_nearest(self, xy: tuple[float, float], search_m: float = 0.25) -> float:
        """Distance at a point, or at the closest reachable cell within ``search_m`` when the point's own cell
        is not reachable (a robot pressed against a wall sits a few millimetres inside the inflated grid)."""
        d = self.at(xy)
        if np.isfinite(d):
            return float(d)
        r, c = (int(v) for v in self.grid.world_to_cell(xy))
        n = int(np.ceil(search_m / self.grid.resolution))
        r0, c0 = max(r - n, 0), max(c - n, 0)
        window = self.distance[r0 : r + n + 1, c0 : c + n + 1]
        if window.size == 0 or not np.isfinite(window).any():
            return float("inf")
        rr, cc = np.nonzero(np.isfinite(window))
        gap = np.hypot(rr + r0 - r, cc + c0 - c) * self.grid.resolution
        return float((window[rr, cc] + gap).min())


def distance_field(grid: OccupancyGrid, reachable: np.ndarray, target: tuple[float, float]) -> GeodesicField:
    """Fast-marching distance from ``target`` through ``reachable`` cells of ``grid``."""
    import skfmm

    rc = grid.world_to_cell(target)
    if not grid.in_bounds(rc) or not reachable[rc[0], rc[1]]:
        raise UnreachableError(
            f"point ({target[0]:.2f}, {target[1]:.2f}) is not in the robot's reachable free space; pick a point "
            "where house.is_reachable(point) holds"
        )
    phi = np.ones(grid.shape, dtype=np.float64)
    phi[rc[0], rc[1]] = -1.0
    # The zero level set sits half a cell from the target's centre; add it back.
    dist = skfmm.distance(np.ma.MaskedArray(phi, ~reachable), dx=grid.resolution)
    # (skfmm returns a plain array where no cell is masked: np.ma.filled takes both)
    field = np.asarray(np.ma.filled(dist, np.inf), dtype=np.float64) + 0.5 * grid.resolution
    field[rc[0], rc[1]] = 0.0
    field[~reachable] = np.inf
    return GeodesicField(grid, (float(target[0]), float(target[1])), field)


class GeodesicCache:
    """One field per target, reused while the target stays within the same grid cell."""

    def __init__(self, grid: OccupancyGrid, reachable: np.ndarray) -> None:
        self.grid = grid
        self.reachable = reachable
        self._fields: dict[tuple[int, int], GeodesicField] = {}
        self.computed = 0  # fields actually computed, for tests and benchmarks

    def field(self, target: tuple[float, float]) -> GeodesicField:
        key = tuple(int(v) for v in self.grid.world_to_cell(target))
        cached = self._fields.get(key)  # type: ignore[arg-type]
        if cached is None:
            cached = distance_field(self.grid, self.reachable, target)
            self._fields[key] = cached  # type: ignore[index]
            self.computed += 1
        return cached

    def distance(self, a: tuple[float, float], b: tuple[float, float]) -> float:
        """Geodesic distance from ``a`` to ``b`` (the field is computed from ``a``)."""
        return float(self.field(a).at(b))

    def clear(self) -> None:
        self._fields.clear()
