"""FreeSpace: traversability, the exact segment check, snapping and endpoint failure reasons."""

from __future__ import annotations

import numpy as np
import pytest

from mjhot.grid import FREE, OCCUPIED, UNKNOWN, OccupancyGrid
from planners.collision import FreeSpace, densify, shortcut, tighten
from planners.path import NoPathError, PlanFailure
from tests.planners.maps import two_rooms


def test_world_cell_round_trip_uses_grid(boxes: OccupancyGrid) -> None:
    rng = np.random.default_rng(0)
    x0, y0, x1, y1 = boxes.extent
    pts = np.stack([rng.uniform(x0, x1, 200), rng.uniform(y0, y1, 200)], axis=-1)
    rc = boxes.world_to_cell(pts)
    assert np.all(np.abs(boxes.cell_to_world(rc) - pts) <= boxes.resolution / 2 + 1e-12)
    space = FreeSpace(boxes, 0.18)
    np.testing.assert_array_equal(space.cell_of(pts), rc)
    np.testing.assert_allclose(space.centre_of(rc), boxes.cell_to_world(rc))


def test_traversable_is_the_inflated_free_space(boxes: OccupancyGrid) -> None:
    data = boxes.data.copy()
    data[10:20, 10:40] = UNKNOWN
    grid = OccupancyGrid(data, boxes.origin, boxes.resolution)
    inflated = grid.inflate(0.18).data
    strict = FreeSpace(grid, 0.18)
    optimistic = FreeSpace(grid, 0.18, unknown_is_free=True)
    np.testing.assert_array_equal(strict.traversable, inflated == FREE)
    np.testing.assert_array_equal(optimistic.traversable, inflated != OCCUPIED)


def test_valid_points_have_their_margin_square_in_traversable_cells(boxes: OccupancyGrid) -> None:
    space = FreeSpace(boxes, 0.18)
    rng = np.random.default_rng(1)
    x0, y0, x1, y1 = space.extent
    pts = np.stack([rng.uniform(x0 - 0.2, x1 + 0.2, 20000), rng.uniform(y0 - 0.2, y1 + 0.2, 20000)], axis=-1)
    ok = space.points_valid(pts)
    assert 0.3 < ok.mean() < 0.95  # the sample exercises both answers
    m = space.margin
    for dx, dy in ((-m, -m), (m, -m), (-m, m), (m, m)):
        rc = space.cell_of(pts[ok] + [dx, dy])
        assert space.in_bounds(rc).all()
        assert space.traversable[rc[:, 0], rc[:, 1]].all()
    # The scalar version agrees, and every traversable cell's centre is valid.
    assert all(space.point_valid(x, y) == v for (x, y), v in zip(pts[:2000], ok[:2000], strict=True))
    centres = space.centre_of(np.argwhere(space.traversable))
    assert space.points_valid(centres).all()


def test_valid_segments_pass_any_fine_recheck(boxes: OccupancyGrid) -> None:
    space = FreeSpace(boxes, 0.18)
    rng = np.random.default_rng(2)
    centres = space.centre_of(np.argwhere(space.traversable))
    a = centres[rng.integers(0, centres.shape[0], 3000)] + rng.uniform(-0.01, 0.01, (3000, 2))
    b = a + rng.normal(0.0, 1.0, (3000, 2))
    ok = space.segments_valid(a, b)
    assert 0.2 < ok.mean() < 0.9
    for i in np.flatnonzero(ok)[:300]:
        assert space.path_clear(np.vstack([a[i], b[i]]), step=0.002)
    # The single-segment fast path agrees with the batch.
    assert all(space.segment_valid(a[i], b[i]) == ok[i] for i in range(300))


def test_free_space_copies_the_grid_and_detects_changes() -> None:
    grid = two_rooms()
    space = FreeSpace(grid, 0.18)
    assert space.matches(grid)
    before = space.traversable.copy()
    grid.data[30, 20] = OCCUPIED
    assert not space.matches(grid)
    np.testing.assert_array_equal(space.traversable, before)


def test_snap_moves_an_inflated_point_to_the_nearest_traversable_cell() -> None:
    grid = two_rooms()
    space = FreeSpace(grid, 0.18)
    near_wall = np.array([0.17, 1.5])  # 0.07 m from the outer wall's face: inflated, not an obstacle
    assert not space.traversable[tuple(space.cell_of(near_wall))]
    cell = space.snap(near_wall, 0.18)
    assert cell is not None and space.traversable[cell]
    assert np.linalg.norm(space.centre_of(np.asarray(cell)) - near_wall) <= 0.18
    assert space.snap(near_wall, 0.01) is None


def test_endpoint_failure_reasons() -> None:
    grid = two_rooms(door=False)
    grid.data[5:10, 5:10] = UNKNOWN
    space = FreeSpace(grid, 0.18)
    left, right = (1.0, 1.5), (4.0, 1.5)
    cases = {
        PlanFailure.GOAL_IN_OTHER_COMPONENT: (left, right),
        PlanFailure.GOAL_IN_OBSTACLE: (left, (0.02, 1.5)),
        PlanFailure.START_IN_OBSTACLE: ((2.5, 1.5), left),
        PlanFailure.GOAL_IN_UNKNOWN: (left, (0.37, 0.37)),
        PlanFailure.GOAL_OUT_OF_BOUNDS: (left, (-1.0, 1.0)),
        PlanFailure.START_OUT_OF_BOUNDS: ((9.0, 1.0), left),
    }
    for reason, (s, g) in cases.items():
        with pytest.raises(NoPathError) as info:
            space.resolve_endpoints(np.asarray(s), np.asarray(g), 0.18)
        assert info.value.reason is reason, (reason, info.value)
    s, g = space.resolve_endpoints(np.asarray(left), np.asarray((1.2, 2.0)), 0.18)
    assert not s.snapped and not g.snapped


def test_shortcut_and_tighten_keep_paths_valid_and_never_longer(maze: OccupancyGrid) -> None:
    from planners.astar import GridAStar

    planner = GridAStar(simplify=False)
    space = planner.free_space(maze)
    rng = np.random.default_rng(3)
    for _ in range(10):
        s, g = space.centre_of(np.argwhere(space.traversable)[rng.integers(0, space.traversable.sum(), 2)])
        raw = planner.plan(maze, s, g)
        assert raw is not None
        assert space.path_valid(raw.points)  # cell-centre moves without corner cutting
        for simplified in (shortcut(space, raw.points), tighten(space, raw.points)):
            assert space.path_clear(simplified, step=0.002)
            assert _length(simplified) <= raw.length + 1e-9
            np.testing.assert_allclose(simplified[[0, -1]], raw.points[[0, -1]])


def test_densify_bounds_segment_length() -> None:
    pts = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 0.05]])
    out = densify(pts, 0.3)
    assert np.linalg.norm(np.diff(out, axis=0), axis=1).max() <= 0.3 + 1e-12
    assert _length(out) == pytest.approx(_length(pts))
    assert np.isclose(out[:, None, :], pts[None, :, :]).all(axis=-1).any(axis=0).all()  # originals kept


def _length(points: np.ndarray) -> float:
    return float(np.linalg.norm(np.diff(points, axis=0), axis=1).sum())
