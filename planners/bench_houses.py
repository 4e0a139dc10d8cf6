"""Planner check on real generated houses: ``python -m planners.bench_houses [--out docs/bench/planners.json]``.

`run_benchmark(houses, queries, seed)` takes the large houses ``generate_house(s, "large")`` for
``s in range(houses)`` (over 40 m long) and, on each house's ground-truth grid:

* ``queries`` random point-goal queries (start and goal uniform over the house's reachable space) with
  :class:`GridAStar` (the reference; the goal-field cache is off so each query is a full search) and
  :class:`OMPLPlanner` (its default planner, roadmap built once per house and timed apart). It reports
  the per-query time of both (median, p95), OMPL's path length over A*'s after each planner's own
  simplification (distribution), queries A* solved and OMPL did not (``missed``; counted without and
  with OMPL's A* fallback: ``ompl_alone_missed`` are queries where OMPL itself found nothing or failed
  its re-check and the fallback answered), and whether every path is clear at 1 cm on the grid inflated
  by the robot radius (`planners.collision.FreeSpace.path_clear`);
* mapping: :meth:`DepthMapper.update` time per 256x256 frame on depth *rendered by MuJoCo* in the first
  house (the robot's head camera, 12 headings at each of ``map_poses`` random reachable poses), into a
  grid covering the house;
* frontiers: :func:`find_frontiers` time on the map those frames built.

Targets: OMPL finds a path whenever A* does, its length <= 1.15x A*'s, median query time
<= 50 ms for OMPL and <= 100 ms for A*.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import time
from pathlib import Path

import numpy as np

from mjhot.bench.common import machine_info
from mjhot.env import make_roam_env
from mjhot.house import generate_house
from mjhot.robot import RADIUS
from mjhot.robot.body import CAMERA_FORWARD
from planners.astar import GridAStar
from planners.collision import FreeSpace
from planners.frontiers import find_frontiers
from planners.mapping import CameraIntrinsics, DepthMapper, make_map_grid
from planners.ompl_planner import OMPLPlanner, set_ompl_log_level

TARGETS = {"ompl_median_ms": 50.0, "astar_median_ms": 100.0, "max_length_ratio": 1.15}
RATIO_PERCENTILES = (0, 10, 25, 50, 75, 90, 95, 99, 100)


def _stats_ms(seconds: list[float]) -> dict[str, float]:
    a = np.asarray(seconds, dtype=np.float64) * 1000.0
    if a.size == 0:
        return {"median": float("nan"), "p95": float("nan"), "max": float("nan"), "n": 0}
    return {
        "median": round(float(np.median(a)), 2),
        "p95": round(float(np.percentile(a, 95)), 2),
        "max": round(float(a.max()), 2),
        "n": int(a.size),
    }


def house_queries(house, queries: int, seed: int) -> list[tuple[np.ndarray, np.ndarray]]:
    """``queries`` (start, goal) pairs drawn uniformly from the house's reachable space."""
    rng = np.random.default_rng([seed, house.seed])
    pts = house.sample_reachable(rng, 2 * queries)
    return [(pts[2 * i], pts[2 * i + 1]) for i in range(queries)]


def plan_queries(
    grid,
    pairs: list[tuple[np.ndarray, np.ndarray]],
    seed: int = 0,
    robot_radius: float = RADIUS,
    ompl_options: dict | None = None,
) -> dict:
    """Run every query with A* and OMPL (``OMPLPlanner(**ompl_options)``, default settings unless given) on
    ``grid``; per-query records plus setup times."""
    astar = GridAStar(robot_radius=robot_radius, cache_goal_field=False)
    t0 = time.perf_counter()
    astar.prepare(grid)
    astar_setup = time.perf_counter() - t0
    ompl = OMPLPlanner(**{"robot_radius": robot_radius, "seed": seed, **(ompl_options or {})})
    t0 = time.perf_counter()
    ompl.prepare(grid)
    roadmap_s = time.perf_counter() - t0
    check = FreeSpace(grid, robot_radius)
    rows = []
    for s, g in pairs:
        t0 = time.perf_counter()
        pa = astar.plan(grid, s, g)
        ta = time.perf_counter() - t0
        t0 = time.perf_counter()
        po = ompl.plan(grid, s, g)
        to = time.perf_counter() - t0
        rows.append(
            {
                "start": [round(float(v), 3) for v in s],
                "goal": [round(float(v), 3) for v in g],
                "astar_s": ta,
                "ompl_s": to,
                "astar_length": None if pa is None else pa.length,
                "ompl_length": None if po is None else po.length,
                "ompl_planner": None if po is None else po.planner,
                "astar_clear": None if pa is None else check.path_clear(pa.points, 0.01),
                "ompl_clear": None if po is None else check.path_clear(po.points, 0.01),
                "astar_failure": None if pa is not None else str(astar.last_failure),
                "ompl_failure": None if po is not None else str(ompl.last_failure),
            }
        )
    return {
        "astar_setup_s": astar_setup,
        "roadmap_build_s": roadmap_s,
        "roadmap_milestones": ompl.roadmap_size(),
        "rows": rows,
    }


