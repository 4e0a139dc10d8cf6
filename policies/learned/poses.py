"""Pose-sampled perception frames (`mjhot collect --mode poses`): frames without episodes.

An exploring agent's frame costs a physics step, a render, a segmentation render, a map update and the agent
itself at each step, of which only every third is kept, and each episode compiles its house. Here a house
compiles once; for each of its episodes the task's own reset sets the scene up (props, distractors, lights),
then robot poses are put straight into physics (`DiffDriveRobot.place`, what the task's reset uses) and each
is rendered once and labelled by `policies.learned.collect.frame_row`, the episode mode's own labelling.

Poses (`PoseSampler`): reachable cells of the house's grid, jittered inside the cell as
`House.sample_reachable` does, not within the robot's radius of a prop or a distractor (the body would stand
in it), every heading. A share ``object_share`` of them is aimed: an object of the scene (a target, the
container or the goal, each as likely), a cell 0.7-4.8 m from it (drawn with weight 1 / d, so that distances,
and so closeness labels, come about evenly) from which the reach rule's line-of-sight test
(`mjhot.tasks.scene.sees_object`) sees it, and a heading within 85 % of the half field of view of it. The rest
are drawn anywhere, again while one shows an object within 5 m (in the field of view and in sight), so that
the share of frames that see one is about ``object_share`` in a small house as in a large one (drawn anywhere,
half the poses of a small house see one). The manifest reports the share the renders gave.

Everything is drawn from a `np.random.Generator` of (``--seed``, the house, the episode, the chunk), and the
reset's random state (the sensors' noise streams) from it too, so a chunk repeats itself alone, whatever ran
before it and however many workers share the houses.
"""

from __future__ import annotations

import json
import math
import os
import time
from concurrent.futures import as_completed
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np
from tqdm import tqdm

from mjhot.agents import env_info, episode_seed
from mjhot.bench.common import code_version
from mjhot.env import make_longhot_env
from mjhot.episodes.dataset import EpisodeDataset, load_dataset
from mjhot.geometry import bearing, wrap_angle
from mjhot.house.spec import SIZE_CLASSES
from mjhot.parallel import process_pool
from mjhot.robot.body import RADIUS
from mjhot.tasks.scene import object_shape, sees_object
from policies.htp.perception import CLOSENESS_RANGE_M
from policies.learned.collection import (
    POSE_PREFIX,
    PoseSettings,
    check_dataset,
    check_folder_mode,
    colour_module,
    frame_row,
    same_settings,
    scene_meta,
)
from policies.learned.frames import EXPLORE_SECTORS_DEG, SCHEMA_VERSION, true_view, write_shard

# Aimed poses: this far from the object's centre (m). Nearer, a target's top leaves the camera's lower edge
# (90 degrees, 0.9 m up); the far end stays inside the 5 m closeness range with the jitter.
AIM_NEAR_M, AIM_FAR_M = 0.7, CLOSENESS_RANGE_M - 0.2
AIM_FOV_FRACTION = 0.85  # of the half field of view: the heading's spread around the object (edges too)
AIM_TRIES = 12  # cells tried per object before another object is chosen
AWAY_TRIES = 30  # poses drawn for one that shows no object within 5 m before the last is taken
KEEP_OUT_M = 0.05  # between the robot's body and a prop's


def shard_name(episode_id: str, chunk: int) -> str:
    return f"{POSE_PREFIX}{episode_id}-{chunk:03d}.npz"


def pose_rng(seed: int, ep, chunk: int) -> np.random.Generator:
    """The generator of chunk ``chunk`` of episode ``ep``'s scene: from ``seed``, the house and the episode."""
    size = sorted(SIZE_CLASSES).index(ep.house_size)
    return np.random.default_rng([int(seed) & 0xFFFFFFFF, size, int(ep.house_seed), episode_seed(ep.episode_id), chunk])


@dataclass(frozen=True)
class Pose:
    x: float
    y: float
    yaw: float
    aimed: int  # the object index aimed at, -1 for a pose drawn anywhere


