"""Make the README's pictures: a camera frame (RGB + depth), a top-down map with a walked path, and HTP's
own view of a large house in the style of the paper's Fig. 4.

python scripts/readme_media.py            # writes docs/media/frame.png, topdown.png, sizes.png and htp.png

and docs/media/media.json (the command, machine, time and commit), from which the README's caption is made.
"""

from __future__ import annotations

import argparse
import json
import shlex
import sys
from pathlib import Path

import imageio.v2 as imageio

from mjhot.env import make_roam_env
from mjhot.render.topdown import TopDownMap
from mjhot.render.video import colourise_depth, side_by_side
from mjhot.walk import RandomWalk


def best_view(env, walk, steps: int):
    """The frame of a random walk that looks farthest down a room (largest mean depth), with its pose."""
    ts = env.reset()
    best = None
    for _ in range(steps):
        if ts.last():
            break
        ts = env.step(walk(ts))
        score = float(ts.observation["robot/depth"].mean())
        if best is None or score > best[0]:
            best = (
                score,
                ts.observation["robot/rgb"].copy(),
                ts.observation["robot/depth"].copy(),
                env.task.robot.true_pose(env.physics),
            )
    assert best is not None
    return best[1:]


def size_frames(path: Path, seed: int, steps: int) -> None:
    """One RGB frame per house size class, under the benchmark's (realistic) look."""
    from mjhot.render.video import label

    panels = []
    for size in ("small", "medium", "large"):
        env = make_roam_env(seed, size, max_steps=steps + 1)
        rgb, _, _ = best_view(env, RandomWalk(seed), steps)
        length, width = env.task.house.footprint
        env.close()
        panels.append(label(rgb, f"{size} house, {length:.0f} x {width:.0f} m"))
    imageio.imwrite(path, side_by_side(panels))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--size", default="large")
    parser.add_argument("--steps", type=int, default=150)
    parser.add_argument("--out", default="docs/media")
    args = parser.parse_args()
    from mjhot.bench.common import machine_info

    meta = {"benchmark": "media", "command": shlex.join(["python", "scripts/readme_media.py", *sys.argv[1:]])}
    meta.update(machine_info())
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    env = make_roam_env(args.seed, args.size, max_steps=args.steps)
    rgb, depth, pose = best_view(env, RandomWalk(args.seed), args.steps)
    imageio.imwrite(out / "frame.png", side_by_side([rgb, colourise_depth(depth)]))
    task = env.task
    imageio.imwrite(out / "topdown.png", TopDownMap(task.house, max_side_px=900).draw(pose=pose, path=task.trajectory))
    env.close()
    size_frames(out / "sizes.png", args.seed, args.steps)
    htp_frame(out / "htp.png")
    meta["images"] = ["frame.png", "topdown.png", "sizes.png", "htp.png"]
    (out / "media.json").write_text(json.dumps(meta, indent=2) + "\n")
    print(f"wrote {', '.join(str(out / i) for i in meta['images'])} and {out / 'media.json'}")


def htp_frame(path: Path, dataset: str = "large_default", index: int = 2, step: int = 400) -> None:
    """HTP-NearestFrontier's camera view and its own map, graph, frontiers and subgoal at ``step``."""
    from mjhot.agents import bind
    from mjhot.env import make_longhot_env
    from mjhot.episodes.dataset import load_dataset
    from policies.htp import HTPAgent
    from policies.htp.render import render_frame

    episode = load_dataset(dataset).episodes[index]
    env = make_longhot_env(episodes=[episode])
    agent = HTPAgent(seed=0)
    policy = bind(agent, env)
    env.task.set_next_episode(episode)
    ts = env.reset()
    for _ in range(step):
        if ts.last():
            break
        ts = env.step(policy(ts))
    policy(ts)
    imageio.imwrite(path, render_frame(agent, ts.observation, size_px=384))
    env.close()


if __name__ == "__main__":
    main()