def mapping_and_frontiers(house, map_poses: int = 24, seed: int = 0) -> dict:
    """Render the head camera's depth at random poses in ``house``; time mapping and frontier extraction."""
    os.environ.setdefault("MUJOCO_GL", "egl")
    env = make_roam_env(house=house)
    try:
        env.reset()
        robot, physics = env.task.robot, env.physics
        cfg = robot.camera_config
        rng = np.random.default_rng([seed, house.seed, 7])
        frames = []
        render_s = []
        for x, y in house.sample_reachable(rng, map_poses):
            for k in range(12):
                yaw = -math.pi + k * math.radians(30)
                robot.place(physics, float(x), float(y), yaw)
                t0 = time.perf_counter()
                depth = robot.camera.render(physics).depth.copy()
                render_s.append(time.perf_counter() - t0)
                cam = (float(x) + CAMERA_FORWARD * math.cos(yaw), float(y) + CAMERA_FORWARD * math.sin(yaw))
                frames.append((depth, (cam[0], cam[1], cfg.mount_height, yaw)))
    finally:
        env.close()
    intr = CameraIntrinsics(cfg.width, cfg.height, cfg.fovy)
    mapper = DepthMapper(intr, max_depth=8.0, free_radius=0.23)
    grid = make_map_grid(house.grid.origin, house.grid.extent[2:], house.grid.resolution)
    map_s = []
    for depth, pose in frames:
        t0 = time.perf_counter()
        mapper.update(grid, depth, pose)
        map_s.append(time.perf_counter() - t0)
    last = frames[-1][1][:2]
    frontier_s = []
    fronts = []
    for _ in range(10):
        t0 = time.perf_counter()
        fronts = find_frontiers(grid, robot_xy=last)
        frontier_s.append(time.perf_counter() - t0)
    explored = float(np.mean(grid.data[house.reachable] != -1))
    return {
        "mapping": {
            "ms_per_frame": _stats_ms(map_s),
            "frame": f"{cfg.width}x{cfg.height}, fovy {cfg.fovy:g} deg, rendered by MuJoCo",
            "stride": mapper.stride,
            "max_depth_m": mapper.max_depth,
            "frames": len(frames),
            "grid_shape": list(grid.shape),
            "render_ms_per_frame": _stats_ms(render_s),
        },
        "frontiers": {
            "ms": _stats_ms(frontier_s),
            "clusters": len(fronts),
            "map_poses": map_poses,
            "explored_fraction_of_reachable": round(explored, 3),
            "grid_shape": list(grid.shape),
        },
    }