class PoseSampler:
    """Poses in the scene standing in ``physics`` now (module docstring).

    :param task: the `LongHOT` task whose scene is set up (its reset ran).
    :param physics: the task's physics.
    :param episode: the episode whose scene it is (its distractors keep the robot out).
    """

    def __init__(self, task, physics, episode) -> None:
        house = task.house
        self.k = int(task.k)
        self._physics = physics
        self._resolution = float(house.grid.resolution)
        cam = task.robot.camera_config
        self._eye = float(cam.mount_height)
        # The horizontal field of view, from the vertical one and the frame's aspect (90 degrees both ways here).
        hfov = math.degrees(2 * math.atan(math.tan(math.radians(cam.fovy) / 2) * cam.width / cam.height))
        self._half_fov = math.radians(hfov / 2)
        self._spread = self._half_fov * AIM_FOV_FRACTION
        where = task.prop_positions(physics)
        self.objects = where[:, :2].copy()
        self._shapes = [object_shape(i, self.k) for i in range(self.k + 2)]
        obstacles = [(*self.objects[i], self._shapes[i][0]) for i in range(self.k + 2)]
        obstacles += [(*d.xy, d.radius) for d in task.scene.distractors_of(episode)]
        cells = house.grid.cell_to_world(np.argwhere(house.reachable))
        free = np.ones(len(cells), dtype=bool)
        for ox, oy, r in obstacles:
            free &= np.hypot(cells[:, 0] - ox, cells[:, 1] - oy) > RADIUS + r + KEEP_OUT_M
        self.cells = cells[free]
        if not len(self.cells):
            raise ValueError(f"episode {episode.episode_id}'s scene leaves no reachable cell free of props")
        self._near: list[tuple[np.ndarray, np.ndarray]] = []  # per object: its cells in range, their weights
        for o in self.objects:
            d = np.hypot(self.cells[:, 0] - o[0], self.cells[:, 1] - o[1])
            idx = np.flatnonzero((d >= AIM_NEAR_M) & (d < AIM_FAR_M))
            w = 1.0 / d[idx]
            self._near.append((idx, w / w.sum() if idx.size else w))

    def _jitter(self, rng: np.random.Generator, xy: np.ndarray) -> np.ndarray:
        # As `House.sample_reachable`: inside the cell (a quarter of it each way), so the cell stays the pose's.
        return xy + rng.uniform(-0.5, 0.5, size=2) * self._resolution * 0.5

    def anywhere(self, rng: np.random.Generator) -> Pose:
        """A free reachable cell, any heading."""
        x, y = self._jitter(rng, self.cells[int(rng.integers(len(self.cells)))])
        return Pose(float(x), float(y), float(rng.uniform(-math.pi, math.pi)), -1)

    def shows(self, pose: Pose) -> bool:
        """Whether an object within 5 m is in the camera's horizontal field of view (its near rim counts) and
        in sight from ``pose``: what the segmentation render will most likely show."""
        for i, (ox, oy) in enumerate(self.objects):
            d = math.hypot(ox - pose.x, oy - pose.y)
            if d >= CLOSENESS_RANGE_M or d < 1e-6:
                continue
            off = abs(bearing((pose.x, pose.y, pose.yaw), (ox, oy)))
            if off > self._half_fov + math.asin(min(1.0, self._shapes[i][0] / d)):
                continue
            if sees_object(self._physics, self._eye, (pose.x, pose.y), (ox, oy), self._shapes[i]):
                return True
        return False

    def away(self, rng: np.random.Generator) -> Pose:
        """A pose drawn anywhere that shows no object within 5 m (`shows`), so the share of frames that see
        one is the share of aimed poses, whatever the house (in a small one, half the poses drawn anywhere
        show one); after `AWAY_TRIES` draws, the last."""
        for _ in range(AWAY_TRIES):
            pose = self.anywhere(rng)
            if not self.shows(pose):
                return pose
        return pose

    def aimed(self, rng: np.random.Generator) -> Pose | None:
        """A pose facing an object within 5 m in sight; None where no object has such a cell."""
        for obj in rng.permutation(self.k + 2):
            idx, w = self._near[int(obj)]
            if not idx.size:
                continue
            ox, oy = self.objects[obj]
            for cell in rng.choice(idx, size=min(AIM_TRIES, idx.size), replace=False, p=w):
                x, y = self._jitter(rng, self.cells[cell])
                if sees_object(self._physics, self._eye, (x, y), (ox, oy), self._shapes[obj]):
                    yaw = math.atan2(oy - y, ox - x) + rng.uniform(-self._spread, self._spread)
                    yaw = wrap_angle(yaw)
                    return Pose(float(x), float(y), float(yaw), int(obj))
        return None

    def sample(self, rng: np.random.Generator, object_share: float) -> Pose:
        """An aimed pose with probability ``object_share``, else one that shows no object within 5 m.

        :param rng: the chunk's generator.
        :param object_share: the share of aimed poses, in [0, 1].
        """
        if rng.random() < object_share:
            pose = self.aimed(rng)
            if pose is not None:
                return pose
        return self.away(rng)


