"""How far `planners.mapsim.MapSimulator` reproduces the map HTP builds from rendered depth, and how much faster.

``python -m planners.mapsim_check [--houses 20] [--steps 200] [--out docs/bench/mapsim.json]`` (or, with the
entry point registered, ``mjhot bench mapsim``) prints JSON. In each of ``houses`` val houses (seeds from
`mjhot.episodes.dataset.SPLITS`, size class ``size``) a Long-HOT episode is set up as ``make_longhot_env``
sets it up (its targets, container, goal and distractors on the floor), and the robot is driven for ``steps``
frames by a nearest-frontier explorer: a full turn on the spot, then to the nearest frontier of the
depth-built map, on A* paths through the house's reachable space, in the robot's own moves (0.25 m
forward, 30 degree turns; poses are set directly, the true pose being what both maps are given). At every
pose two `EgoMap`s, with HTP's parameters (``max_depth`` 8 m, the robot's camera), are updated:

* *depth*: ``EgoMap.integrate`` on the rendered ``robot/depth`` frame, the props' pixels masked as HTP masks
  them (``ignore``; here from a segmentation render, so every prop pixel is masked and nothing else);
* *sim*: `MapSimulator.observe` on the house's geometry at 1 cm (`sensed_grid`) with its heights
  (`sensed_tops`: the camera sees over low furniture); *sim_2d*: the same without heights (2D visibility).

Figures, per house and their median over houses: for each class (free, occupied, unknown), of the cells the
depth map gives that class, the fraction the simulator gives the same (``unknown`` over the box both maps
explored, so that the map's far, never-seen cells do not swamp it); ``overall``: the fraction of cells in that
box on which the maps agree, and ``overall_known`` the same over the cells either map knows.
``occupied_within_1_cell``: depth-OCCUPIED cells with a simulated OCCUPIED cell in their 3x3 neighbourhood (the
two rasterisations may put an obstacle's edge in neighbouring cells); ``disagreeing_cells`` counts cells by
(depth class -> simulated class). Speed: per step, the render (depth frame only) plus ``integrate`` against ``observe``
(medians, ms, and their ratio), and the simulator replaying every pose in a loop (steps per second).
"""

from __future__ import annotations

import argparse
import math
import os
import shlex
import sys
import time
from dataclasses import replace

import numpy as np

from mjhot.bench.common import code_version, machine_info, print_json, utc_now
from mjhot.env import make_environment
from mjhot.episodes.dataset import SPLITS, house_seed
from mjhot.episodes.distractors import sample_distractors
from mjhot.episodes.levels import get_level
from mjhot.episodes.sampling import sample_episode
from mjhot.geodesic import GeodesicCache
from mjhot.geometry import wrap_angle
from mjhot.grid import FREE, OCCUPIED, UNKNOWN
from mjhot.house import House, generate_house
from mjhot.house.solids import GROUP_PROPS
from mjhot.robot import DiffDriveRobot
from mjhot.tasks.longhot import LongHOT
from planners.astar import GridAStar
from planners.egomap import EgoMap
from planners.frontiers import find_frontiers
from planners.mapsim import MapSimulator, sensed_grid, sensed_tops

FORWARD_M = 0.25  # the robot's discrete moves (mjhot.robot.drive.DriveParams)
TURN = math.radians(30.0)
REPLAN_EVERY = 8  # forward moves before the explorer picks the nearest frontier again (the map has grown)
CLASSES = {"free": FREE, "occupied": OCCUPIED, "unknown": UNKNOWN}


def val_episode(house: House, k: int = 4, distractors: int = 8, seed: int = 0):
    """One default-level Long-HOT episode in ``house`` with ``distractors`` distractors, drawn as
    `mjhot.episodes.dataset.generate_dataset` draws a house's first episode (its seed key)."""
    key = [house.seed, sum(map(ord, house.size_class)), sum(map(ord, "default")), k]
    rng = np.random.default_rng(np.random.SeedSequence([*key, seed]))
    cache = GeodesicCache(house.grid, house.reachable)
    ep = sample_episode(house, get_level("default"), k, rng, f"mapsim-{house.seed}", cache)
    taken = [ep.start[:2], ep.goal, ep.container, *ep.objects]
    rng_d = np.random.default_rng(np.random.SeedSequence([*key, seed, 0xD157]))
    return replace(ep, distractors=sample_distractors(house, taken, distractors, rng_d))


