"""Frontier extraction: closed maps have none, an open side gives one of the right size, filtering."""

from __future__ import annotations

import numpy as np
import pytest

from mjhot.grid import FREE, OCCUPIED, UNKNOWN, OccupancyGrid
from planners.frontiers import find_frontiers, frontier_mask


def _room(rows: int = 40, cols: int = 60) -> np.ndarray:
    data = np.full((rows, cols), FREE, dtype=np.int8)
    data[:2, :] = data[-2:, :] = data[:, :2] = data[:, -2:] = OCCUPIED
    return data


def test_fully_explored_closed_map_has_no_frontiers(office: OccupancyGrid) -> None:
    assert find_frontiers(office, min_size=1) == []
    assert not frontier_mask(office).any()


def test_open_side_gives_one_frontier_of_the_right_size() -> None:
    data = _room()
    data[:, 40:] = UNKNOWN  # the right third is unexplored (its walls too)
    grid = OccupancyGrid(data, (0.0, 0.0), 0.05)
    fronts = find_frontiers(grid, min_size=1, robot_radius=0.0)
    assert len(fronts) == 1
    f = fronts[0]
    assert f.size == 36  # free rows 2..37 of column 39
    assert f.cells.shape == (36, 2)
    assert set(f.cells[:, 1].tolist()) == {39}
    np.testing.assert_allclose(f.centroid, grid.cell_to_world(np.array([19.5, 39.0])))
    assert f.reachable
    assert tuple(f.cells[np.argmin(np.abs(f.cells[:, 0] - 19.5))]) in {(19, 39), (20, 39)}
    np.testing.assert_allclose(np.abs(f.representative - f.centroid)[0], 0.0, atol=1e-9)


def test_min_size_filters_small_clusters() -> None:
    data = _room()
    data[10:15, 20] = UNKNOWN  # an unknown sliver inside the room: a small ring of frontier cells
    data[:, 50:] = UNKNOWN  # and an open side: 36 cells
    grid = OccupancyGrid(data, (0.0, 0.0), 0.05)
    sizes = [f.size for f in find_frontiers(grid, min_size=1, robot_radius=0.0)]
    assert sizes == [36, 12]  # largest first; the sliver's 4-neighbours: 5 + 5 sides + 2 ends
    assert [f.size for f in find_frontiers(grid, min_size=13, robot_radius=0.0)] == [36]
    assert find_frontiers(grid, min_size=37) == []


def test_diagonal_contact_with_unknown_is_not_a_frontier() -> None:
    data = np.full((5, 5), OCCUPIED, dtype=np.int8)
    data[2, 2] = FREE
    data[1, 1] = UNKNOWN  # touches (2, 2) only at a corner
    grid = OccupancyGrid(data, (0.0, 0.0), 0.05)
    assert not frontier_mask(grid).any()
    data[1, 2] = UNKNOWN  # now an edge neighbour
    assert frontier_mask(OccupancyGrid(data, (0.0, 0.0), 0.05))[2, 2]


def test_representative_is_standable_and_reachability_follows_the_robot() -> None:
    data = _room(40, 100)
    data[:, 49:51] = OCCUPIED  # split into two closed rooms ...
    data[2:12, 20:30] = UNKNOWN  # ... with an unexplored patch in the left one, touching its wall
    grid = OccupancyGrid(data, (0.0, 0.0), 0.05)
    robot_radius = 0.18
    (front,) = find_frontiers(grid, min_size=1, robot_radius=robot_radius)
    rc = grid.world_to_cell(front.representative)
    assert front.reachable
    assert grid.clearance()[rc[0], rc[1]] >= robot_radius  # not within the robot radius of the wall
    left = find_frontiers(grid, robot_radius=robot_radius, robot_xy=(1.0, 1.5))
    right = find_frontiers(grid, robot_radius=robot_radius, robot_xy=(4.0, 1.5))
    assert left[0].reachable and not right[0].reachable
    np.testing.assert_allclose(left[0].representative, front.representative)


@pytest.mark.parametrize("min_size", [0, 1])
def test_min_size_below_one_keeps_everything(min_size: int) -> None:
    data = _room()
    data[20, 30] = UNKNOWN
    assert [f.size for f in find_frontiers(OccupancyGrid(data, (0.0, 0.0), 0.05), min_size=min_size)] == [4]
