"""escape_moves: after repeated blocks, turn to the most open 30-degree heading and step into it."""

from __future__ import annotations

import numpy as np

from mjhot.grid import FREE, OCCUPIED, OccupancyGrid
from planners.follower import FORWARD, TURN_LEFT, TURN_RIGHT, escape_moves


def _box_open_to(side: str) -> OccupancyGrid:
    """A 3 m x 3 m room, walls 0.5 m ahead (+x) and behind, open on the ``side`` only."""
    grid = OccupancyGrid.empty((-1.5, -1.5), (60, 60), 0.05, FREE)
    grid.data[:, 40:] = OCCUPIED  # x >= 0.5
    grid.data[:, :20] = OCCUPIED  # x < -0.5
    grid.data[: 20 if side == "left" else 40 :, :] = grid.data[: 20 if side == "left" else 40 :, :]
    if side == "left":
        grid.data[:20, :] = OCCUPIED  # y < -0.5 closed; +y (left of a robot facing +x) open
    else:
        grid.data[40:, :] = OCCUPIED
    grid.invalidate()
    return grid


def test_turns_toward_the_open_side_then_steps_forward() -> None:
    left = escape_moves(_box_open_to("left"), np.zeros(3))
    assert left == [TURN_LEFT] * 3 + [FORWARD, FORWARD]
    right = escape_moves(_box_open_to("right"), np.zeros(3))
    assert right == [TURN_RIGHT] * 3 + [FORWARD, FORWARD]