class FrontierDriver:
    """Poses of a nearest-frontier explorer: the moves HTP's nearest-frontier agent makes, planned on the
    house's own grid (so every pose is reachable) towards the nearest frontier of ``emap`` (the depth map)."""

    def __init__(self, house: House, emap: EgoMap, rng: np.random.Generator) -> None:
        self.house = house
        self.map = emap
        self.rng = rng
        self.planner = GridAStar(robot_radius=house.spec.robot_radius)
        self.moves: list[tuple[float, float, float]] = []

    def next_pose(self, pose: np.ndarray) -> np.ndarray:
        """The pose after the next move from ``pose``."""
        if not self.moves:
            self._plan(pose)
        if not self.moves:  # nowhere to go: look around
            return np.array([pose[0], pose[1], wrap_angle(pose[2] + TURN)])
        return np.array(self.moves.pop(0))

    def _plan(self, pose: np.ndarray) -> None:
        emap, house = self.map, self.house
        xy = np.asarray(pose[:2], dtype=np.float64)
        box = emap.box_around(xy[None, :], 1.0)
        targets = [
            f.representative
            for f in find_frontiers(emap.window(box), robot_xy=xy)
            if np.hypot(*(f.representative - xy)) > 1.0 and bool(house.is_reachable(f.representative))
        ]
        targets.sort(key=lambda p: float(np.hypot(*(p - xy))))
        tries = targets[:3] + list(house.sample_reachable(self.rng, 2))
        for goal in tries:
            path = self.planner.plan(house.grid, xy, goal)
            if path is not None and path.length > FORWARD_M:
                self.moves = _moves_along(path.resampled(FORWARD_M), float(pose[2]))
                return

    def scan(self, pose: np.ndarray) -> None:
        """A full turn on the spot (12 moves), as HTP starts an episode."""
        self.moves = [(float(pose[0]), float(pose[1]), wrap_angle(float(pose[2]) + TURN * (i + 1))) for i in range(12)]


def _moves_along(points: np.ndarray, yaw: float) -> list[tuple[float, float, float]]:
    """The robot's moves along ``points`` (0.25 m apart): turns of 30 degrees until the next point lies within
    15 degrees of the heading, then a forward move onto it; the first `REPLAN_EVERY` forward moves only."""
    moves: list[tuple[float, float, float]] = []
    x, y = float(points[0, 0]), float(points[0, 1])
    forwards = 0
    for p in points[1:]:
        want = math.atan2(p[1] - y, p[0] - x)
        err = wrap_angle(want - yaw)
        while abs(err) > TURN / 2:
            yaw = wrap_angle(yaw + math.copysign(TURN, err))
            moves.append((x, y, yaw))
            err = wrap_angle(want - yaw)
        x, y = float(p[0]), float(p[1])
        moves.append((x, y, yaw))
        forwards += 1
        if forwards == REPLAN_EVERY:
            break
    return moves


def agreement(depth_map: EgoMap, sim_map: EgoMap) -> dict:
    """Per class, of the depth map's cells of that class the fraction the simulated map gives the same, over
    the union of both maps' explored boxes; the overall agreement there and over the cells either knows."""
    boxes = [b for b in (depth_map.explored_box, sim_map.explored_box) if b is not None]
    if not boxes:
        return {}
    r0, c0 = min(b[0] for b in boxes), min(b[1] for b in boxes)
    r1, c1 = max(b[2] for b in boxes), max(b[3] for b in boxes)
    a = depth_map.require().data[r0:r1, c0:c1]
    b = sim_map.require().data[r0:r1, c0:c1]
    out: dict = {}
    for name, value in CLASSES.items():
        m = a == value
        out[name] = round(float((b[m] == value).mean()), 4) if m.any() else None
        out[f"{name}_cells_depth"] = int(m.sum())
        out[f"{name}_cells_sim"] = int((b == value).sum())
    occ = (a == OCCUPIED).astype(np.uint8)
    sim_occ = np.pad(b == OCCUPIED, 1)
    near = np.zeros(a.shape, dtype=bool)
    for dr in range(3):
        for dc in range(3):
            near |= sim_occ[dr : dr + a.shape[0], dc : dc + a.shape[1]]
    out["occupied_within_1_cell"] = round(float(near[occ.astype(bool)].mean()), 4) if occ.any() else None
    known = (a != UNKNOWN) | (b != UNKNOWN)
    out["overall"] = round(float((a == b).mean()), 4)
    out["overall_known"] = round(float((a[known] == b[known]).mean()), 4) if known.any() else None
    # Where they disagree, by (depth, sim) class pair: what the simulator misses or adds.
    names = {v: k for k, v in CLASSES.items()}
    pairs: dict[str, int] = {}
    for va in CLASSES.values():
        for vb in CLASSES.values():
            if va != vb:
                pairs[f"{names[va]}->{names[vb]}"] = int(((a == va) & (b == vb)).sum())
    out["disagreeing_cells"] = pairs
    return out


