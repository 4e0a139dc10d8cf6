"""`mjhot evaluate`: run an agent over a dataset's episodes in parallel processes, write each episode's
result as it finishes (JSONL), resume a killed run without repeating or losing an episode, and report
the paper-style table (Markdown, CSV, JSON), optionally with episode videos.

Each episode runs the agent contract of `mjhot.agents`: seed, configure with the environment's `EnvInfo`,
reset, then one call per step. Each JSONL row holds the episode's metrics and, per target, whether it was
picked and delivered and its geodesic distance to the goal at the start and the end, so every metric can
be recomputed from the file alone (`mjhot recompute`, `mjhot.recompute`). The summary records the git commit of
the code that made it (`mjhot.bench.common.machine_info`), whether the run was resumed, and the robot's
noise preset (``sensors``: its name and every parameter, `mjhot.robot.noise`), which each row names too.
"""

from __future__ import annotations

import csv
import json
import os
import time
from concurrent.futures import FIRST_COMPLETED, wait
from dataclasses import asdict
from pathlib import Path

import numpy as np
from tqdm import tqdm

from mjhot.agents import Agent, make_agent
from mjhot.bench.common import code_version, machine_info, utc_now
from mjhot.episodes.dataset import load_dataset, resolve_dataset_path
from mjhot.fingerprint import fingerprint as behaviour
from mjhot.metrics import TABLE_COLUMNS, aggregate, format_cell
from mjhot.palette import CONTAINER_RGB, GOAL_RGB, TARGET_PALETTE
from mjhot.parallel import process_pool
from mjhot.render.topdown import Marker, TopDownMap
from mjhot.render.video import VideoWriter, colourise_depth, label, side_by_side
from mjhot.robot import CameraConfig
from mjhot.robot.noise import SensorNoise, sensor_noise
from mjhot.rollout import EpisodeWorker, Observer, Setting, play
from mjhot.tasks.longhot import LongHOTConfig
from mjhot.tasks.rules import Where

RESULTS = "results.jsonl"


def _read_results(path: Path) -> list[dict]:
    """Results written so far; a torn last line (a kill mid-write) is cut off so the file stays valid."""
    if not path.exists():
        return []
    rows, good_bytes = [], 0
    with open(path, "rb") as f:
        for line in f:
            try:
                rows.append(json.loads(line))
            except (json.JSONDecodeError, UnicodeDecodeError):
                break
            good_bytes += len(line)
    if good_bytes != path.stat().st_size:
        with open(path, "r+b") as f:
            f.truncate(good_bytes)
    return rows


# ------------------------------------------------------------------------------------------------------
# Worker side: one `EpisodeWorker` per process (one environment per house, kept while consecutive episodes
# share the house).

_WORKER: dict = {}


def _init_worker(
    dataset_path: str,
    agent_spec: str,
    agent_kwargs: dict,
    config: dict,
    camera: dict | None,
    sensors: dict | None = None,
) -> None:
    os.environ.setdefault("MUJOCO_GL", "egl")
    if _WORKER.get("worker") is not None:
        _WORKER["worker"].close()
    setting = Setting(agent_spec, dict(agent_kwargs), dict(config), dict(camera or {}), sensor_noise(sensors).as_dict())
    _WORKER.clear()
    _WORKER.update(worker=EpisodeWorker(load_dataset(dataset_path), setting), sensors=sensor_noise(sensors))


def run_episode(index: int, video_path: str | None = None) -> dict:
    """Run dataset episode ``index`` to its end; returns its metrics and bookkeeping."""
    worker: EpisodeWorker = _WORKER["worker"]
    episode = worker.dataset.episodes[index]
    env = worker.env_for(episode)
    recorder = VideoRecorder(video_path, env, worker.agent) if video_path else None
    t0 = time.perf_counter()
    try:
        play(env, worker.agent, episode, observer=recorder)
    finally:
        if recorder:
            recorder.close()
    wall = time.perf_counter() - t0
    m = env.task.episode_metrics()
    return {
        **m.as_dict(),
        "index": index,
        "house": f"{episode.house_size}/{episode.house_seed}",
        "level": episode.level,
        "k": episode.k,
        "agent": worker.setting.agent,
        "sensors": _WORKER["sensors"].name,
        "wall_s": round(wall, 3),
        "steps_per_s": round(m.steps / wall, 1) if wall > 0 else None,
        "finished_at": utc_now(),
        "video": video_path,
    }


