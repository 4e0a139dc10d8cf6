"""`mjhot collect`: frames with perception labels from exploring agents, for HTP's learned modules.

Exploring agents (HTP-NearestFrontier, and the depth-aware random walk for a share of the episodes) play the
episodes of a dataset of train (or val) houses under the benchmark's look (realistic visuals, the episodes'
distractors, noiseless sensors); every ``every``-th step's frame is kept with the labels of
`policies.learned.frames`:

* closeness, per target colour, the container and the goal: max(1 - d / 5, 0), d the true distance, where a
  segmentation render shows at least `MIN_VISIBLE_PX` pixels of the object (so 0 when it is out of the field
  of view, occluded or held), 0 beyond 5 m;
* exploration, per sector of the heading: for the farthest frontier cell of the robot's own map (built from
  its depth frames and odometry, as HTP builds it) in the sector, max(max_o (d_a,o - d_f,o) / 5, 0) over the
  objects not found yet (none of their labels above 0 so far this episode), with geodesic distances on the
  house's true map; 0 where the sector has no frontier;
* a mask of object pixels.

One shard per episode (`policies.learned.frames`), written when the episode is done; a rerun into the same
folder skips the episodes whose shards are there with the same settings, so nothing is lost on a crash. Each
episode's agent and walk are seeded from the episode id and ``--seed``: the same command gives the same
frames whatever the number of workers.

    mjhot collect --dataset train_mini --out data/perception/train             # 12,000 frames, every 3rd step
    mjhot collect --dataset val_mini --out data/perception/val --frames 3000 --every 6
"""

from __future__ import annotations

import argparse
import json
import math
import os
import shlex
import sys
import time
from concurrent.futures import as_completed
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np
from tqdm import tqdm

from mjhot.agents import env_info, episode_seed, make_agent
from mjhot.bench.common import code_version
from mjhot.env import make_longhot_env
from mjhot.episodes.dataset import load_dataset
from mjhot.parallel import process_pool
from mjhot.walk import RandomWalk
from planners.egomap import EgoMap
from planners.frontiers import find_frontiers
from policies.htp.config import HTPConfig
from policies.htp.perception import ColourSegmenter, closeness_of
from policies.learned.frames import (
    EXPLORE_SECTORS_DEG,
    SCHEMA_VERSION,
    downsample_mask,
    exploration_label,
    frame_input,
    read_meta,
    sector_of,
    true_view,
    write_shard,
)
from policies.learned.safe import UnsafeFileError, read_npz
from policies.learned.training.base import check_houses

AGENTS = ("htp", "random")
FRONTIER_MIN_CELLS = 5  # HTPConfig.frontier_min_size: the frontiers HTP itself would consider