def check_house(
    index: int, size: str = "large", steps: int = 200, split: str = "val", seed: int = 0, keep_maps: bool = False
) -> dict:
    """Drive ``steps`` frames in house ``index`` of ``split`` and compare the two maps (see the module
    docstring). With ``keep_maps`` the result also holds both `EgoMap`s and the poses (under ``_maps``)."""
    t_start = time.perf_counter()
    house = generate_house(house_seed(split, index), size)
    ep = val_episode(house, seed=seed)
    # What make_longhot_env(episodes=[ep]) builds, without generating the house a second time.
    env = make_environment(LongHOT(house, [ep], DiffDriveRobot(sensors="paper")), seed)
    try:
        env.reset()
        physics, robot = env.physics, env.task.robot
        model = physics.model.ptr
        props = np.flatnonzero(np.asarray(model.geom_group) == GROUP_PROPS)
        cam = robot.camera_config
        depth_map = EgoMap(cam, resolution=house.grid.resolution, max_depth=8.0)
        truth, tops = sensed_grid(house), sensed_tops(house)

        def simulator(heights: np.ndarray | None) -> MapSimulator:
            return MapSimulator(truth, EgoMap(cam, resolution=house.grid.resolution, max_depth=8.0), heights=heights)

        sims = {"sim": simulator(tops), "sim_2d": simulator(None)}
        pose = np.asarray(robot.true_pose(physics), dtype=np.float64)
        depth_map.reset((float(pose[0]), float(pose[1])))
        for sim in sims.values():
            sim.reset((float(pose[0]), float(pose[1])))
        driver = FrontierDriver(house, depth_map, np.random.default_rng([index, seed]))
        driver.scan(pose)
        render_s, integrate_s, poses = [], [], []
        observe_s: dict[str, list[float]] = {k: [] for k in sims}
        for _ in range(steps):
            robot.place(physics, float(pose[0]), float(pose[1]), float(pose[2]))
            true = np.asarray(robot.true_pose(physics), dtype=np.float64)
            t0 = time.perf_counter()
            depth = np.array(robot.depth(physics))
            t1 = time.perf_counter()
            ignore = np.isin(robot.camera.segment(physics), props)
            t2 = time.perf_counter()
            depth_map.integrate(depth, true, ignore=ignore)
            t3 = time.perf_counter()
            render_s.append(t1 - t0)
            integrate_s.append(t3 - t2)
            for name, sim in sims.items():
                t0 = time.perf_counter()
                sim.observe(true)
                observe_s[name].append(time.perf_counter() - t0)
            poses.append(true)
            pose = driver.next_pose(true)
    finally:
        env.close()
    out: dict = {"house": f"{size}/{house.seed}", "footprint_m": [round(v, 1) for v in house.footprint], "steps": steps}
    for name, sim in sims.items():
        out[name] = agreement(depth_map, sim.map)
        # The simulator alone over the same poses, in a loop: its throughput without the renderer beside it.
        replay = simulator(sim.heights)
        replay.reset(tuple(poses[0][:2]))
        t0 = time.perf_counter()
        for p in poses:
            replay.observe(p)
        loop_s = time.perf_counter() - t0
        assert np.array_equal(replay.map.require().data, sim.map.require().data)  # deterministic
        out[name]["observe_ms"] = round(float(np.median(observe_s[name])) * 1e3, 3)
        out[name]["loop_steps_per_s"] = round(len(poses) / loop_s, 1)
    out["render_ms"] = round(float(np.median(render_s)) * 1e3, 3)
    out["integrate_ms"] = round(float(np.median(integrate_s)) * 1e3, 3)
    out["render_integrate_ms"] = round(float(np.median(np.asarray(render_s) + np.asarray(integrate_s))) * 1e3, 3)
    out["wall_s"] = round(time.perf_counter() - t_start, 1)
    if keep_maps:
        out["_maps"] = {"depth": depth_map, "poses": np.array(poses), "truth": truth, "house": house}
        out["_maps"].update({name: sim.map for name, sim in sims.items()})
    return out