@dataclass(frozen=True)
class Chunk:
    """Frames ``first`` .. ``first + count - 1`` of the scene of dataset episode ``index``, one shard."""

    index: int
    chunk: int
    first: int
    count: int


def plan(settings: PoseSettings, ds: EpisodeDataset) -> dict[tuple[str, int], list[Chunk]]:
    """The shards of a collection, by house: each house's frames (`PoseSettings.per_house`) spread evenly over
    its episodes' scenes, each scene's cut into chunks of at most ``settings.chunk`` frames.

    :param settings: the collection's settings.
    :param ds: the dataset they name.
    """
    index = {e.episode_id: i for i, e in enumerate(ds.episodes)}
    houses = list(ds.by_house().items())
    if settings.houses is not None:
        houses = houses[: settings.houses]
    per_house = settings.per_house(len(ds.by_house()))
    out: dict[tuple[str, int], list[Chunk]] = {}
    for key, eps in houses:
        chunks = []
        for j, ep in enumerate(eps):
            n = per_house // len(eps) + (j < per_house % len(eps))
            for c in range(math.ceil(n / settings.chunk)):
                first = c * settings.chunk
                chunks.append(Chunk(index[ep.episode_id], c, first, min(settings.chunk, n - first)))
        out[key] = chunks
    return out


def _house_job(job: tuple[PoseSettings, list[Chunk], str], tick=None) -> tuple[int, int, float]:
    """Render and write the ``chunks`` of one house (one compile), calling ``tick(frames)`` after each; returns
    (frames, frames that see an object within 5 m, seconds)."""
    settings, chunks, out = job
    t0 = time.perf_counter()
    code = code_version()  # cached per worker process
    ds = load_dataset(settings.dataset)
    eps = [ds.episodes[i] for i in sorted({c.index for c in chunks})]
    env = make_longhot_env(episodes=eps, sensors=settings.sensors)
    frames = seeing = 0
    try:
        task = env.task
        info = env_info(env)
        k = eps[0].k
        colour = colour_module(k, info.camera)
        no_explore = np.zeros(len(EXPLORE_SECTORS_DEG), dtype=np.float32)
        no_frontier = np.zeros(len(EXPLORE_SECTORS_DEG), dtype=bool)
        for ch in chunks:
            ep = ds.episodes[ch.index]
            rng = pose_rng(settings.seed, ep, ch.chunk)
            # The task's own reset sets the scene up; its random state (the sensors' noise streams) from the
            # chunk's generator, so a chunk's noisy depth does not depend on the chunks before it.
            env.random_state.seed(int(rng.integers(2**31)))
            task.set_next_episode(ep)
            env.reset()
            physics = env.physics
            sampler = PoseSampler(task, physics, ep)
            rows: dict[str, list] = {}
            aimed = []
            for i in range(ch.count):
                pose = sampler.sample(rng, settings.object_share)
                task.robot.place(physics, pose.x, pose.y, pose.yaw)
                rgb = task.robot.camera.render(physics).rgb  # the robot/rgb and robot/depth observables' reads
                depth = task.robot.depth(physics)
                view = true_view(task, physics, k)
                row = frame_row(
                    view, rgb, depth, view.pose, colour, settings.resolution, no_explore, no_frontier, ch.first + i
                )
                for key, v in row.items():
                    rows.setdefault(key, []).append(v)
                aimed.append(pose.aimed)
            arrays = {key: np.stack(v) for key, v in rows.items()}
            meta = {
                **scene_meta(ds, ep, info, settings, code),
                "mode": "poses",
                "explore_labels": False,
                "agent": "poses",
                "chunk": ch.chunk,
                "aimed": aimed,
            }
            write_shard(Path(out) / shard_name(ep.episode_id, ch.chunk), arrays, meta)
            frames += ch.count
            seeing += int((arrays["closeness"] > 0).any(axis=1).sum())
            if tick is not None:
                tick(ch.count)
        return frames, seeing, time.perf_counter() - t0
    finally:
        env.close()


