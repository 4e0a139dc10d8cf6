"""Planners on a real generated large house (a reduced `planners.bench_houses`): OMPL finds a path whenever A*
does, no longer than 1.15x A*'s, every path clear at 1 cm; planning in a subprocess leaks nothing at exit."""

from __future__ import annotations

import subprocess
import sys
import textwrap

import numpy as np
import pytest

from mjhot.house import generate_house
from planners.bench_houses import house_queries, plan_queries, run_benchmark
from planners.collision import FreeSpace
from planners.ompl_planner import OMPLPlanner


@pytest.fixture(scope="module")
def large_house():
    return generate_house(0, "large")


def test_ompl_matches_astar_on_a_large_house(large_house) -> None:
    assert max(large_house.footprint) > 40.0
    pairs = house_queries(large_house, 20, seed=0)
    res = plan_queries(large_house.grid, pairs, seed=0, robot_radius=large_house.spec.robot_radius)
    rows = res["rows"]
    assert len(rows) == 20
    for row in rows:
        if row["astar_length"] is None:
            continue  # (the house's reachable space is one component: A* should always succeed)
        assert row["ompl_length"] is not None, f"OMPL found no path where A* did: {row}"
        assert row["ompl_length"] <= 1.15 * row["astar_length"] + 1e-9, row
        assert row["astar_clear"] and row["ompl_clear"], row
    assert all(row["astar_length"] is not None for row in rows)


def test_paths_are_clear_at_one_centimetre_of_the_inflated_grid(large_house) -> None:
    grid = large_house.grid
    check = FreeSpace(grid, 0.18)
    inflated = grid.inflate(0.18)
    planner = OMPLPlanner(seed=1)
    for s, g in house_queries(large_house, 5, seed=3):
        path = planner.plan(grid, s, g)
        assert path is not None
        assert check.path_clear(path.points, 0.01)
        # The same check by hand: points every <= 1 cm along every segment are on non-inflated cells.
        pts = [
            a + t * (b - a)
            for a, b in zip(path.points[:-1], path.points[1:], strict=True)
            for t in np.linspace(0.0, 1.0, int(np.ceil(np.linalg.norm(b - a) / 0.01)) + 1)
        ]
        assert (inflated.value_at(np.array(pts)) == 0).all()


def test_known_detour_in_large_house_2() -> None:
    """With 20 roadmap neighbours this query went round the far side of a pillar by a door (1.20x A*)."""
    house = generate_house(2, "large")
    s, g = np.array([16.216, 2.02]), np.array([8.182, 5.427])
    res = plan_queries(house.grid, [(s, g)], seed=0)
    row = res["rows"][0]
    assert row["ompl_length"] <= 1.15 * row["astar_length"]


def test_benchmark_dict_shape() -> None:
    out = run_benchmark(houses=1, queries=3, seed=0, map_poses=2)
    assert out["astar"]["query_ms"]["n"] == 3 and out["ompl"]["query_ms"]["n"] == 3
    assert out["ompl"]["missed"] == 0
    assert out["mapping"]["frames"] == 24 and out["mapping"]["ms_per_frame"]["n"] == 24
    assert out["frontiers"]["ms"]["n"] == 10
    assert set(out["pass"]) >= {"ompl_finds_whenever_astar_does", "length_ratio_le_1.15", "ompl_median_le_50ms"}


def test_no_nanobind_leak_when_a_process_plans_and_exits() -> None:
    # Planners held in module globals until interpreter exit: the case STACK-NOTES warns about.
    script = textwrap.dedent(
        """
        import numpy as np
        from mjhot.house import generate_house
        from planners.ompl_planner import OMPLPlanner, set_ompl_log_level
        set_ompl_log_level("error")
        house = generate_house(0, "large")
        rng = np.random.default_rng(0)
        PRM = OMPLPlanner()
        RRT = OMPLPlanner("rrt_connect", time_budget=0.3)
        for planner in (PRM, RRT):
            s, g = house.sample_reachable(rng, 2)
            assert planner.plan(house.grid, s, g) is not None, planner.last_failure
        print("planned")
        """
    )
    proc = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert "planned" in proc.stdout
    assert "nanobind: leaked" not in proc.stderr, proc.stderr
    assert "leaked" not in proc.stderr, proc.stderr
