"""`mjhot failures RUN [--n 2] [--media docs/media]`: videos of an evaluation's typical failures, rerun with the
recorder, and a strip of frames of each for the docs.

Failures are sorted into modes by what the episode's JSONL row says (a target never picked up: the agent
did not find it, or took something else for it; every target picked up but not all delivered: carrying or
dropping went wrong). The ``n`` failures shown are the first of the most common modes in turn. Each is run
again, alone, with the run's own agent, settings and episode seed (`mjhot.rollout`), into
``RUN/failure_videos/ID.mp4``; the rerun must end as the recorded episode did (evaluation is
deterministic). A strip of six frames of each video goes to ``MEDIA/failure_<n>.png``, and
``MEDIA/failures.json`` says which run, episodes and code, with the run's agent setting and behaviour
fingerprint (from its summary), which ``mjhot report --check`` replays.
"""

from __future__ import annotations

import argparse
import json
import shlex
from collections import Counter
from pathlib import Path

import imageio.v2 as imageio
import numpy as np
from tqdm import tqdm

from mjhot.bench.common import code_version, machine_info
from mjhot.evaluate import RESULTS, VideoRecorder
from mjhot.render.video import label
from mjhot.robot.noise import sensor_noise
from mjhot.rollout import EpisodeWorker, Setting, play


def failure_mode(row: dict) -> str:
    """The failure mode of a failed episode's row (module docstring)."""
    if not all(row["target_picked"]):
        missing = len(row["target_picked"]) - sum(row["target_picked"])
        return f"{missing} of {len(row['target_picked'])} targets never picked up"
    return "every target picked up, not all delivered"


def choose(failed: list[dict], n: int) -> list[dict]:
    """``n`` of the ``failed`` rows: the first of each mode in turn, the most common mode first."""
    modes = Counter(failure_mode(r) for r in failed)
    order = [m for m, _ in modes.most_common()]
    chosen: list[dict] = []
    while len(chosen) < min(n, len(failed)):
        for mode in order:
            pool = [r for r in failed if failure_mode(r) == mode and r not in chosen]
            if pool and len(chosen) < n:
                chosen.append(pool[0])
    return chosen


def strip(video: Path, frames: int = 6, width: int = 1400) -> np.ndarray:
    """``frames`` frames of ``video`` spread over it, two a row, shrunk to about ``width`` pixels wide."""
    reader = imageio.get_reader(str(video))
    try:
        n = reader.count_frames()
        at = [int(i) for i in np.linspace(0, n - 1, frames)]
        rows = [label(np.asarray(reader.get_data(i)), f"frame {i} of {n}") for i in at]
    finally:
        reader.close()
    # Two frames a row: each frame is already four panels wide.
    sheet = np.concatenate([np.concatenate(rows[i : i + 2], axis=1) for i in range(0, len(rows), 2)], axis=0)
    step = max(1, int(np.ceil(sheet.shape[1] / width)))
    return sheet[::step, ::step]


def run_setting(manifest: dict) -> Setting:
    """The `Setting` a run's ``run.json`` (its manifest) was evaluated with."""
    return Setting(
        manifest["agent"],
        dict(manifest["agent_kwargs"]),
        dict(manifest["config"]),
        dict(manifest.get("camera") or {}),
        sensor_noise(manifest.get("sensors")).as_dict(),
    )


def rerun(worker: EpisodeWorker, index: int, video: Path) -> dict:
    """Play dataset episode ``index`` again with the recorder into ``video``; returns its metrics."""
    episode = worker.dataset.episodes[index]
    env = worker.env_for(episode)
    recorder = VideoRecorder(str(video), env, worker.agent)
    try:
        play(env, worker.agent, episode, observer=recorder)
    finally:
        recorder.close()
    return env.task.episode_metrics().as_dict()


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="mjhot failures", description=__doc__.split("\n\n")[0])
    p.add_argument("run", type=Path, help="an evaluation folder mjhot evaluate wrote (run.json, results.jsonl)")
    p.add_argument("--n", type=int, default=2, help="how many failures to show (default 2)")
    p.add_argument("--media", type=Path, default=Path("docs/media"), help="where the strips and failures.json go")
    p.add_argument("--reuse", action="store_true", help="make the strips from videos already there (no rerun)")
    return p


def main(argv: list[str]) -> int:
    args = build_parser().parse_args(argv)
    if args.n <= 0:
        raise ValueError(f"--n must be a positive number of failures to show, got {args.n}")
    run: Path = args.run
    for name in ("run.json", RESULTS):
        if not (run / name).is_file():
            raise FileNotFoundError(f"{run} holds no {name}: give a folder mjhot evaluate wrote (its --out)")
    manifest = json.loads((run / "run.json").read_text())
    rows = [json.loads(line) for line in (run / RESULTS).read_text().splitlines() if line.strip()]
    failed = [r for r in rows if not r["success"]]
    if not failed:
        print(f"{run}: no failures among {len(rows)} episodes")
        return 0
    modes = Counter(failure_mode(r) for r in failed)
    chosen = choose(failed, args.n)
    worker = EpisodeWorker(manifest["dataset"], run_setting(manifest))
    out_dir = run / "failure_videos"
    out_dir.mkdir(exist_ok=True)
    args.media.mkdir(parents=True, exist_ok=True)
    old = args.media / "failures.json"
    earlier = {s["episode_id"]: s["repeated"] for s in json.loads(old.read_text())["shown"]} if old.exists() else {}
    shown = []
    try:
        for n, row in enumerate(tqdm(chosen, desc=f"failures of {run}", unit="ep"), 1):
            video = out_dir / f"{row['episode_id']}.mp4"
            if args.reuse and video.exists():
                same = earlier.get(row["episode_id"])  # what the rerun that made the video found
            else:
                again = rerun(worker, int(row["index"]), video)
                same = (again["success"], again["steps"], again["picked"]) == (
                    row["success"],
                    row["steps"],
                    row["picked"],
                )
                if not same:
                    tqdm.write(
                        f"warning: {row['episode_id']} did not repeat ({again['steps']} steps, recorded {row['steps']})"
                    )
            png = args.media / f"failure_{n}.png"
            imageio.imwrite(png, strip(video))
            shown.append(
                {
                    "episode_id": row["episode_id"],
                    "mode": failure_mode(row),
                    "steps": row["steps"],
                    "picked": row["picked"],
                    "progress": row["progress"],
                    "repeated": same,
                    "video": str(video),
                    "image": png.name,
                }
            )
            tqdm.write(f"{row['episode_id']}: {failure_mode(row)} -> {video}, {png}")
    finally:
        worker.close()
    summary = json.loads((run / "summary.json").read_text()) if (run / "summary.json").exists() else {}
    report = {
        "benchmark": "failure_videos",
        **machine_info(),
        **code_version(),
        "command": shlex.join(["mjhot", "failures", *argv]),
        "run": str(run),
        "run_title": summary.get("title"),
        "episodes": len(rows),
        "failures": len(failed),
        "modes": dict(modes.most_common()),
        "shown": shown,
        # The run's agent, so that `mjhot report --check` can tell whether it still behaves as it did.
        **{k: summary[k] for k in ("setting", "fingerprint") if k in summary},
    }
    (args.media / "failures.json").write_text(json.dumps(report, indent=2) + "\n")
    return 0