def collect_poses(settings: PoseSettings, out: str | Path, workers: int = 1, progress: bool = True) -> dict:
    """`mjhot collect --mode poses` into ``out``; returns the manifest written to ``out/manifest.json``.

    :param settings: the collection's settings.
    :param out: the shards' folder (a rerun skips the shards there with the same settings).
    :param workers: processes, one house each.
    :param progress: a progress bar (frames) on stderr.
    """
    if not 0.0 <= settings.object_share <= 1.0:
        raise ValueError(f"--object-share must be in [0, 1], got {settings.object_share}")
    if settings.chunk < 1:
        raise ValueError(f"--chunk must be >= 1, got {settings.chunk}")
    if settings.houses is not None and settings.houses < 1:
        raise ValueError(f"--houses must be >= 1, got {settings.houses}")
    ds = check_dataset(settings)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    check_folder_mode(out, "poses")
    houses = plan(settings, ds)
    todo: list[tuple[PoseSettings, list[Chunk], str]] = []
    done = 0
    for chunks in houses.values():
        left = []
        for ch in chunks:
            path = out / shard_name(ds.episodes[ch.index].episode_id, ch.chunk)
            if path.exists():
                if not same_settings(path, settings):
                    raise ValueError(
                        f"{path} was collected with other settings: use another --out, or delete the folder's shards"
                    )
                done += ch.count
            else:
                left.append(ch)
        if left:
            todo.append((settings, left, str(out)))
    total = sum(ch.count for chunks in houses.values() for ch in chunks)
    frames = seeing = 0
    seconds = 0.0
    bar = tqdm(total=total, initial=done, desc=f"collect poses {ds.name}", unit="frame", disable=not progress)
    try:
        if workers <= 1 or len(todo) <= 1:
            for job in todo:
                count, sees, sec = _house_job(job, bar.update)  # the bar moves chunk by chunk
                frames, seeing, seconds = frames + count, seeing + sees, seconds + sec
        else:
            os.environ.setdefault("MUJOCO_GL", "egl")  # the spawned workers' renderer, headless
            with process_pool(min(workers, len(todo))) as pool:
                for fut in as_completed([pool.submit(_house_job, job) for job in todo]):
                    count, sees, sec = fut.result()
                    frames, seeing, seconds = frames + count, seeing + sees, seconds + sec
                    bar.update(count)
    finally:
        bar.close()
    manifest = {
        "schema_version": SCHEMA_VERSION,
        "mode": "poses",
        "dataset": ds.name,
        "split": ds.split,
        "houses": len(houses),
        "frames": total,
        "settings": asdict(settings),
        "this_run": {
            "houses": len(todo),
            "frames": frames,
            "share_seeing_an_object": round(seeing / frames, 3) if frames else None,
            "house_seconds": round(seconds, 1),
        },
    }
    (out / "manifest.json").write_text(json.dumps(manifest, indent=2) + "\n")
    return manifest
