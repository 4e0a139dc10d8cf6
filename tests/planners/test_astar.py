"""GridAStar: optimality against an independent Dijkstra, failure reasons, clearance, no state leaks."""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.sparse as sp
from scipy.sparse.csgraph import dijkstra

from mjhot.grid import OCCUPIED, UNKNOWN, OccupancyGrid
from planners.astar import GridAStar
from planners.path import NoPathError, PlanFailure
from planners.synthetic import boxes_grid, random_free_points
from tests.planners.maps import two_rooms


def _reference_lengths(traversable: np.ndarray, source: tuple[int, int]) -> np.ndarray:
    """8-connected no-corner-cutting shortest lengths (cells), graph built cell by cell."""
    rows, cols = traversable.shape
    idx = np.arange(rows * cols).reshape(rows, cols)
    src, dst, w = [], [], []
    for r in range(rows):
        for c in range(cols):
            if not traversable[r, c]:
                continue
            for dr in (-1, 0, 1):
                for dc in (-1, 0, 1):
                    rr, cc = r + dr, c + dc
                    if (dr, dc) == (0, 0) or not (0 <= rr < rows and 0 <= cc < cols):
                        continue
                    if not traversable[rr, cc]:
                        continue
                    if dr and dc and not (traversable[r, cc] and traversable[rr, c]):
                        continue
                    src.append(idx[r, c])
                    dst.append(idx[rr, cc])
                    w.append(math.hypot(dr, dc))
    graph = sp.csr_matrix((w, (src, dst)), shape=(rows * cols, rows * cols))
    return dijkstra(graph, indices=idx[source]).reshape(rows, cols)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_raw_paths_are_optimal_8_connected(seed: int) -> None:
    grid = boxes_grid(np.random.default_rng(seed), size=(2.0, 1.6), count=6, box=(0.1, 0.4))
    planner = GridAStar(robot_radius=0.06, simplify=False)
    space = planner.free_space(grid)
    cells = np.argwhere(space.traversable)
    rng = np.random.default_rng(seed)
    source = tuple(cells[rng.integers(len(cells))])
    ref = _reference_lengths(space.traversable, source)
    checked = 0
    for target in cells[rng.integers(0, len(cells), 25)]:
        start, goal = space.centre_of(np.asarray(source)), space.centre_of(target)
        path = planner.plan(grid, start, goal)
        expected = ref[tuple(target)] * grid.resolution
        if not np.isfinite(expected):
            assert path is None and planner.last_failure is not None
            assert planner.last_failure.reason is PlanFailure.GOAL_IN_OTHER_COMPONENT
            continue
        assert path is not None
        assert path.info["grid_length"] == pytest.approx(expected, abs=1e-6)
        assert path.length == pytest.approx(expected, abs=1e-6)  # the cell-centre polyline itself
        steps = np.abs(np.diff(space.cell_of(path.points), axis=0))
        assert steps.max() <= 1  # consecutive cells are neighbours
        checked += 1
    assert checked >= 15


def test_simplified_path_is_no_longer_and_stays_clear(office: OccupancyGrid) -> None:
    raw, simple = GridAStar(simplify=False), GridAStar()
    space = simple.free_space(office)
    rng = np.random.default_rng(4)
    for _ in range(15):
        s, g = random_free_points(office, rng, 2)
        a, b = raw.plan(office, s, g), simple.plan(office, s, g)
        assert a is not None and b is not None
        assert np.linalg.norm(g - s) - 1e-9 <= b.length <= a.length + 1e-9
        assert b.length <= b.info["grid_length"] + 1e-9
        assert b.info["octile_length"] <= b.info["grid_length"] + 1e-9
        for p in (a, b):
            assert space.path_clear(p.points, step=0.01)
            np.testing.assert_allclose(p.points[0], s)
            np.testing.assert_allclose(p.points[-1], g)