def run_benchmark(
    houses: int = 3, queries: int = 100, seed: int = 0, map_poses: int = 24, ompl_options: dict | None = None
) -> dict:
    """The whole check as a dict (about 25 s on 2 cores with the defaults). ``ompl_options`` go to
    `OMPLPlanner` (e.g. ``{"neighbours": 30}``); without them it is the default planner."""
    set_ompl_log_level("error")
    astar_ms: list[float] = []
    ompl_ms: list[float] = []
    ratios: list[float] = []
    per_house = []
    missed: list[dict] = []
    alone_missed = 0
    unclear = {"astar": 0, "ompl": 0}
    astar_failures = 0
    first = None
    for s in range(houses):
        house = generate_house(s, "large")
        first = first or house
        res = plan_queries(
            house.grid,
            house_queries(house, queries, seed),
            seed=seed,
            robot_radius=house.spec.robot_radius,
            ompl_options=ompl_options,
        )
        house_ratios = []
        for row in res["rows"]:
            astar_ms.append(row["astar_s"])
            ompl_ms.append(row["ompl_s"])
            if row["astar_length"] is None:
                astar_failures += 1
                continue
            if row["ompl_length"] is None:
                missed.append({"house": s, **{k: row[k] for k in ("start", "goal", "ompl_failure")}})
                continue
            alone_missed += row["ompl_planner"].startswith("astar")
            unclear["astar"] += not row["astar_clear"]
            unclear["ompl"] += not row["ompl_clear"]
            if row["astar_length"] > 0:
                house_ratios.append(row["ompl_length"] / row["astar_length"])
        ratios += house_ratios
        per_house.append(
            {
                "house": f"large/{s}",
                "grid_shape": list(house.grid.shape),
                "footprint_m": list(house.footprint),
                "astar_setup_ms": round(res["astar_setup_s"] * 1000, 1),
                "roadmap_build_s": round(res["roadmap_build_s"], 3),
                "roadmap_milestones": res["roadmap_milestones"],
                "astar_query_ms": _stats_ms([r["astar_s"] for r in res["rows"]]),
                "ompl_query_ms": _stats_ms([r["ompl_s"] for r in res["rows"]]),
                "max_length_ratio": round(max(house_ratios), 4) if house_ratios else float("nan"),
                "mean_astar_length_m": round(
                    float(np.mean([r["astar_length"] for r in res["rows"] if r["astar_length"] is not None])), 2
                ),
            }
        )
    r = np.asarray(ratios)
    out = {
        "benchmark": "planners_houses",
        "houses": houses,
        "queries_per_house": queries,
        "seed": seed,
        "astar": {"query_ms": _stats_ms(astar_ms), "failures": astar_failures},
        "ompl": {
            "planner": OMPLPlanner(**(ompl_options or {})).planner,
            "options": dict(ompl_options or {}),
            "query_ms": _stats_ms(ompl_ms),
            "missed": len(missed),
            "missed_queries": missed,
            "ompl_alone_missed": int(alone_missed),
            "length_ratio_vs_astar": {
                f"p{p}": round(float(np.percentile(r, p)), 4) if r.size else float("nan") for p in RATIO_PERCENTILES
            },
            "frac_ratio_over_1.15": round(float(np.mean(r > 1.15)), 4) if r.size else float("nan"),
        },
        "paths_not_clear_at_1cm": unclear,
        "per_house": per_house,
    }
    if first is not None:
        out.update(mapping_and_frontiers(first, map_poses=map_poses, seed=seed))
    out["targets"] = TARGETS
    out["pass"] = {
        "ompl_finds_whenever_astar_does": len(missed) == 0,
        "length_ratio_le_1.15": bool(r.size == 0 or r.max() <= TARGETS["max_length_ratio"]),
        "ompl_median_le_50ms": out["ompl"]["query_ms"]["median"] <= TARGETS["ompl_median_ms"],
        "astar_median_le_100ms": out["astar"]["query_ms"]["median"] <= TARGETS["astar_median_ms"],
        "all_paths_clear_at_1cm": unclear["astar"] == 0 and unclear["ompl"] == 0,
    }
    return out


def main(argv: list[str] | None = None) -> dict:
    p = argparse.ArgumentParser(description="Planner check on generated large houses (prints JSON).")
    p.add_argument("--houses", type=int, default=3)
    p.add_argument("--queries", type=int, default=100)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--map-poses", type=int, default=24)
    p.add_argument(
        "--ompl-option",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="an OMPLPlanner keyword (repeatable), e.g. neighbours=30 or planner=prm_star",
    )
    p.add_argument("--out", default="", help="also write the JSON here (e.g. docs/bench/planners.json)")
    args = p.parse_args(argv)
    options: dict = {}
    for item in args.ompl_option:
        key, sep, value = item.partition("=")
        if not sep:
            p.error(f"--ompl-option needs KEY=VALUE, got {item!r}")
        try:
            options[key] = json.loads(value)
        except json.JSONDecodeError:
            options[key] = value
    result = {
        **run_benchmark(args.houses, args.queries, args.seed, args.map_poses, options or None),
        "command": " ".join(["python -m planners.bench_houses", *(argv if argv is not None else sys.argv[1:])]),
        **machine_info(),
    }
    text = json.dumps(result, indent=2)
    print(text)
    if args.out:
        Path(args.out).parent.mkdir(parents=True, exist_ok=True)
        Path(args.out).write_text(text + "\n")
    return result


if __name__ == "__main__":
    main()