def run_mapsim_check(
    houses: int = 20, steps: int = 200, size: str = "large", split: str = "val", seed: int = 0, command: str = ""
) -> dict:
    """The check over houses ``0 .. houses-1`` of ``split`` (about 10 s a large house on 2 cores): per-house
    figures, their medians, the speed comparison and provenance (command, machine, time, commit)."""
    if split not in SPLITS:
        raise ValueError(f"unknown split {split!r}: accepted are {', '.join(SPLITS)}")
    t0 = time.perf_counter()
    rows = [check_house(i, size, steps, split, seed) for i in range(houses)]

    def median(values: list) -> float | None:
        vals = [v for v in values if v is not None]
        return round(float(np.median(vals)), 4) if vals else None

    keys = ["free", "occupied", "unknown", "occupied_within_1_cell", "overall", "overall_known"]
    render_ms = median([r["render_integrate_ms"] for r in rows])
    speed: dict = {"render_integrate_ms": render_ms}
    for name in ("sim", "sim_2d"):
        sim_ms = median([r[name]["observe_ms"] for r in rows])
        speed[name] = {
            "observe_ms": sim_ms,
            "steps_per_s": round(1e3 / sim_ms, 1) if sim_ms else None,
            "loop_steps_per_s": median([r[name]["loop_steps_per_s"] for r in rows]),
            "speedup_vs_render_integrate": round(render_ms / sim_ms, 1) if render_ms and sim_ms else None,
        }
    info = machine_info()
    return {
        "benchmark": "mapsim",
        "command": command or "python -m planners.mapsim_check",
        "time": utc_now(),
        **info,
        "commit": code_version()["commit"],
        "load_average": [round(v, 2) for v in os.getloadavg()],
        "setup": {
            "split": split,
            "size": size,
            "houses": houses,
            "steps_per_house": steps,
            "seed": seed,
            "map": "EgoMap(robot camera 256x256, 90 deg, 5 cm cells, max_depth 8 m, stride 2)",
            "poses": "nearest-frontier explorer on the house's reachable space, 0.25 m / 30 deg moves, true pose",
            "props": "masked from the depth map (segmentation: every prop geom)",
            "sim": "MapSimulator(sensed_grid(house), heights=sensed_tops(house)): sees over low furniture",
            "sim_2d": "MapSimulator(sensed_grid(house)): 2D, stops at the first occupied cell",
        },
        "agreement_median": {name: {k: median([r[name][k] for r in rows]) for k in keys} for name in ("sim", "sim_2d")},
        "speed_median": speed,
        "houses": rows,
        "wall_s": round(time.perf_counter() - t0, 1),
    }


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m planners.mapsim_check", description=__doc__.split("\n")[0])
    ap.add_argument("--houses", type=int, default=20)
    ap.add_argument("--steps", type=int, default=200)
    ap.add_argument("--size", default="large")
    ap.add_argument("--split", default="val", choices=sorted(SPLITS))
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", default=None, help="also write the JSON here")
    args = ap.parse_args(argv)
    os.environ.setdefault("MUJOCO_GL", "egl")
    command = shlex.join(["python", "-m", "planners.mapsim_check", *(sys.argv[1:] if argv is None else argv)])
    result = run_mapsim_check(args.houses, args.steps, args.size, args.split, args.seed, command)
    print_json(result, args.out)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