class VideoRecorder(Observer):
    """rgb | depth | top-down map with objects (their colours), container, goal and the path so far, and
    the agent's own panel where its ``render(size_px)`` gives one (HTP: its map, graph, frontiers, closeness
    and subgoal, the paper's Fig. 4). An `Observer` of `mjhot.rollout.play`, one frame per decision; also
    what ``mjhot failures`` records its reruns with.

    :param path: the MP4 to write.
    :param env: the Long-HOT environment the episode plays in.
    :param agent: the agent playing it (its ``render`` gives the last panel).
    """

    def __init__(self, path: str, env, agent: Agent) -> None:
        self.env = env
        self.agent = agent
        self.writer = VideoWriter(path, fps=10)
        self.map = TopDownMap(env.task.house)
        to255 = lambda rgb: tuple(int(255 * c) for c in rgb)  # noqa: E731
        self.colours = [to255(c) for _, c in TARGET_PALETTE] + [to255(CONTAINER_RGB)]
        self.goal_colour = to255(GOAL_RGB)

    def before_step(self, ts, action: int) -> None:
        self.frame(ts)  # after the agent's call, so its panel shows the decision on this observation

    def end(self, ts) -> None:
        self.frame(ts)

    def frame(self, ts) -> None:
        task = self.env.task
        pose = task.robot.true_pose(self.env.physics)
        markers = [Marker(task.state.goal, self.goal_colour, 0.3, "goal", ring=True)]
        for it in task.state.items:
            if it.where is Where.FLOOR:
                colour = self.colours[-1] if it.is_container else self.colours[it.index]
                markers.append(Marker(it.xy, colour, 0.25 if it.is_container else 0.18, ring=True))
        held = [it for it in task.state.items if it.where is Where.HELD]
        for j, it in enumerate(held):  # carried things ride next to the robot on the map
            colour = self.colours[-1] if it.is_container else self.colours[it.index]
            markers.append(Marker((pose[0] - 0.35, pose[1] + 0.3 * (j - (len(held) - 1) / 2)), colour, 0.12))
        info = task.last_info
        text = f"step {task.steps}  delivered {task.state.delivered_count()}/{task.k}  {info.get('action', '')}"
        obs = ts.observation
        height = max(256, obs["robot/rgb"].shape[0])
        panels = [
            label(obs["robot/rgb"], "rgb"),
            label(colourise_depth(obs["robot/depth"]), "depth"),
            label(self.map.draw(pose=pose, path=task.trajectory, markers=markers), text),
        ]
        panel = self.agent.render(height)
        if panel is not None:
            panels.append(panel)
        frame = side_by_side(panels, height=height)
        self.writer.write(frame)

    def close(self) -> None:
        self.writer.close()


# ------------------------------------------------------------------------------------------------------
# Driver


