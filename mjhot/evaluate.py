"""`mjhot evaluate`: run an agent over a dataset's episodes in parallel processes, write each episode's
result as it finishes (JSONL), resume a killed run without repeating or losing an episode, and report
the paper-style table (Markdown, CSV, JSON), optionally with episode videos.

A run folder is one evaluation's: ``run.json`` (the manifest) holds everything that decides the results --
the agent, its keyword arguments (a configuration file's content, not its path), the SHA-256 of every file
the agent read when it was built (its checkpoints: `mjhot.agents.make_agent_reading`), the dataset and its
digest, the task config, camera, sensors and stride, the code (``code_id``) and, where one was made, the
agent's behaviour fingerprint (`mjhot.fingerprint`) -- and a rerun into the folder resumes only when all of
them are the same, else it is refused with the differences named. One evaluation writes into a folder at a
time (a lock, ``run.lock``, that a killed process gives up with it). A line of ``results.jsonl`` that is not
a whole result row (a kill mid-write, an edit) is moved to ``results.rejected.jsonl``, never dropped, and
every valid row around it is kept.

Each episode runs the agent contract of `mjhot.agents`: seed, configure with the environment's `EnvInfo`,
reset, then one call per step. Each JSONL row holds the episode's metrics and, per target, whether it was
picked and delivered and its geodesic distance to the goal at the start and the end, so every metric can
be recomputed from the file alone (`mjhot recompute`, `mjhot.recompute`). The summary records the git commit of
the code that made it (`mjhot.bench.common.machine_info`), whether the run was resumed, and the robot's
noise preset (``sensors``: its name and every parameter, `mjhot.robot.noise`), which each row names too.
"""

from __future__ import annotations

import csv
import fcntl
import json
import os
import socket
import sys
import time
from collections.abc import Iterator
from concurrent.futures import FIRST_COMPLETED, wait
from contextlib import contextmanager
from dataclasses import asdict
from pathlib import Path

import numpy as np
from tqdm import tqdm

from mjhot.agents import Agent, file_digest, make_agent_reading
from mjhot.bench.common import code_version, machine_info, utc_now
from mjhot.episodes.dataset import load_dataset, resolve_dataset_path
from mjhot.fingerprint import fingerprint as behaviour
from mjhot.fingerprint import first_difference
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
SET_ASIDE = "results.rejected.jsonl"  # lines of results.jsonl that were no result row, kept for a look
LOCK = "run.lock"


class RunInUseError(RuntimeError):
    """Another evaluation is writing into the same folder."""


