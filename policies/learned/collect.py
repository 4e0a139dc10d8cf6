"""`mjhot collect`: frames with perception labels in train (or val) houses, for HTP's learned modules.

Two modes, the same labels (`policies.learned.frames`) under the benchmark's look (realistic visuals, the
episodes' props and distractors):

``--mode episodes`` (the default). Exploring agents (HTP-NearestFrontier, and the depth-aware random walk for a
share of the episodes) play the episodes of a dataset, noiseless sensors; every ``every``-th step's frame is
kept with

* closeness, per target colour, the container and the goal: max(1 - d / 5, 0), d the true distance, where a
  segmentation render shows at least `MIN_VISIBLE_PX` pixels of the object (so 0 when it is out of the field
  of view, occluded or held), 0 beyond 5 m;
* exploration, per sector of the heading: for the farthest frontier cell of the robot's own map (built from
  its depth frames and odometry, as HTP builds it) in the sector, max(max_o (d_a,o - d_f,o) / 5, 0) over the
  objects not found yet (none of their labels above 0 so far this episode), with geodesic distances on the
  house's true map; 0 where the sector has no frontier;
* a mask of object pixels.

One shard per episode, written when the episode is done. Each episode's agent and walk are seeded from the
episode id and ``--seed``.

``--mode poses``. No agent, no steps: in each house of the dataset, each episode's scene is set up as the task
sets it (props, distractors), and robot poses are drawn on reachable cells, every heading, about
``--object-share`` of them aimed at an object within 5 m in sight (`policies.learned.poses`); each pose is
rendered once and labelled as above, except the exploration labels (a lone pose has no map: 0, with
``explore_frontier`` False and ``explore_labels`` False in the meta). The house compiles once for all its
poses; ``--sensors noisy`` gives the frames the noisy depth. Shards of at most ``--chunk`` frames, each seeded
from the house, the episode, the chunk and ``--seed``. About 5x the frames per CPU hour of the episode
mode at 300 frames a house on a 2-core machine (docs/bench/collect.json, remade by `mjhot collect --bench`).

A rerun into the same folder skips the shards there with the same settings, so nothing is lost on a crash; the
same command gives the same frames whatever the number of workers.

    mjhot collect --dataset train_mini --out data/perception/train             # 12,000 frames, every 3rd step
    mjhot collect --dataset val_mini --out data/perception/val --frames 3000 --every 6
    mjhot collect --mode poses --dataset train_mini --out data/perception/train_poses --frames 50000
    mjhot collect --bench                      # frames per hour of both modes -> docs/bench/collect.json
"""

from __future__ import annotations

import argparse
import json
import math
import os
import shlex
import sys
import tempfile
import time
from concurrent.futures import as_completed
from dataclasses import asdict
from pathlib import Path

import numpy as np
from tqdm import tqdm

from mjhot.agents import env_info, episode_seed, make_agent
from mjhot.bench.common import code_version, machine_info, print_json
from mjhot.env import make_longhot_env
from mjhot.episodes.dataset import EpisodeDataset, load_dataset
from mjhot.parallel import process_pool
from mjhot.robot.noise import SENSOR_PRESETS
from mjhot.walk import RandomWalk
from planners.egomap import EgoMap
from planners.frontiers import find_frontiers
from policies.htp.config import HTPConfig
from policies.learned.collection import (
    POSE_PREFIX,
    CollectSettings,
    PoseSettings,
    check_dataset,
    check_folder_mode,
    colour_module,
    frame_row,
    same_settings,
    scene_meta,
)
from policies.learned.frames import (
    EXPLORE_SECTORS_DEG,
    SCHEMA_VERSION,
    exploration_label,
    sector_of,
    true_view,
    write_shard,
)
from policies.learned.poses import _house_job, collect_poses, plan
from policies.learned.safe import read_npz

AGENTS = ("htp", "random")
MODES = ("episodes", "poses")
FRONTIER_MIN_CELLS = 5  # HTPConfig.frontier_min_size: the frontiers HTP itself would consider
__all__ = ["POSE_PREFIX", "CollectSettings", "PoseSettings", "collect", "main", "run_benchmark"]


