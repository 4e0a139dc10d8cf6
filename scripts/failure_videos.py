"""Videos of an evaluation's typical failures: rerun them with the recorder, and a strip of frames for the docs.

    python scripts/failure_videos.py runs/htp_large_default [--n 2] [--media docs/media]

Failures are sorted into modes by what the episode's JSONL row says (a target never picked up: the agent
did not find it, or took something else for it; every target picked up but not all delivered: carrying or
dropping went wrong). The ``n`` failures shown are the first of the most common modes in turn. Each is run
again, alone, with the run's own agent, settings and episode seed, into ``RUN/failure_videos/ID.mp4``; the
rerun must end as the recorded episode did (evaluation is deterministic). A strip of six frames of each
video goes to ``MEDIA/failure_<n>.png``, and ``MEDIA/failures.json`` says which run, episodes and code.
"""

from __future__ import annotations

import argparse
import json
import os
import shlex
import sys
from collections import Counter
from pathlib import Path

import imageio.v2 as imageio
import numpy as np

os.environ.setdefault("MUJOCO_GL", "egl")

from mjhot.bench.common import code_version, machine_info
from mjhot.evaluate import RESULTS, _init_worker, run_episode
from mjhot.render.video import label


def failure_mode(row: dict) -> str:
    if not all(row["target_picked"]):
        missing = len(row["target_picked"]) - sum(row["target_picked"])
        return f"{missing} of {len(row['target_picked'])} targets never picked up"
    return "every target picked up, not all delivered"


def strip(video: Path, frames: int = 6, width: int = 1400) -> np.ndarray:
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


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("run", type=Path, help="an evaluation folder (run.json, results.jsonl)")
    ap.add_argument("--n", type=int, default=2)
    ap.add_argument("--media", type=Path, default=Path("docs/media"))
    ap.add_argument("--reuse", action="store_true", help="make the strips from videos already there (no rerun)")
    args = ap.parse_args()
    manifest = json.loads((args.run / "run.json").read_text())
    rows = [json.loads(line) for line in (args.run / RESULTS).read_text().splitlines() if line.strip()]
    failed = [r for r in rows if not r["success"]]
    if not failed:
        print(f"{args.run}: no failures among {len(rows)} episodes")
        return 0
    modes = Counter(failure_mode(r) for r in failed)
    chosen: list[dict] = []
    order = [m for m, _ in modes.most_common()]
    while len(chosen) < min(args.n, len(failed)):
        for mode in order:
            pool = [r for r in failed if failure_mode(r) == mode and r not in chosen]
            if pool and len(chosen) < args.n:
                chosen.append(pool[0])
    _init_worker(
        manifest["dataset"],
        manifest["agent"],
        manifest["agent_kwargs"],
        manifest["config"],
        manifest.get("camera") or None,
        manifest.get("sensors"),
    )
    out_dir = args.run / "failure_videos"
    out_dir.mkdir(exist_ok=True)
    args.media.mkdir(parents=True, exist_ok=True)
    old = args.media / "failures.json"
    earlier = {s["episode_id"]: s["repeated"] for s in json.loads(old.read_text())["shown"]} if old.exists() else {}
    shown = []
    for n, row in enumerate(chosen, 1):
        video = out_dir / f"{row['episode_id']}.mp4"
        if args.reuse and video.exists():
            same = earlier.get(row["episode_id"])  # what the rerun that made the video found
        else:
            again = run_episode(int(row["index"]), str(video))
            same = (again["success"], again["steps"], again["picked"]) == (row["success"], row["steps"], row["picked"])
        if same is False:
            print(f"warning: {row['episode_id']} did not repeat ({again['steps']} steps, recorded {row['steps']})")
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
        print(f"{row['episode_id']}: {failure_mode(row)} -> {video}, {png}")
    report = {
        "benchmark": "failure_videos",
        **machine_info(),
        **code_version(),
        "command": shlex.join(["python", "scripts/failure_videos.py", *sys.argv[1:]]),
        "run": str(args.run),
        "run_title": json.loads((args.run / "summary.json").read_text()).get("title")
        if (args.run / "summary.json").exists()
        else None,
        "episodes": len(rows),
        "failures": len(failed),
        "modes": dict(modes.most_common()),
        "shown": shown,
    }
    (args.media / "failures.json").write_text(json.dumps(report, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