@contextmanager
def run_lock(out: Path) -> Iterator[None]:
    """Hold ``out``'s lock (an exclusive `fcntl.flock` on ``out/run.lock``, released when the holder exits,
    however it exits), or raise `RunInUseError` naming its holder."""
    f = open(out / LOCK, "a+")
    try:
        fcntl.flock(f, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        f.seek(0)
        holder = f.read().strip() or "another process"
        f.close()
        raise RunInUseError(
            f"{out} is in use by another evaluation ({holder}): wait for it to end, or use another --out"
        ) from None
    try:
        f.seek(0)
        f.truncate()
        f.write(f"pid {os.getpid()} on {socket.gethostname()}, since {utc_now()}\n")
        f.flush()
        yield
    finally:
        f.close()


# What the summary reads of a row: a row without one of these is no whole result row.
ROW_KEYS = (
    *("episode_id", "house", "success", "progress", "spl", "ppl", "energy", "picked", "steps", "path_length"),
    "reference_path_length",
)


def _row(text: bytes) -> dict | None:
    try:
        row = json.loads(text)
    except (json.JSONDecodeError, UnicodeDecodeError):
        return None
    whole = isinstance(row, dict) and all(k in row for k in ROW_KEYS) and isinstance(row["episode_id"], str)
    return row if whole else None


def _split_line(line: bytes) -> tuple[bytes, dict | None]:
    """A line's junk and its row: the whole line when it is a row, else the longest tail that is one (a torn
    row glued to the row after it) with the junk before it, else all junk."""
    row = _row(line)
    if row is not None:
        return b"", row
    start = line.find(b'{"', 1)
    while start > 0:
        row = _row(line[start:])
        if row is not None:
            return line[:start], row
        start = line.find(b'{"', start + 1)
    return line, None


def _read_results(path: Path) -> tuple[list[dict], list[str]]:
    """The result rows written so far, and a note for each line set aside. A line that is not a whole row (a
    kill mid-write tears the last one; an edit or a disk fault any other) and a second row of an episode are
    moved to `SET_ASIDE` (appended: nothing is lost), and the file is rewritten with every valid row, in
    order, each on a line of its own."""
    if not path.exists():
        return [], []
    raw = path.read_bytes()
    rows, kept, aside, notes, seen = [], [], [], [], set()
    for n, line in enumerate(raw.splitlines(), 1):
        if not line.strip():
            continue
        junk, row = _split_line(line)
        if junk.strip():
            aside.append(junk)
            notes.append(f"line {n} is not a whole result row (torn by a kill, or edited)")
        if row is None:
            continue
        if row["episode_id"] in seen:
            aside.append(line[len(junk) :])
            notes.append(f"line {n} is a second row of episode {row['episode_id']} (the first is kept)")
            continue
        seen.add(row["episode_id"])
        rows.append(row)
        kept.append(line[len(junk) :] + b"\n")
    good = b"".join(kept)
    if good != raw:
        if aside:
            with open(path.with_name(SET_ASIDE), "ab") as f:
                f.write(b"".join(a + b"\n" for a in aside))
                f.flush()
                os.fsync(f.fileno())
        tmp = path.with_name(path.name + ".tmp")
        with open(tmp, "wb") as f:
            f.write(good)
            f.flush()
            os.fsync(f.fileno())
        tmp.replace(path)
    aside_path = path.with_name(SET_ASIDE)
    return rows, [f"{path}: {note}: moved to {aside_path}" for note in notes]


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
    ``episodes`` episodes (datasets are grouped by house, so this samples every house evenly). ``video``:
    videos of the first ``video`` of them. ``fingerprint``: the agent's behaviour fingerprint, made before
    the episodes, goes into the manifest (a resume whose agent acts otherwise is refused) and the summary."""
    agent_kwargs = dict(agent_kwargs or {})
    noise = sensor_noise(sensors)
    # Fail here, naming the problem, rather than in every worker; and learn which files the agent reads.
    probe, agent_files = make_agent_reading(agent, agent_kwargs)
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
    if isinstance(video, bool) or not isinstance(video, int) or video < 0:
        raise ValueError(f"--video takes the number of episodes to film, 0 or more; got {video!r}")
    chosen = list(range(0, n, stride))
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    setting = Setting(agent, agent_kwargs, asdict(config), dict(camera or {}), noise.as_dict())
    manifest = {
        "agent": agent,
        "agent_kwargs": agent_kwargs,
        "agent_files": agent_files,  # {path: sha256} of every file the agent read when it was built
        "dataset": str(dataset_path),
        "dataset_sha256": file_digest(dataset_path),
        "dataset_name": ds.name,
        "episodes": n,
        "stride": stride,
        "config": asdict(config),
        "camera": dict(camera or {}),
        "sensors": noise.as_dict(),
    }
    with run_lock(out):
        manifest_path = out / "run.json"
        old = _read_manifest(manifest_path)
        code = code_version()
        if old is not None:
            _check_resume(out, old, manifest, code)
        made = behaviour(setting) if fingerprint else None
        if old is not None and made is not None and old.get("fingerprint"):
            _check_behaviour(out, old["fingerprint"], made)
        manifest.update(commit=code["commit"], code_id=code["code_id"])
        if made is not None or (old or {}).get("fingerprint"):
            manifest["fingerprint"] = made or old["fingerprint"]  # a resume without one keeps the run's
        tmp = manifest_path.with_name(manifest_path.name + ".tmp")  # whole or not at all, whenever it is killed
        tmp.write_text(json.dumps(manifest, indent=2, default=str))
        tmp.replace(manifest_path)
        results_path = out / RESULTS
        found, notes = _read_results(results_path)
        for note in notes:
            print(f"mjhot evaluate: {note} (an episode left without a row runs again)", file=sys.stderr)
        done = {r["episode_id"]: r for r in found}
        todo = [i for i in chosen if ds.episodes[i].episode_id not in done]
        resumed = len(todo) < len(chosen)
        videos = out / "videos"
        video_for = {i: str(videos / f"{ds.episodes[i].episode_id}.mp4") for i in chosen[:video]}
        bar = tqdm(
            total=len(chosen),
            initial=len(chosen) - len(todo),
            desc=f"evaluate {agent} on {ds.name}",
            disable=not progress,
            unit="ep",
        )
        initargs = (str(dataset_path), agent, agent_kwargs, asdict(config), camera, manifest["sensors"])
        with open(results_path, "a") as sink:

            def record(row: dict) -> None:
                sink.write(json.dumps(row, default=float) + "\n")
                sink.flush()
                os.fsync(sink.fileno())
                done[row["episode_id"]] = row
                bar.update(1)
                bar.set_postfix(success=f"{100 * np.mean([r['success'] for r in done.values()]):.0f}%")

            _play(todo, video_for, workers, initargs, record)
        bar.close()
        rows = [done[ds.episodes[i].episode_id] for i in chosen]
        times = sorted(r["finished_at"] for r in rows if r.get("finished_at"))
        meta = {
            **machine_info(),
            "command": command,
            "agent": agent,
            "agent_kwargs": agent_kwargs,
            "agent_files": agent_files,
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
        if made is not None:
            meta["setting"] = asdict(setting)
            meta["fingerprint"] = made
        notes = [f"{len(chosen)} episodes" + (f", one in {stride}" if stride > 1 else ""), f"{config.visuals} visuals"]
        if not config.distractors:
            notes.append("no distractors")
        if noise.name != "paper":
            notes.append(f"sensors {noise.name}")
        title = f"{agent} on {ds.name} ({', '.join(notes)})"
        return write_report(rows, out, title=title, meta=meta)


def _play(todo: list[int], video_for: dict[int, str], workers: int, initargs: tuple, record) -> None:
    """Run episodes ``todo`` (in this process, or in ``workers`` processes), each row to ``record`` as it
    finishes."""
    if workers <= 1:
        _init_worker(*initargs)
        for i in todo:
            record(run_episode(i, video_for.get(i)))
    elif todo:
        with process_pool(workers, initializer=_init_worker, initargs=initargs) as pool:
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


def _read_manifest(path: Path) -> dict | None:
    if not path.exists():
        return None
    try:
        manifest = json.loads(path.read_text())
    except (json.JSONDecodeError, UnicodeDecodeError) as e:
        manifest = e
    if not isinstance(manifest, dict):
        raise ValueError(
            f"{path} is not a run manifest ({manifest}): the folder was not written by mjhot evaluate, or was "
            "edited; use another --out, or delete the folder to start anew"
        )
    return manifest


# What a manifest written before a key existed meant by its absence.
_BEFORE = {"camera": {}, "sensors": sensor_noise("paper").as_dict(), "stride": 1}
SETTINGS = ("agent", "agent_kwargs", "dataset", "dataset_sha256", "config", "camera", "sensors", "stride")


def _check_resume(out: Path, old: dict, new: dict, code: dict) -> None:
    """Refuse to resume the run in ``out`` (manifest ``old``) under other settings, with files the agent
    read changed, or with other code, naming each difference."""
    fresh = "use another --out, or delete the folder to start anew"
    then = {k: old.get(k, _BEFORE.get(k, _ABSENT)) for k in SETTINGS}
    changed = _differences(then, {k: new[k] for k in SETTINGS})
    if changed:
        raise ValueError(f"{out} holds a run with other settings ({out / 'run.json'}): {'; '.join(changed)}; {fresh}")
    changed = _differences(old.get("agent_files", _ABSENT), new["agent_files"], "agent_files")
    if changed:
        raise ValueError(
            f"{out} holds a run whose agent read other files (checkpoints, configurations): {'; '.join(changed)}; "
            f"{fresh}"
        )
    if old.get("code_id") != code["code_id"]:  # a resumed run must not mix episodes of two versions of the code
        raise ValueError(
            f"{out} holds a run made by other code (commit {old.get('commit')}, code {old.get('code_id')}; now "
            f"{code['commit']}, code {code['code_id']}); {fresh}"
        )


def _check_behaviour(out: Path, then: dict, now: dict) -> None:
    """Refuse to resume a run whose agent, on the fingerprint's probe, acted otherwise than it does now
    (a library or platform change the code's identity does not see)."""
    if then.get("probe") == now["probe"] and then.get("digest") != now["digest"]:
        raise ValueError(
            f"{out} holds a run whose agent behaved otherwise (fingerprint {then.get('digest')} then, "
            f"{now['digest']} now: it {first_difference(then, now)}); use another --out, or delete the folder "
            "to start anew"
        )


_ABSENT = object()


def _show(value) -> str:
    if value is _ABSENT:
        return "(absent)"
    if isinstance(value, str) and len(value) == 64 and all(c in "0123456789abcdef" for c in value):
        return f"sha256 {value[:12]}"  # a file's digest
    text = json.dumps(value, sort_keys=True, default=str)
    return text if len(text) <= 80 else text[:77] + "..."


def _as_json(value):
    """``value`` as a manifest holds it (tuples as lists; 1 and 1.0 stay equal)."""
    return json.loads(json.dumps(value, default=str))


def _differences(then, now, where: str = "") -> list[str]:
    """What differs between two JSON values, one ``key.path: X then, Y now`` per difference."""
    if isinstance(then, dict) and isinstance(now, dict):
        out = []
        for key in sorted(set(then) | set(now), key=str):
            path = f"{where}.{key}" if where else str(key)
            out += _differences(then.get(key, _ABSENT), now.get(key, _ABSENT), path)
        return out
    if then is not _ABSENT and now is not _ABSENT and _as_json(then) == _as_json(now):
        return []
    return [f"{where or 'value'}: {_show(then)} then, {_show(now)} now"]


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