def agent_of(settings: CollectSettings, index: int, episodes: int) -> str:
    """Which agent plays episode ``index``: the random walk on an even spread of ``random_share`` of them."""
    n_random = round(settings.random_share * episodes)
    if n_random == 0:
        return "htp"
    stride = episodes / n_random
    return "random" if any(int(j * stride) == index for j in range(n_random)) else "htp"


def shard_name(episode_id: str) -> str:
    return f"frames-{episode_id}.npz"


def _episode_job(job: tuple[CollectSettings, int, str, str]) -> tuple[str, int, float]:
    """Play episode ``index`` of the dataset and write its shard; returns (episode id, frames, seconds)."""
    settings, index, agent_name, out = job
    t0 = time.perf_counter()
    code = code_version()  # cached per worker process: taken before the episode plays, not after
    ds = load_dataset(settings.dataset)
    ep = ds.episodes[index]
    budget = settings.per_episode(len(ds.episodes))
    env = make_longhot_env(episodes=[ep])
    try:
        task = env.task
        info = env_info(env)
        seed = (episode_seed(ep.episode_id) ^ settings.seed) & 0x7FFFFFFF
        if agent_name == "htp":
            agent = make_agent("htp-nearest")
            agent.seed(seed)
            agent.configure(info)
            agent.reset()
        else:
            agent = RandomWalk(seed)
        k = ep.k
        cfg = HTPConfig()
        colour = colour_module(k, info.camera)
        ego = EgoMap(info.camera, size_m=cfg.map_size_m, max_depth=cfg.max_depth)
        found = np.zeros(k + 2, dtype=bool)
        rows: dict[str, list] = {}
        ts = env.reset()
        physics = env.physics  # the reset may have built a new one
        ego.reset(tuple(np.asarray(ts.observation["robot/pose"], dtype=np.float64)[:2]))
        steps = min(budget * settings.every, info.max_steps)
        for t in range(steps + 1):
            obs = ts.observation
            rgb, depth = np.asarray(obs["robot/rgb"]), np.asarray(obs["robot/depth"])
            odom = np.asarray(obs["robot/pose"], dtype=np.float64)
            view = true_view(task, physics, k)
            ego.integrate(depth, odom, ignore=view.mask >= 0)  # props are not obstacles (HTP leaves them out too)
            if t % settings.every == 0 and len(rows.get("step", [])) < budget:
                explore, has_frontier = _exploration_labels(task, ego, odom, view.where, ~found)
                row = frame_row(view, rgb, depth, odom, colour, settings.resolution, explore, has_frontier, t)
                for key, v in row.items():
                    rows.setdefault(key, []).append(v)
            found |= view.closeness > 0
            if ts.last() or t == steps:
                break
            ts = env.step(int(agent(ts)))
        arrays = {key: np.stack(v) for key, v in rows.items()}
        meta = {
            **scene_meta(ds, ep, info, settings, code),
            "mode": "episodes",
            "explore_labels": True,
            "agent": agent_name,
            "agent_seed": seed,
        }
        write_shard(Path(out) / shard_name(ep.episode_id), arrays, meta)
        return ep.episode_id, int(arrays["step"].shape[0]), time.perf_counter() - t0
    finally:
        env.close()


def _exploration_labels(task, ego, odom, where, not_found) -> tuple[np.ndarray, np.ndarray]:
    """Per sector: the label of its farthest frontier cell, and whether it has one (module docstring). The
    map is in the odometry frame, which is the world frame under the noiseless sensors the collector uses."""
    out = np.zeros(len(EXPLORE_SECTORS_DEG), dtype=np.float32)
    has = np.zeros(len(EXPLORE_SECTORS_DEG), dtype=bool)
    box = ego.box_around(np.array([odom[:2]]), 0.5)
    view = ego.window(box)
    clusters = find_frontiers(view, min_size=FRONTIER_MIN_CELLS, robot_xy=odom[:2])
    if not clusters:
        return out, has
    cells = np.concatenate([c.cells for c in clusters])
    xy = view.cell_to_world(cells)
    rel = xy - odom[:2]
    bearing = np.degrees(np.arctan2(rel[:, 1], rel[:, 0]) - odom[2])
    bearing = (bearing + 180.0) % 360.0 - 180.0
    far = np.hypot(rel[:, 0], rel[:, 1])
    objects = [i for i in np.flatnonzero(not_found) if where[i, 2] > -1.0]
    fields = [task.geodesics.field((float(where[i, 0]), float(where[i, 1]))) for i in objects]
    d_agent = [f.at_nearest((float(odom[0]), float(odom[1]))) for f in fields]
    sectors = np.array([-1 if (s := sector_of(float(b))) is None else s for b in bearing])
    for s in range(len(EXPLORE_SECTORS_DEG)):
        sel = np.flatnonzero(sectors == s)
        if sel.size == 0:
            continue
        has[s] = True
        p = xy[sel[np.argmax(far[sel])]]
        d_front = [f.at_nearest((float(p[0]), float(p[1]))) for f in fields]
        out[s] = exploration_label(d_agent, d_front)
    return out, has