@pytest.mark.parametrize(
    ("start", "goal", "reason"),
    [
        ((1.0, 1.5), (0.02, 1.5), PlanFailure.GOAL_IN_OBSTACLE),
        ((1.0, 1.5), (0.37, 0.37), PlanFailure.GOAL_IN_UNKNOWN),
        ((1.0, 1.5), (4.0, 1.5), PlanFailure.GOAL_IN_OTHER_COMPONENT),
        ((2.55, 1.5), (1.0, 1.5), PlanFailure.START_IN_OBSTACLE),
        ((1.0, 1.5), (7.0, 1.5), PlanFailure.GOAL_OUT_OF_BOUNDS),
    ],
)
def test_failure_reasons(start: tuple[float, float], goal: tuple[float, float], reason: PlanFailure) -> None:
    grid = two_rooms(door=False)
    grid.data[5:10, 5:10] = UNKNOWN
    planner = GridAStar()
    assert planner.plan(grid, start, goal) is None
    assert planner.last_failure is not None and planner.last_failure.reason is reason
    with pytest.raises(NoPathError) as info:
        planner.plan_or_raise(grid, start, goal)
    assert info.value.reason is reason


def test_goal_near_a_wall_is_snapped_and_one_in_a_narrow_gap_is_rejected() -> None:
    grid = two_rooms()
    planner = GridAStar()
    path = planner.plan(grid, (1.0, 1.5), (0.17, 1.5))
    assert path is not None and path.goal_snapped and not path.start_snapped
    assert np.linalg.norm(path.goal - [0.17, 1.5]) <= planner.snap_radius
    assert planner.free_space(grid).path_clear(path.points)
    # A 0.2 m slot into a 0.4 m thick wall: free cells, all within the robot radius of the wall, and
    # no traversable cell within the snap radius of the slot's middle.
    data = grid.data.copy()
    data[:, 20:28] = OCCUPIED
    data[28:32, 20:28] = 0
    slot = OccupancyGrid(data, grid.origin, grid.resolution)
    assert planner.plan(slot, (0.5, 1.5), (1.2, 1.5)) is None
    assert planner.last_failure is not None and planner.last_failure.reason is PlanFailure.GOAL_IN_OBSTACLE


def test_unknown_is_free_plans_through_unexplored_space() -> None:
    grid = two_rooms()
    grid.data[2:-2, 10:40] = UNKNOWN  # a band of unexplored floor across the left room
    strict, optimistic = GridAStar(), GridAStar(unknown_is_free=True)
    assert strict.plan(grid, (0.3, 1.5), (4.0, 1.5)) is None
    assert strict.last_failure is not None
    assert strict.last_failure.reason is PlanFailure.GOAL_IN_OTHER_COMPONENT
    path = optimistic.plan(grid, (0.3, 1.5), (4.0, 1.5))
    assert path is not None
    assert optimistic.free_space(grid).path_clear(path.points)


def test_no_state_leaks_between_maps() -> None:
    a = two_rooms()
    planner = GridAStar()
    start, goal = (1.0, 1.5), (4.0, 1.5)
    pa = planner.plan(a, start, goal)
    assert pa is not None and pa.length == pytest.approx(3.0, abs=0.05)
    # Map B: the door that A's path used is walled up, and a new door opens near the top.
    b = a.copy()
    b.data[20:40, 50:52] = OCCUPIED
    b.data[45:56, 50:52] = 0
    pb = planner.plan(b, start, goal)
    assert pb is not None and pb.length > pa.length + 0.5
    assert planner.free_space(b).path_clear(pb.points)
    assert not GridAStar().free_space(b).path_clear(pa.points)
    # The same grid object mutated in place is a new map too; and back to A gives A's answer.
    b.data[45:56, 50:52] = OCCUPIED
    assert planner.plan(b, start, goal) is None
    assert planner.last_failure is not None
    assert planner.last_failure.reason is PlanFailure.GOAL_IN_OTHER_COMPONENT
    again = planner.plan(a, start, goal)
    assert again is not None and again.length == pytest.approx(pa.length)


def test_cached_goal_field_gives_the_same_paths(office: OccupancyGrid) -> None:
    cached, fresh = GridAStar(), GridAStar(cache_goal_field=False)
    rng = np.random.default_rng(5)
    goal = random_free_points(office, rng, 1)[0]
    for s in random_free_points(office, rng, 5):
        p, q = cached.plan(office, s, goal), fresh.plan(office, s, goal)
        assert p is not None and q is not None
        np.testing.assert_allclose(p.points, q.points)
