"""Planner benchmark on synthetic 45 m x 25 m maps: ``python -m planners.bench`` prints JSON.

``run_benchmark(seed)`` measures, on an office-like map (corridor and rooms) and a tree-of-rooms map at
5 cm (900 x 500 cells):

* ``astar``: per-query ms (median, p95) on random long queries (start and goal >= ``min_distance``
  apart), and the one-off per-map setup (inflation + graph build) ms;
* ``ompl``: the same queries with :class:`OMPLPlanner` (default planner): per-query ms, the one-off
  roadmap build s per map, how many queries fell back to A*, and the OMPL/A* path length ratio's
  distribution (both paths after each planner's own simplification);
* ``frontiers``: :func:`find_frontiers` ms on a partly explored copy of the map;
* ``mapping``: :meth:`DepthMapper.update` ms per 256x256 frame (depth rendered analytically beforehand).
"""

from __future__ import annotations

import json
import time

import numpy as np

from mjhot.grid import UNKNOWN, OccupancyGrid
from planners.astar import GridAStar
from planners.frontiers import find_frontiers
from planners.mapping import CameraIntrinsics, DepthMapper, make_map_grid
from planners.ompl_planner import OMPLPlanner, set_ompl_log_level
from planners.synthetic import (
    heights_from_grid,
    office_grid,
    random_free_points,
    render_depth,
    tree_house_grid,
)


def _stats_ms(seconds: list[float]) -> dict[str, float]:
    a = np.asarray(seconds) * 1000.0
    if a.size == 0:
        return {"median": float("nan"), "p95": float("nan"), "n": 0}
    return {
        "median": round(float(np.median(a)), 2),
        "p95": round(float(np.percentile(a, 95)), 2),
        "n": int(a.size),
    }


def _queries(grid: OccupancyGrid, astar: GridAStar, rng: np.random.Generator, n: int, min_distance: float):
    """``n`` (start, goal) pairs A* can solve, at least ``min_distance`` apart."""
    out = []
    for _ in range(50 * n):
        if len(out) == n:
            break
        s, g = random_free_points(grid, rng, 2)
        if np.linalg.norm(s - g) >= min_distance and astar.plan(grid, s, g) is not None:
            out.append((s, g))
    return out


def run_benchmark(
    seed: int = 0,
    queries_per_map: int = 30,
    min_distance: float = 15.0,
    ompl_planner: str = "prm",
    mapping_frames: int = 8,
) -> dict:
    """Run the benchmark (about 15 s on 2 cores with the defaults) and return the figures as a dict."""
    set_ompl_log_level("warn")
    maps = {
        "office": office_grid(np.random.default_rng(seed)),
        "tree_house": tree_house_grid(np.random.default_rng(seed)),
    }
    astar_ms: list[float] = []
    ompl_ms: list[float] = []
    setup_ms: list[float] = []
    builds: list[float] = []
    ratios: list[float] = []
    fallbacks = 0
    failures = 0
    for name, grid in maps.items():
        rng = np.random.default_rng([seed, len(name)])
        astar = GridAStar(cache_goal_field=False)  # time full queries
        t0 = time.perf_counter()
        astar.prepare(grid)
        setup_ms.append((time.perf_counter() - t0) * 1000.0)
        pairs = _queries(grid, astar, rng, queries_per_map, min_distance)
        astar_paths = []
        for s, g in pairs:
            t0 = time.perf_counter()
            astar_paths.append(astar.plan(grid, s, g))
            astar_ms.append(time.perf_counter() - t0)
        ompl = OMPLPlanner(ompl_planner, seed=seed)
        for (s, g), pa in zip(pairs, astar_paths, strict=True):
            t0 = time.perf_counter()
            po = ompl.plan(grid, s, g)
            dt = time.perf_counter() - t0
            if po is None or pa is None:
                failures += 1
                continue
            build = po.info.get("roadmap_build_s")
            if build is not None:
                builds.append(build)
                dt -= build
            ompl_ms.append(dt)
            fallbacks += po.planner.startswith("astar")
            ratios.append(po.length / pa.length)
    r = np.asarray(ratios)
    pct = [0, 10, 25, 50, 75, 90, 95, 100]

    # Frontiers on the office map with everything outside a 12 m disc unexplored.
    office = maps["office"]
    xs, ys = office.cell_centres()
    cx, cy = np.mean(xs), np.mean(ys)
    explored = office.data.copy()
    explored[(xs[None, :] - cx) ** 2 + (ys[:, None] - cy) ** 2 > 12.0**2] = UNKNOWN
    partial = OccupancyGrid(explored, office.origin, office.resolution)
    frontier_s = []
    for _ in range(20):
        t0 = time.perf_counter()
        fronts = find_frontiers(partial, robot_xy=(cx, cy))
        frontier_s.append(time.perf_counter() - t0)

    # Mapping: 256x256 frames from poses in the office map.
    intr = CameraIntrinsics(256, 256, 60.0)
    heights = heights_from_grid(office)
    rng = np.random.default_rng(seed)
    poses = [
        (float(p[0]), float(p[1]), 0.6, float(rng.uniform(-np.pi, np.pi)))
        for p in random_free_points(office, rng, mapping_frames, clearance=0.5)
    ]
    frames = [render_depth(heights, office.origin, office.resolution, pose, 256, 256, 60.0, far=10.0) for pose in poses]
    mapper = DepthMapper(intr, max_depth=9.9)
    grid = make_map_grid(office.extent[:2], office.extent[2:], office.resolution)
    map_s = []
    for _ in range(3):
        for pose, depth in zip(poses, frames, strict=True):
            t0 = time.perf_counter()
            mapper.update(grid, depth, pose)
            map_s.append(time.perf_counter() - t0)

    return {
        "seed": seed,
        "maps": {k: list(v.shape) for k, v in maps.items()},
        "astar": {"query_ms": _stats_ms(astar_ms), "setup_ms": [round(v, 1) for v in setup_ms]},
        "ompl": {
            "planner": ompl_planner,
            "query_ms": _stats_ms(ompl_ms),
            "roadmap_build_s": [round(v, 3) for v in builds],
            "fallbacks_to_astar": int(fallbacks),
            "failures": int(failures),
            "length_ratio_vs_astar": {
                f"p{p}": round(float(np.percentile(r, p)), 4) if r.size else float("nan") for p in pct
            },
            "frac_ratio_over_1.15": round(float(np.mean(r > 1.15)), 4) if r.size else float("nan"),
        },
        "frontiers": {"ms": _stats_ms(frontier_s), "clusters": len(fronts)},
        "mapping": {"ms_per_256_frame": _stats_ms(map_s), "stride": mapper.stride},
    }


def main() -> None:
    print(json.dumps(run_benchmark(), indent=2))


if __name__ == "__main__":
    main()