def collect(settings: CollectSettings | PoseSettings, out: str | Path, workers: int = 1, progress: bool = True) -> dict:
    """Collect into ``out`` (see the module docstring); returns the manifest written to ``out/manifest.json``.

    :param settings: `CollectSettings` (``--mode episodes``) or `PoseSettings` (``--mode poses``).
    :param out: the shards' folder (a rerun resumes it).
    :param workers: processes (one episode, or one house, each).
    :param progress: a progress bar on stderr.
    """
    if isinstance(settings, PoseSettings):
        return collect_poses(settings, out, workers=workers, progress=progress)
    if settings.every < 1:
        raise ValueError(f"--every must be >= 1, got {settings.every}")
    if not 0.0 <= settings.random_share <= 1.0:
        raise ValueError(f"--random-share must be in [0, 1], got {settings.random_share}")
    ds = check_dataset(settings)
    n = len(ds.episodes) if settings.episodes is None else min(settings.episodes, len(ds.episodes))
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    check_folder_mode(out, "episodes")
    todo, done = [], 0
    for i in range(n):
        path = out / shard_name(ds.episodes[i].episode_id)
        if path.exists():
            if not same_settings(path, settings):
                raise ValueError(
                    f"{path} was collected with other settings: use another --out, or delete the folder's shards"
                )
            done += 1
            continue
        todo.append((settings, i, agent_of(settings, i, n), str(out)))
    frames, seconds = 0, 0.0
    bar = tqdm(total=n, initial=done, desc=f"collect {ds.name}", unit="ep", disable=not progress)
    if workers <= 1 or len(todo) <= 1:
        results = map(_episode_job, todo)
        for _, count, sec in results:
            frames, seconds = frames + count, seconds + sec
            bar.update(1)
            bar.set_postfix(frames=frames)
    else:
        os.environ.setdefault("MUJOCO_GL", "egl")  # the spawned workers' renderer, headless
        with process_pool(min(workers, len(todo))) as pool:
            futures = [pool.submit(_episode_job, job) for job in todo]
            for fut in as_completed(futures):
                _, count, sec = fut.result()
                frames, seconds = frames + count, seconds + sec
                bar.update(1)
                bar.set_postfix(frames=frames)
    bar.close()
    total = 0
    for i in range(n):
        path = out / shard_name(ds.episodes[i].episode_id)
        total += int(read_npz(path, "delete it and run `mjhot collect` again", ["step"])["step"].shape[0])
    manifest = {
        "schema_version": SCHEMA_VERSION,
        "mode": "episodes",
        "dataset": ds.name,
        "split": ds.split,
        "episodes": n,
        "frames": total,
        "settings": asdict(settings),
        "this_run": {"episodes": len(todo), "frames": frames, "episode_seconds": round(seconds, 1)},
    }
    (out / "manifest.json").write_text(json.dumps(manifest, indent=2) + "\n")
    return manifest


