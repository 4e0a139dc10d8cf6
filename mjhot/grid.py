"""A 2D occupancy grid: the one map type shared by the house's ground truth and the agents' maps.

Cells are indexed ``(row, col)`` with rows along +y and columns along +x; ``origin`` is the world position of
the lower-left corner of cell ``(0, 0)``. A cell's value is one of ``UNKNOWN``, ``FREE`` or ``OCCUPIED``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import cv2
import numpy as np

UNKNOWN: int = -1
FREE: int = 0
OCCUPIED: int = 1

# Cell coordinates a single point's fast path handles (an int64 holds them; beyond, numpy's conversion does).
_SCALAR_MAX = 2.0**62


@dataclass
class OccupancyGrid:
    """Cells of ``resolution`` metres over a rectangle of the floor, with world<->cell transforms."""

    data: np.ndarray
    origin: tuple[float, float]
    resolution: float
    _inflated: dict[float, OccupancyGrid] = field(default_factory=dict, repr=False, compare=False)

    def __post_init__(self) -> None:
        data = np.asarray(self.data)
        if data.ndim != 2 or data.size == 0:
            raise ValueError(f"OccupancyGrid data must be a non-empty 2D array, got shape {data.shape}")
        if not np.issubdtype(data.dtype, np.integer):
            raise ValueError(f"OccupancyGrid data must be an integer array, got {data.dtype}")
        if not self.resolution > 0:
            raise ValueError(f"OccupancyGrid resolution must be > 0 metres, got {self.resolution}")
        self.data = data.astype(np.int8, copy=False)
        self.origin = (float(self.origin[0]), float(self.origin[1]))
        self.resolution = float(self.resolution)

    # ----------------------------------------------------------------------------------------------
    # Construction
    @classmethod
    def empty(
        cls, origin: tuple[float, float], shape: tuple[int, int], resolution: float, value: int = UNKNOWN
    ) -> OccupancyGrid:
        """A grid of ``shape`` (rows, cols) cells all set to ``value``."""
        return cls(np.full(shape, value, dtype=np.int8), origin, resolution)

    @classmethod
    def covering(
        cls, lower: tuple[float, float], upper: tuple[float, float], resolution: float, value: int = UNKNOWN
    ) -> OccupancyGrid:
        """The smallest grid whose cells cover the world rectangle ``lower``-``upper``."""
        cols = int(np.ceil((upper[0] - lower[0]) / resolution - 1e-9))
        rows = int(np.ceil((upper[1] - lower[1]) / resolution - 1e-9))
        return cls.empty(lower, (max(rows, 1), max(cols, 1)), resolution, value)

    def copy(self) -> OccupancyGrid:
        """An independent copy (the cache of inflated grids is not shared)."""
        return OccupancyGrid(self.data.copy(), self.origin, self.resolution)

    # ----------------------------------------------------------------------------------------------
    # Geometry
    @property
    def shape(self) -> tuple[int, int]:
        return self.data.shape  # type: ignore[return-value]

    @property
    def extent(self) -> tuple[float, float, float, float]:
        """World bounds ``(xmin, ymin, xmax, ymax)``."""
        rows, cols = self.shape
        x0, y0 = self.origin
        return (x0, y0, x0 + cols * self.resolution, y0 + rows * self.resolution)

    def world_to_cell(self, xy: np.ndarray | tuple[float, float]) -> np.ndarray:
        """``(..., 2)`` world ``(x, y)`` -> ``(..., 2)`` integer ``(row, col)``; may lie outside the grid."""
        xy = np.asarray(xy, dtype=np.float64)
        if xy.shape == (2,):  # one point (the robot's, a goal's): scalar arithmetic, the same values
            c = (float(xy[0]) - self.origin[0]) / self.resolution
            r = (float(xy[1]) - self.origin[1]) / self.resolution
            if abs(c) < _SCALAR_MAX and abs(r) < _SCALAR_MAX:  # also False for NaN: numpy's answer below
                return np.array([math.floor(r), math.floor(c)], dtype=np.int64)
        col = np.floor((xy[..., 0] - self.origin[0]) / self.resolution).astype(np.int64)
        row = np.floor((xy[..., 1] - self.origin[1]) / self.resolution).astype(np.int64)
        return np.stack([row, col], axis=-1)

    def cell_to_world(self, rc: np.ndarray | tuple[int, int]) -> np.ndarray:
        """``(..., 2)`` ``(row, col)`` -> ``(..., 2)`` world ``(x, y)`` of the cell centres."""
        rc = np.asarray(rc, dtype=np.float64)
        if rc.shape == (2,):  # one cell: scalar arithmetic, the same values
            r, c = float(rc[0]), float(rc[1])
            return np.array(
                [self.origin[0] + (c + 0.5) * self.resolution, self.origin[1] + (r + 0.5) * self.resolution]
            )
        x = self.origin[0] + (rc[..., 1] + 0.5) * self.resolution
        y = self.origin[1] + (rc[..., 0] + 0.5) * self.resolution
        return np.stack([x, y], axis=-1)

    def in_bounds(self, rc: np.ndarray | tuple[int, int]) -> np.ndarray:
        rc = np.asarray(rc)
        rows, cols = self.shape
        return (rc[..., 0] >= 0) & (rc[..., 0] < rows) & (rc[..., 1] >= 0) & (rc[..., 1] < cols)

    def value_at(self, xy: np.ndarray | tuple[float, float], outside: int = OCCUPIED) -> np.ndarray:
        """Cell values at world points; points off the grid read ``outside``."""
        rc = self.world_to_cell(xy)
        flat = rc.reshape(-1, 2)
        inside = self.in_bounds(flat)
        out = np.full(flat.shape[0], outside, dtype=np.int8)
        out[inside] = self.data[flat[inside, 0], flat[inside, 1]]
        return out.reshape(rc.shape[:-1])

    def clear_line(self, a: np.ndarray | tuple[float, float], b: np.ndarray | tuple[float, float]) -> bool:
        """Whether the straight segment from ``a`` to ``b`` crosses no occupied cell (sampled every half
        cell; unknown and off-grid cells count as clear, so on a partial map this is optimistic)."""
        a, b = np.asarray(a, dtype=np.float64), np.asarray(b, dtype=np.float64)
        n = max(2, int(np.ceil(np.linalg.norm(b - a) / (0.5 * self.resolution))) + 1)
        points = a + np.linspace(0.0, 1.0, n)[:, None] * (b - a)
        return not bool((self.value_at(points, outside=FREE) == OCCUPIED).any())

    def cell_centres(self) -> tuple[np.ndarray, np.ndarray]:
        """World x (per column) and y (per row) of the cell centres."""
        rows, cols = self.shape
        xs = self.origin[0] + (np.arange(cols) + 0.5) * self.resolution
        ys = self.origin[1] + (np.arange(rows) + 0.5) * self.resolution
        return xs, ys

    # ----------------------------------------------------------------------------------------------
    # Layers
    @property
    def free(self) -> np.ndarray:
        return self.data == FREE

    @property
    def occupied(self) -> np.ndarray:
        return self.data == OCCUPIED

    @property
    def unknown(self) -> np.ndarray:
        return self.data == UNKNOWN

    def clearance(self) -> np.ndarray:
        """Metres from each cell centre to the nearest occupied cell centre (unknown counts as free)."""
        not_occ = (self.data != OCCUPIED).astype(np.uint8)
        dist = cv2.distanceTransform(not_occ, cv2.DIST_L2, cv2.DIST_MASK_PRECISE)
        return dist.astype(np.float64) * self.resolution

    def inflate(self, radius: float) -> OccupancyGrid:
        """Occupied wherever a cell centre is closer than ``radius`` to an occupied cell centre.

        Unknown cells stay unknown unless inflated over. Results are cached per radius on this grid: after
        editing ``data`` in place, call `invalidate`.
        """
        if radius < 0:
            raise ValueError(f"inflation radius must be >= 0 metres, got {radius}")
        key = round(float(radius), 6)
        cached = self._inflated.get(key)
        if cached is not None:
            return cached
        data = self.data.copy()
        if radius > 0:
            data[self.clearance() < radius] = OCCUPIED
        out = OccupancyGrid(data, self.origin, self.resolution)
        self._inflated[key] = out
        return out

    def invalidate(self) -> None:
        """Forget cached derived grids; call after editing ``data`` in place (mapping does)."""
        self._inflated.clear()

    def components(self, mask: np.ndarray | None = None) -> tuple[int, np.ndarray]:
        """8-connected components of ``mask`` (default: free cells): ``(count, labels)``, 0 = not in mask."""
        mask = self.free if mask is None else mask
        count, labels = cv2.connectedComponents(mask.astype(np.uint8), connectivity=8, ltype=cv2.CV_32S)
        return count - 1, labels

    def crop_egocentric(
        self, pose: tuple[float, float, float], size_m: float, cells: int, outside: int = UNKNOWN
    ) -> np.ndarray:
        """A ``cells`` x ``cells`` map of ``size_m`` metres centred on ``pose``, the robot's heading up.

        Row 0 is the far edge ahead of the robot, column 0 its left side (an image-like layout), sampled
        nearest-neighbour from this grid; off-grid cells read ``outside``.
        """
        x, y, yaw = pose
        step = size_m / cells
        offs = (np.arange(cells) - (cells - 1) / 2.0) * step
        ahead = offs[::-1][:, None]  # rows: far ahead first
        left = offs[::-1][None, :]  # cols: left side first
        c, s = np.cos(yaw), np.sin(yaw)
        wx = x + ahead * c - left * s
        wy = y + ahead * s + left * c
        return self.value_at(np.stack([wx, wy], axis=-1), outside=outside)
