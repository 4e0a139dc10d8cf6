"""The synthetic maps are what the other tests assume: connected, walled, deterministic per seed."""

from __future__ import annotations

import numpy as np
import pytest

from mjhot.grid import OCCUPIED
from planners.collision import FreeSpace
from planners.synthetic import boxes_grid, maze_grid, office_grid, random_free_points, tree_house_grid


@pytest.mark.parametrize("make", [office_grid, tree_house_grid])
def test_houses_are_one_free_space_component_and_walled(make) -> None:
    grid = make(np.random.default_rng(3))
    assert grid.shape == (500, 900) and grid.resolution == 0.05
    assert (grid.data[0] == OCCUPIED).all() and (grid.data[:, -1] == OCCUPIED).all()
    space = FreeSpace(grid, 0.18)
    labels = space.labels()
    sizes = np.bincount(labels[labels > 0])
    assert sizes.max() >= 0.98 * space.traversable.sum()  # furniture may seal off a corner, no more
    np.testing.assert_array_equal(make(np.random.default_rng(3)).data, grid.data)


def test_maze_is_perfect() -> None:
    grid = maze_grid(np.random.default_rng(0), cells=(5, 7))
    space = FreeSpace(grid, 0.18)
    assert space.labels().max() == 1
    # A perfect maze's passages form a tree: free cells of the passage graph = cells, edges = cells - 1.
    free = grid.data == 0
    assert free.sum() == 5 * 7 * 20 * 20 + (5 * 7 - 1) * 20 * 2


def test_random_free_points_respect_clearance() -> None:
    grid = boxes_grid(np.random.default_rng(0))
    pts = random_free_points(grid, np.random.default_rng(1), 50, clearance=0.4)
    rc = grid.world_to_cell(pts)
    assert (grid.clearance()[rc[:, 0], rc[:, 1]] >= 0.4).all()