# Options of one mode only: their defaults, applied when the mode is the one given (None: not given).
EPISODE_OPTIONS = {"every": 3, "random_share": 0.25, "episodes": None}
POSE_OPTIONS = {"object_share": 0.5, "houses": None, "sensors": "paper", "chunk": 256}


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="mjhot collect", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    p.add_argument("--mode", choices=MODES, default="episodes", help="exploring agents, or sampled poses")
    p.add_argument("--dataset", default="train_mini", help="a train or val dataset (shipped name or .json.gz)")
    p.add_argument("--out", default="data/perception/train", help="folder of the shards (a rerun resumes)")
    p.add_argument("--frames", type=int, default=12000, help="frames over all episodes or houses (the budget)")
    p.add_argument("--resolution", type=int, default=128, help="stored frames are R x R (the networks' input)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--workers", type=int, default=max(1, os.cpu_count() or 1))
    g = p.add_argument_group("--mode episodes")
    g.add_argument("--every", type=int, default=None, help="keep every n-th step's frame (3)")
    g.add_argument(
        "--random-share", type=float, default=None, help="share of the episodes the random walk plays (0.25)"
    )
    g.add_argument("--episodes", type=int, default=None, help="only the first N episodes of the dataset")
    g = p.add_argument_group("--mode poses")
    g.add_argument(
        "--object-share", type=float, default=None, help="share of frames that show an object within 5 m (0.5)"
    )
    g.add_argument("--houses", type=int, default=None, help="only the first N houses of the dataset (--bench: 3)")
    g.add_argument("--sensors", choices=sorted(SENSOR_PRESETS), default=None, help="noise preset (paper: noiseless)")
    g.add_argument("--chunk", type=int, default=None, help="frames per shard at most (256)")
    g = p.add_argument_group("benchmark")
    g.add_argument("--bench", action="store_true", help="instead: frames per hour of both modes on a few houses")
    g.add_argument("--bench-frames", type=int, default=300, help="--bench: frames per house and mode")
    g.add_argument("--bench-out", default="docs/bench/collect.json", help="--bench: where the JSON goes too")
    return p


def _mode_options(args: argparse.Namespace, mine: dict, theirs: dict, mode: str) -> dict:
    given = [k for k in theirs if getattr(args, k) is not None and not (k == "houses" and args.bench)]
    if given:
        raise ValueError(f"--{given[0].replace('_', '-')} is not an option of --mode {mode}")
    return {k: default if getattr(args, k) is None else getattr(args, k) for k, default in mine.items()}


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    args = build_parser().parse_args(argv)
    if args.bench:
        result = {
            "benchmark": "collect",
            **machine_info(),
            **run_benchmark(args.dataset, args.houses or 3, args.bench_frames, args.seed),
            "command": shlex.join(["mjhot", "collect", *argv]),
        }
        print_json(result, args.bench_out)
        return 0
    if args.mode == "episodes":
        o = _mode_options(args, EPISODE_OPTIONS, POSE_OPTIONS, "episodes")
        settings: CollectSettings | PoseSettings = CollectSettings(
            args.dataset, args.frames, o["every"], args.resolution, o["random_share"], args.seed, o["episodes"]
        )
    else:
        o = _mode_options(args, POSE_OPTIONS, EPISODE_OPTIONS, "poses")
        settings = PoseSettings(args.dataset, args.frames, args.resolution, seed=args.seed, **o)
    t0 = time.perf_counter()
    manifest = collect(settings, args.out, workers=args.workers)
    manifest["command"] = shlex.join(["mjhot", "collect", *argv])
    manifest["seconds"] = round(time.perf_counter() - t0, 1)
    (Path(args.out) / "manifest.json").write_text(json.dumps(manifest, indent=2) + "\n")
    print(json.dumps(manifest, indent=2))
    return 0


def _bench_houses(ds: EpisodeDataset, n: int) -> list[tuple[str, int]]:
    """``n`` houses of the dataset, taking its size classes in turn (small, medium, large, small, ...)."""
    by_size: dict[str, list[tuple[str, int]]] = {}
    for key in ds.by_house():
        by_size.setdefault(key[0], []).append(key)
    picked: list[tuple[str, int]] = []
    while len(picked) < n and any(by_size.values()):
        for keys in by_size.values():
            if keys and len(picked) < n:
                picked.append(keys.pop(0))
    return picked


def _rate(frames: int, seconds: float) -> float:
    return round(frames / seconds * 3600.0, 0) if seconds > 0 else 0.0


def _row(frames: int, seconds: float, cpu_seconds: float) -> dict:
    return {
        "frames": frames,
        "seconds": round(seconds, 2),
        "cpu_seconds": round(cpu_seconds, 2),
        "frames_per_hour": _rate(frames, seconds),
        "frames_per_cpu_hour": _rate(frames, cpu_seconds),
    }