def evaluate(
    agent: str,
    dataset: str | Path = "standard",
    out: str | Path = "runs/eval",
    episodes: int | None = None,
    workers: int = 1,
    video: int = 0,
    agent_kwargs: dict | None = None,
    config: LongHOTConfig | None = None,
    camera: dict | None = None,
    progress: bool = True,
    command: str = "",
    sensors: str | SensorNoise | dict = "paper",
    stride: int = 1,
    fingerprint: bool = False,
) -> dict:
    """Evaluate ``agent`` (a registered name or module:Class) and write results under ``out``. ``camera``:
    `CameraConfig` fields for the robot's camera (the agent is configured with it, as with everything the
    environment fixes). ``sensors``: the robot's noise preset (``"paper"``, noiseless as in the paper, or
    ``"noisy"``; `mjhot.robot.noise`) or a `SensorNoise`; its name and parameters go into the manifest and
    the summary, and a resumed run must have the same. ``stride``: every ``stride``-th of the first
    ``episodes`` episodes (datasets are grouped by house, so this samples every house evenly)."""
    agent_kwargs = dict(agent_kwargs or {})
    noise = sensor_noise(sensors)
    probe = make_agent(agent, agent_kwargs)  # fail here, naming the problem, rather than in every worker
    config = config or LongHOTConfig()
    if camera:
        try:
            CameraConfig(**camera)
        except TypeError as e:
            raise ValueError(f"camera: {e} (fields: width, height, fovy, mount_height)") from None
    if probe.requires_privileged and not config.privileged:
        config = LongHOTConfig(**{**asdict(config), "privileged": True})
    dataset_path = resolve_dataset_path(dataset)
    ds = load_dataset(dataset_path)
    n = len(ds) if episodes is None else min(int(episodes), len(ds))
    if n <= 0:
        raise ValueError(f"--episodes must be positive, got {episodes}")
    if not (isinstance(stride, int) and stride >= 1):
        raise ValueError(f"--stride must be a positive integer, got {stride!r}")
    chosen = list(range(0, n, stride))
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    manifest = {
        "agent": agent,
        "agent_kwargs": agent_kwargs,
        "dataset": str(dataset_path),
        "dataset_name": ds.name,
        "episodes": n,
        "stride": stride,
        "config": asdict(config),
        "camera": dict(camera or {}),
        "sensors": noise.as_dict(),
    }
    settings = ("agent", "agent_kwargs", "dataset", "config", "camera", "sensors", "stride")
    manifest_path = out / "run.json"
    code = code_version()
    if manifest_path.exists():
        old = json.loads(manifest_path.read_text())
        before = {
            "camera": {},
            "sensors": sensor_noise("paper").as_dict(),
            "stride": 1,
        }  # what a manifest without the key meant
        if {k: old.get(k, before.get(k)) for k in settings} != {k: manifest[k] for k in settings}:
            raise ValueError(
                f"{out} holds a run with other settings ({manifest_path}); use another --out to start anew"
            )
        if old.get("code_id") != code["code_id"]:  # a resumed run must not mix episodes of two versions of the code
            raise ValueError(
                f"{out} holds a run made by other code (commit {old.get('commit')}, code {old.get('code_id')}; now "
                f"{code['commit']}, code {code['code_id']}); use another --out, or delete the folder to start anew"
            )
    manifest.update(commit=code["commit"], code_id=code["code_id"])
    manifest_path.write_text(json.dumps(manifest, indent=2, default=str))
    results_path = out / RESULTS
    done = {r["episode_id"]: r for r in _read_results(results_path)}
    todo = [i for i in chosen if ds.episodes[i].episode_id not in done]
    resumed = len(todo) < len(chosen)
    videos = out / "videos"
    video_for = {i: str(videos / f"{ds.episodes[i].episode_id}.mp4") for i in chosen[:video]}
    cfg_dict = asdict(config)
    bar = tqdm(
        total=len(chosen),
        initial=len(chosen) - len(todo),
        desc=f"evaluate {agent} on {ds.name}",
        disable=not progress,
        unit="ep",
    )
    with open(results_path, "a") as sink:

        def record(row: dict) -> None:
            sink.write(json.dumps(row, default=float) + "\n")
            sink.flush()
            os.fsync(sink.fileno())
            done[row["episode_id"]] = row
            bar.update(1)
            bar.set_postfix(success=f"{100 * np.mean([r['success'] for r in done.values()]):.0f}%")

        if workers <= 1:
            _init_worker(str(dataset_path), agent, agent_kwargs, cfg_dict, camera, manifest["sensors"])
            for i in todo:
                record(run_episode(i, video_for.get(i)))
        elif todo:
            with process_pool(
                workers,
                initializer=_init_worker,
                initargs=(str(dataset_path), agent, agent_kwargs, cfg_dict, camera, manifest["sensors"]),
            ) as pool:
                # Episodes go out in dataset order (grouped by house) so each worker keeps its house warm.
                pending = {pool.submit(run_episode, i, video_for.get(i)) for i in todo[: workers * 2]}
                queue = todo[workers * 2 :]
                while pending:
                    finished, pending = wait(pending, return_when=FIRST_COMPLETED)
                    for fut in finished:
                        record(fut.result())
                        if queue:
                            nxt = queue.pop(0)
                            pending.add(pool.submit(run_episode, nxt, video_for.get(nxt)))
    bar.close()
    rows = [done[ds.episodes[i].episode_id] for i in chosen]
    times = sorted(r["finished_at"] for r in rows if r.get("finished_at"))
    setting = Setting(agent, agent_kwargs, asdict(config), dict(camera or {}), noise.as_dict())
    meta = {
        **machine_info(),
        "command": command,
        "agent": agent,
        "agent_kwargs": agent_kwargs,
        "dataset": ds.name,
        "config": asdict(config),
        "camera": dict(camera or {}),
        "sensors": noise.as_dict(),
        "workers": workers,
        "resumed": resumed,  # some episodes come from an earlier invocation into the same --out
        "episode_ids": [ds.episodes[i].episode_id for i in chosen],
        # Each episode's outcome and house, so a table's intervals (mjhot.stats) come from the summary alone.
        "per_episode": {
            "house": [r["house"] for r in rows],
            "success": [bool(r["success"]) for r in rows],
            "progress": [round(float(r["progress"]), 4) for r in rows],
            "spl": [round(float(r["spl"]), 4) for r in rows],
            "steps": [int(r["steps"]) for r in rows],
        },
        "first_episode_at": times[0] if times else None,
        "last_episode_at": times[-1] if times else None,
    }
    if fingerprint:
        meta["setting"] = asdict(setting)
        meta["fingerprint"] = behaviour(setting)
    notes = [f"{len(chosen)} episodes" + (f", one in {stride}" if stride > 1 else ""), f"{config.visuals} visuals"]
    if not config.distractors:
        notes.append("no distractors")
    if noise.name != "paper":
        notes.append(f"sensors {noise.name}")
    title = f"{agent} on {ds.name} ({', '.join(notes)})"
    return write_report(rows, out, title=title, meta=meta)


def write_report(rows: list[dict], out: Path, title: str, meta: dict | None = None) -> dict:
    table = aggregate(rows)
    summary = {"title": title, **table, **(meta or {})}
    (out / "summary.json").write_text(json.dumps(summary, indent=2))
    with open(out / "summary.csv", "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(TABLE_COLUMNS)
        w.writerow([format_cell(c, table[c]) for c in TABLE_COLUMNS])
    (out / "summary.md").write_text(markdown_table(title, table) + "\n")
    return summary


def markdown_table(title: str, table: dict) -> str:
    head = "| " + " | ".join(TABLE_COLUMNS) + " |"
    sep = "|" + "---|" * len(TABLE_COLUMNS)
    vals = "| " + " | ".join(format_cell(c, table[c]) for c in TABLE_COLUMNS)
    return f"**{title}**\n\n{head}\n{sep}\n{vals} |"
