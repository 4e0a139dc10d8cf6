"""Small hand-made maps for the planner tests."""

from __future__ import annotations

import numpy as np

from mjhot.grid import FREE, OCCUPIED, OccupancyGrid


def two_rooms(door: bool = True, size: tuple[int, int] = (60, 100), resolution: float = 0.05) -> OccupancyGrid:
    """Two rooms side by side (walled), split by a wall at the middle column with an optional 1 m door."""
    rows, cols = size
    data = np.full(size, FREE, dtype=np.int8)
    data[:2, :] = data[-2:, :] = data[:, :2] = data[:, -2:] = OCCUPIED
    mid = cols // 2
    data[:, mid : mid + 2] = OCCUPIED
    if door:
        gap = round(1.0 / resolution)
        r0 = rows // 2 - gap // 2
        data[r0 : r0 + gap, mid : mid + 2] = FREE
    return OccupancyGrid(data, (0.0, 0.0), resolution)
