"""Path geometry helpers and the shared plan / plan_or_raise / last_failure front end."""

from __future__ import annotations

import numpy as np
import pytest

from mjhot.grid import OccupancyGrid
from planners.path import NoPath, NoPathError, Path, PathPlanner, PlanFailure


def test_path_geometry() -> None:
    p = Path(np.array([[0.0, 0.0], [3.0, 0.0], [3.0, 4.0]]), "test")
    assert p.length == pytest.approx(7.0)
    assert len(p) == 3
    np.testing.assert_allclose(p.cumulative(), [0.0, 3.0, 7.0])
    np.testing.assert_allclose(p.point_at(5.0), [3.0, 2.0])
    np.testing.assert_allclose(p.point_at(-1.0), [0.0, 0.0])  # clamped
    np.testing.assert_allclose(p.point_at(100.0), [3.0, 4.0])
    pts = p.resampled(0.5)
    assert pts.shape == (15, 2)
    assert np.linalg.norm(np.diff(pts, axis=0), axis=1).max() <= 0.5 + 1e-9
    np.testing.assert_allclose(pts[[0, -1]], p.points[[0, -1]])


@pytest.mark.parametrize("bad", [np.zeros((0, 2)), np.zeros((3,)), np.zeros((2, 3))])
def test_path_rejects_bad_shapes(bad: np.ndarray) -> None:
    with pytest.raises(ValueError):
        Path(bad, "test")


def test_single_point_path_has_zero_length() -> None:
    assert Path(np.array([[1.0, 2.0]]), "test").length == 0.0


def test_failure_reasons_are_strings() -> None:
    assert PlanFailure.GOAL_IN_OBSTACLE == "goal_in_obstacle"
    err = NoPathError(PlanFailure.GOAL_IN_UNKNOWN, "goal is unexplored")
    assert err.reason is PlanFailure.GOAL_IN_UNKNOWN
    assert err.no_path == NoPath(PlanFailure.GOAL_IN_UNKNOWN, "goal is unexplored")
    assert "goal_in_unknown" in str(err)


class _Scripted(PathPlanner):
    """Fails when the goal's x is negative, else returns the straight segment."""

    def _plan(self, grid: OccupancyGrid, start: np.ndarray, goal: np.ndarray) -> Path:
        if goal[0] < 0:
            raise NoPathError(PlanFailure.NO_SOLUTION, "scripted failure")
        return Path(np.vstack([start, goal]), "scripted")


def test_front_end_records_and_clears_last_failure() -> None:
    grid = OccupancyGrid.empty((0.0, 0.0), (4, 4), 0.5, value=0)
    planner = _Scripted()
    assert planner.plan(grid, (0.1, 0.1), (-1.0, 0.0)) is None
    assert planner.last_failure == NoPath(PlanFailure.NO_SOLUTION, "scripted failure")
    with pytest.raises(NoPathError) as info:
        planner.plan_or_raise(grid, (0.1, 0.1), (-1.0, 0.0))
    assert info.value.reason is PlanFailure.NO_SOLUTION
    path = planner.plan(grid, (0.1, 0.1), (1.0, 1.0))
    assert path is not None and planner.last_failure is None


def test_front_end_validates_points() -> None:
    grid = OccupancyGrid.empty((0.0, 0.0), (4, 4), 0.5, value=0)
    with pytest.raises(ValueError):
        _Scripted().plan(grid, (0.1, float("nan")), (1.0, 1.0))
    with pytest.raises(ValueError):
        _Scripted().plan(grid, (0.1, 0.2, 0.3), (1.0, 1.0))  # type: ignore[arg-type]