@dataclass(frozen=True)
class CollectSettings:
    dataset: str
    frames: int  # the budget over all episodes
    every: int  # keep every n-th step's frame
    resolution: int  # of the stored frames (the networks' input)
    random_share: float  # share of the episodes the random walk plays
    seed: int
    episodes: int | None = None  # only the dataset's first N episodes

    def per_episode(self, dataset_episodes: int) -> int:
        """Frames each episode may keep: the budget spread evenly over the episodes collected."""
        n = dataset_episodes if self.episodes is None else min(self.episodes, dataset_episodes)
        return max(1, math.ceil(self.frames / n))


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
        colour = ColourSegmenter(
            k, info.camera, cfg.hue_tol, cfg.sat_tol, cfg.value_frac, cfg.min_pixels, cfg.max_depth
        )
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
            mask, visible, pose, where, dist, closeness = (
                view.mask,
                view.visible_px,
                view.pose,
                view.where,
                view.distance,
                view.closeness,
            )
            ego.integrate(depth, odom, ignore=mask >= 0)  # props are not obstacles (HTP leaves them out too)
            if t % settings.every == 0 and len(rows.get("step", [])) < budget:
                explore, has_frontier = _exploration_labels(task, ego, odom, where, ~found)
                dets = colour.detect(rgb, depth, odom)
                colour_c = np.zeros(k + 2, dtype=np.float32)
                for obj, det in dets.items():
                    colour_c[obj] = closeness_of(det.distance)
                small_rgb, small_depth = frame_input(rgb, depth, settings.resolution)
                row = {
                    "rgb": small_rgb,
                    "depth": small_depth,
                    "mask": downsample_mask(mask, settings.resolution),
                    "closeness": closeness.astype(np.float32),
                    "distance": dist.astype(np.float32),
                    "visible_px": visible.astype(np.int32),
                    "explore": explore,
                    "explore_frontier": has_frontier,
                    "colour_closeness": colour_c,
                    "pose": pose,
                    "step": np.int32(t),
                }
                for key, v in row.items():
                    rows.setdefault(key, []).append(v)
            found |= closeness > 0
            if ts.last() or t == steps:
                break
            ts = env.step(int(agent(ts)))
        arrays = {key: np.stack(v) for key, v in rows.items()}
        meta = {
            "schema_version": SCHEMA_VERSION,
            "episode_id": ep.episode_id,
            "house": {"size": ep.house_size, "seed": ep.house_seed},
            "split": ds.split,
            "dataset": ds.name,
            "generator_version": ds.generator_version,
            "agent": agent_name,
            "agent_seed": seed,
            "settings": asdict(settings),
            "camera": asdict(info.camera),
            "visuals": info.visuals,
            "k": k,
            "objects": [*(f"target_{i}" for i in range(k)), "container", "goal"],
            "colour_module": {"hue_tol": cfg.hue_tol, "sat_tol": cfg.sat_tol, "value_frac": cfg.value_frac},
            "code": code,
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


def collect(settings: CollectSettings, out: str | Path, workers: int = 1, progress: bool = True) -> dict:
    """Collect into ``out`` (see the module docstring); returns the manifest written to ``out/manifest.json``."""
    if settings.frames < 1:
        raise ValueError(f"--frames must be >= 1, got {settings.frames}")
    if settings.every < 1:
        raise ValueError(f"--every must be >= 1, got {settings.every}")
    if not 8 <= settings.resolution <= 256:
        raise ValueError(f"--resolution must be 8..256 pixels, got {settings.resolution}")
    if not 0.0 <= settings.random_share <= 1.0:
        raise ValueError(f"--random-share must be in [0, 1], got {settings.random_share}")
    ds = load_dataset(settings.dataset)
    if ds.split == "test":
        raise ValueError(
            f"dataset {ds.name!r} is of the test split: learned modules train and are checked on train and val "
            "houses only (e.g. --dataset train_mini, val_mini)"
        )
    check_houses(ds, None, "mjhot collect")  # the frames' split is the dataset's: its houses must be of it
    n = len(ds.episodes) if settings.episodes is None else min(settings.episodes, len(ds.episodes))
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    todo, done = [], 0
    for i in range(n):
        path = out / shard_name(ds.episodes[i].episode_id)
        if path.exists():
            try:
                same = read_meta(path).get("settings") == asdict(settings)
            except UnsafeFileError:
                raise
            except (OSError, ValueError, KeyError):
                same = False
            if not same:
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
        "dataset": ds.name,
        "split": ds.split,
        "episodes": n,
        "frames": total,
        "settings": asdict(settings),
        "this_run": {"episodes": len(todo), "frames": frames, "episode_seconds": round(seconds, 1)},
    }
    (out / "manifest.json").write_text(json.dumps(manifest, indent=2) + "\n")
    return manifest


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="mjhot collect", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    p.add_argument("--dataset", default="train_mini", help="a train or val dataset (shipped name or .json.gz)")
    p.add_argument("--out", default="data/perception/train", help="folder of the shards (a rerun resumes)")
    p.add_argument("--frames", type=int, default=12000, help="frames over all episodes (the budget)")
    p.add_argument("--every", type=int, default=3, help="keep every n-th step's frame")
    p.add_argument("--resolution", type=int, default=128, help="stored frames are R x R (the networks' input)")
    p.add_argument("--random-share", type=float, default=0.25, help="share of the episodes the random walk plays")
    p.add_argument("--episodes", type=int, default=None, help="only the first N episodes of the dataset")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--workers", type=int, default=max(1, os.cpu_count() or 1))
    return p


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    args = build_parser().parse_args(argv)
    settings = CollectSettings(
        args.dataset, args.frames, args.every, args.resolution, args.random_share, args.seed, args.episodes
    )
    t0 = time.perf_counter()
    manifest = collect(settings, args.out, workers=args.workers)
    manifest["command"] = shlex.join(["mjhot", "collect", *argv])
    manifest["seconds"] = round(time.perf_counter() - t0, 1)
    (Path(args.out) / "manifest.json").write_text(json.dumps(manifest, indent=2) + "\n")
    print(json.dumps(manifest, indent=2))
    return 0
