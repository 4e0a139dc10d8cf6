"""Synthetic maps shared by the planner tests (built once per session; tests never mutate them)."""

from __future__ import annotations

import numpy as np
import pytest

from mjhot.grid import OccupancyGrid
from planners.ompl_planner import set_ompl_log_level
from planners.synthetic import boxes_grid, maze_grid, office_grid, tree_house_grid

set_ompl_log_level("warn")


@pytest.fixture(scope="session")
def office() -> OccupancyGrid:
    return office_grid(np.random.default_rng(11), size=(24.0, 14.0), room_width=(3.5, 6.0), furniture=20)


@pytest.fixture(scope="session")
def tree_house() -> OccupancyGrid:
    return tree_house_grid(np.random.default_rng(12), size=(20.0, 14.0), min_room=3.5, furniture=12)


@pytest.fixture(scope="session")
def maze() -> OccupancyGrid:
    return maze_grid(np.random.default_rng(13), cells=(6, 9), passage=1.0)


@pytest.fixture(scope="session")
def boxes() -> OccupancyGrid:
    return boxes_grid(np.random.default_rng(14), size=(12.0, 8.0), count=20)
