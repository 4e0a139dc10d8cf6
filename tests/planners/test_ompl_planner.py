"""OMPLPlanner: finds what A* finds, within 1.15x of its length, clear at 1 cm, no leaks of any kind."""

from __future__ import annotations

import subprocess
import sys
import textwrap
from pathlib import Path as FsPath

import numpy as np
import pytest

from mjhot.grid import OCCUPIED, UNKNOWN, OccupancyGrid
from planners.astar import GridAStar
from planners.ompl_planner import PLANNERS, OMPLPlanner
from planners.path import NoPathError, PlanFailure
from planners.synthetic import random_free_points
from tests.planners.maps import two_rooms

REPO = FsPath(__file__).resolve().parents[2]


def test_ompl_2_nanobind_import_path() -> None:
    from ompl import base as ob
    from ompl import geometric as og

    assert hasattr(ob, "RealVectorStateSpace") and hasattr(og, "RRTConnect") and hasattr(og, "PRMstar")


@pytest.mark.slow  # the default run compares OMPL with A* on fixed cases (failure reasons, clear paths)
def test_matches_astar_on_random_queries(office: OccupancyGrid, tree_house: OccupancyGrid, maze: OccupancyGrid) -> None:
    """54 queries over three maps: a path every time A* has one (no fallback), <= 1.15x its length."""
    ratios = []
    for k, grid in enumerate((office, tree_house, maze)):
        astar = GridAStar()
        ompl = OMPLPlanner(fallback=False, seed=k)
        space = astar.free_space(grid)
        rng = np.random.default_rng(100 + k)
        done = 0
        while done < 18:
            s, g = random_free_points(grid, rng, 2)
            if np.linalg.norm(s - g) < 3.0:
                continue
            pa = astar.plan(grid, s, g)
            if pa is None:
                continue
            po = ompl.plan(grid, s, g)
            assert po is not None, (k, s, g, ompl.last_failure)
            assert po.planner == "ompl:prm"
            assert space.path_clear(po.points, step=0.01)
            assert space.path_clear(pa.points, step=0.01)
            np.testing.assert_allclose(po.points[[0, -1]], [s, g])
            ratios.append(po.length / pa.length)
            done += 1
    ratios = np.asarray(ratios)
    assert ratios.size >= 50
    assert ratios.max() <= 1.15, np.sort(ratios)[-5:]


@pytest.mark.parametrize("name", [p for p in PLANNERS if p != "prm"])
def test_every_planner_returns_a_clear_path(name: str, boxes: OccupancyGrid) -> None:
    planner = OMPLPlanner(name, time_budget=0.3, fallback=False)
    space = GridAStar().free_space(boxes)
    s, g = random_free_points(boxes, np.random.default_rng(7), 2)
    path = planner.plan(boxes, s, g)
    assert path is not None, planner.last_failure
    assert path.planner == f"ompl:{name}"
    assert space.path_clear(path.points, step=0.01)
    # Single-query planners may take the long way round a box; only a wild detour fails this.
    assert path.length <= 3.0 * GridAStar().plan(boxes, s, g).length  # type: ignore[union-attr]


def test_no_state_leaks_between_maps() -> None:
    a = two_rooms()
    planner = OMPLPlanner()
    start, goal = (1.0, 1.5), (4.0, 1.5)
    pa = planner.plan(a, start, goal)
    assert pa is not None and pa.planner == "ompl:prm" and pa.length == pytest.approx(3.0, abs=0.05)
    b = a.copy()
    b.data[20:40, 50:52] = OCCUPIED  # wall up the door A's path went through ...
    b.data[45:56, 50:52] = 0  # ... and open one near the top
    pb = planner.plan(b, start, goal)
    space_b = GridAStar().free_space(b)
    assert pb is not None and pb.planner == "ompl:prm"
    assert space_b.path_clear(pb.points)
    assert not space_b.path_clear(pa.points)
    # The same object mutated in place is a different map as well.
    b.data[45:56, 50:52] = OCCUPIED
    assert planner.plan(b, start, goal) is None
    assert planner.last_failure is not None
    assert planner.last_failure.reason is PlanFailure.GOAL_IN_OTHER_COMPONENT
    again = planner.plan(a, start, goal)
    assert again is not None and again.length == pytest.approx(3.0, abs=0.05)


def test_failure_reasons_match_astar() -> None:
    grid = two_rooms(door=False)
    grid.data[5:10, 5:10] = UNKNOWN
    for goal, reason in (
        ((0.02, 1.5), PlanFailure.GOAL_IN_OBSTACLE),
        ((0.37, 0.37), PlanFailure.GOAL_IN_UNKNOWN),
        ((4.0, 1.5), PlanFailure.GOAL_IN_OTHER_COMPONENT),
    ):
        planner = OMPLPlanner()
        with pytest.raises(NoPathError) as info:
            planner.plan_or_raise(grid, (1.0, 1.5), goal)
        assert info.value.reason is reason
        assert planner.roadmap_size() == 0  # rejected before any sampling


def test_falls_back_to_astar_when_ompl_finds_nothing(maze: OccupancyGrid) -> None:
    """A 50-milestone roadmap cannot cross a maze, and 1 ms of growth does not fix that."""
    far = maze.cell_to_world(np.array([[10, 10], [maze.shape[0] - 11, maze.shape[1] - 11]]))
    starved = dict(time_budget=1e-3, roadmap_density=1e-6)
    path = OMPLPlanner(**starved).plan(maze, far[0], far[1])  # type: ignore[arg-type]
    assert path is not None and path.planner == "astar(fallback from ompl:prm)"
    assert GridAStar().free_space(maze).path_clear(path.points)
    strict = OMPLPlanner(fallback=False, **starved)  # type: ignore[arg-type]
    assert strict.plan(maze, far[0], far[1]) is None
    assert strict.last_failure is not None and strict.last_failure.reason is PlanFailure.NO_SOLUTION


def test_interpolated_paths_are_dense_and_clear(office: OccupancyGrid) -> None:
    planner = OMPLPlanner(interpolate_step=0.25)
    space = GridAStar().free_space(office)
    s, g = random_free_points(office, np.random.default_rng(8), 2)
    path = planner.plan(office, s, g)
    assert path is not None and space.path_clear(path.points)
    assert path.segment_lengths.max() <= 0.25 + 1e-6
    plain = OMPLPlanner().plan(office, s, g)
    assert plain is not None and path.length == pytest.approx(plain.length, rel=1e-6)


def test_no_nanobind_leak_messages_at_exit(tmp_path: FsPath) -> None:
    script = tmp_path / "plan.py"
    script.write_text(
        textwrap.dedent(
            """
            import numpy as np
            from planners.ompl_planner import PLANNERS, OMPLPlanner, set_ompl_log_level
            from planners.synthetic import boxes_grid, random_free_points
            set_ompl_log_level("error")
            grid = boxes_grid(np.random.default_rng(0), size=(6.0, 4.0), count=5)
            s, g = random_free_points(grid, np.random.default_rng(1), 2)
            planners = [OMPLPlanner(p, time_budget=0.05) for p in PLANNERS]  # module-level on purpose
            print(all(p.plan(grid, s, g) is not None for p in planners))
            """
        )
    )
    out = subprocess.run(
        [sys.executable, str(script)],
        capture_output=True,
        text=True,
        timeout=120,
        cwd=REPO,
        env={"PYTHONPATH": str(REPO), "PATH": "/usr/bin:/bin"},
    )
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "True"
    assert "leaked" not in out.stderr, out.stderr[-2000:]