def run_benchmark(
    dataset: str = "train_mini", houses: int = 3, frames_per_house: int = 300, seed: int = 0, progress: bool = True
) -> dict:
    """Frames per hour of both collection modes on the same ``houses`` train houses, one worker (this
    process), the modes taking turns house by house (so a load that changes over the run weighs on both):
    each house's episodes played by today's collector (its agents, every 3rd step, its random share, 128 px),
    then as many frames pose-sampled in the same scenes. A mode's time includes its compiles (one per episode,
    one per house) and the shards it writes; frames per hour (wall and CPU time) are per house, then their
    median.

    :param dataset: a train (or val) dataset.
    :param houses: how many of its houses (the size classes in turn).
    :param frames_per_house: frames each mode collects in each house.
    :param seed: both modes' seed.
    :param progress: a progress bar on stderr.
    """
    ds = load_dataset(dataset)
    keys = _bench_houses(ds, houses)
    by_house = ds.by_house()
    n_houses = len(by_house)
    per_ep = math.ceil(frames_per_house / len(by_house[keys[0]]))
    episodes = CollectSettings(dataset, per_ep * len(ds.episodes), 3, 128, 0.25, seed)
    poses = PoseSettings(dataset, frames_per_house * n_houses, 128, seed=seed)
    check_dataset(episodes)
    index = {e.episode_id: i for i, e in enumerate(ds.episodes)}
    chunks = plan(poses, ds)
    rows = []
    with tempfile.TemporaryDirectory() as tmp, tqdm(total=2 * len(keys), unit="run", disable=not progress) as bar:
        for key in keys:
            e_frames, e_seconds = 0, 0.0
            cpu = time.process_time()
            for ep in by_house[key]:
                i = index[ep.episode_id]
                _, count, sec = _episode_job((episodes, i, agent_of(episodes, i, len(ds.episodes)), tmp))
                e_frames, e_seconds = e_frames + count, e_seconds + sec
            e_cpu = time.process_time() - cpu
            bar.update(1)
            cpu = time.process_time()
            p_frames, p_seeing, p_seconds = _house_job((poses, chunks[key], tmp))
            p_cpu = time.process_time() - cpu
            bar.update(1)
            rows.append(
                {
                    "house": f"{key[0]}/{key[1]}",
                    "episodes": _row(e_frames, e_seconds, e_cpu),
                    "poses": {
                        **_row(p_frames, p_seconds, p_cpu),
                        "share_seeing_an_object": round(p_seeing / p_frames, 3),
                    },
                }
            )

    def summary(mode: str) -> dict:
        f = sum(r[mode]["frames"] for r in rows)
        s = sum(r[mode]["seconds"] for r in rows)
        return {
            "frames_per_hour_median": float(np.median([r[mode]["frames_per_hour"] for r in rows])),
            "frames_per_cpu_hour_median": float(np.median([r[mode]["frames_per_cpu_hour"] for r in rows])),
            "frames": f,
            "seconds": round(s, 1),
            "frames_per_hour_overall": _rate(f, s),
        }

    e, p = summary("episodes"), summary("poses")
    return {
        "setup": {
            "dataset": dataset,
            "houses": [r["house"] for r in rows],
            "frames_per_house_per_mode": frames_per_house,
            "workers": 1,
            "episodes": {k: v for k, v in asdict(episodes).items() if k not in ("dataset", "frames", "episodes")},
            "poses": {k: v for k, v in asdict(poses).items() if k not in ("dataset", "frames", "houses")},
        },
        "houses": rows,
        "episodes": e,
        "poses": p,
        "ratio_of_medians": round(p["frames_per_hour_median"] / e["frames_per_hour_median"], 2),
        "ratio_overall": round(p["frames_per_hour_overall"] / e["frames_per_hour_overall"], 2),
        # CPU time (all the process's threads, the renderer's too) leaves out the waits for a shared machine's
        # cores, which wall time counts: the ratio that moves less from run to run.
        "ratio_of_cpu_medians": round(p["frames_per_cpu_hour_median"] / e["frames_per_cpu_hour_median"], 2),
        "target": {"ratio_min": 10.0, "met": p["frames_per_hour_median"] >= 10.0 * e["frames_per_hour_median"]},
    }
