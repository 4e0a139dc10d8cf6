"""Planners on a real generated large house (a reduced `planners.bench_houses`): OMPL finds a path whenever A*
does, no longer than 1.15x A*'s, every path clear at 1 cm; planning in a subprocess leaks nothing at exit. The
benchmark's figures have the sizes a correct benchmark gives, in bands wide enough for a loaded 2-core machine
(speed targets are measured by ``python -m planners.bench_houses``, not asserted here)."""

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


@pytest.mark.slow  # test_ompl_planner.py compares OMPL with A* on random queries in the default run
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
        # Not much shorter either: A*'s simplified path is near-optimal, so a far shorter one cuts corners.
        assert row["ompl_length"] >= 0.9 * row["astar_length"], row
        assert row["astar_clear"] and row["ompl_clear"], row
    assert all(row["astar_length"] is not None for row in rows)
    # Per-query times (medians over 20): a full A* search on a 460 x 900-cell grid takes tens of ms; an OMPL
    # query on the prepared roadmap less than the roadmap's one-off build.
    astar_s = float(np.median([r["astar_s"] for r in rows]))
    ompl_s = float(np.median([r["ompl_s"] for r in rows]))
    assert 1e-3 <= astar_s <= 2.0, astar_s
    assert 1e-4 <= ompl_s <= 1.0 and ompl_s < res["roadmap_build_s"], (ompl_s, res["roadmap_build_s"])
    assert res["roadmap_milestones"] > 100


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


@pytest.mark.slow  # tests/planners/test_bench.py runs the planners benchmark in the default run
def test_benchmark_dict_shape() -> None:
    out = run_benchmark(houses=1, queries=3, seed=0, map_poses=2)
    assert out["astar"]["query_ms"]["n"] == 3 and out["ompl"]["query_ms"]["n"] == 3
    assert out["ompl"]["missed"] == 0
    assert out["mapping"]["frames"] == 24 and out["mapping"]["ms_per_frame"]["n"] == 24
    assert out["frontiers"]["ms"]["n"] == 10
    assert set(out["pass"]) >= {"ompl_finds_whenever_astar_does", "length_ratio_le_1.15", "ompl_median_le_50ms"}
    house = out["per_house"][0]
    assert max(house["footprint_m"]) > 40.0 and 2.0 <= house["mean_astar_length_m"] <= 150.0, house
    assert 1.0 <= house["astar_setup_ms"] <= 20_000.0 and 0.01 <= house["roadmap_build_s"] <= 60.0, house
    # A* on a large house: 1 ms .. 2 s a query (about 55 ms measured); OMPL (about 14 ms) under its roadmap build.
    assert 1.0 <= out["astar"]["query_ms"]["median"] <= 2000.0, out["astar"]
    assert 0.1 <= out["ompl"]["query_ms"]["median"] <= 1000.0, out["ompl"]
    assert out["ompl"]["query_ms"]["median"] < 1000.0 * house["roadmap_build_s"], (out["ompl"], house)
    ratios = out["ompl"]["length_ratio_vs_astar"]
    assert 0.9 <= ratios["p0"] <= ratios["p50"] <= ratios["p100"] <= 1.3, ratios
    # Mapping a MuJoCo-rendered 256x256 frame: about 1 ms measured, well under a second; rendering it a few ms.
    assert 0.01 <= out["mapping"]["ms_per_frame"]["median"] <= 500.0, out["mapping"]
    assert 0.1 <= out["mapping"]["render_ms_per_frame"]["median"] <= 1000.0, out["mapping"]
    assert 0.1 <= out["frontiers"]["ms"]["median"] <= 2000.0, out["frontiers"]
    assert out["frontiers"]["clusters"] > 0 and 0.0 < out["frontiers"]["explored_fraction_of_reachable"] <= 1.0


@pytest.mark.slow  # a fresh process that plans with OMPL: tests/planners/test_ompl_planner.py plans in-process
def test_no_nanobind_leak_when_a_process_plans_and_exits() -> None:
    # Planners held in module globals until interpreter exit: the case that used to print nanobind leak warnings.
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
