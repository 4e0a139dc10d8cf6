"""Make the README's pictures: a camera frame (RGB + depth) and a top-down map with a walked path.

python scripts/readme_media.py            # writes docs/media/frame.png and docs/media/topdown.png
"""

from __future__ import annotations

import argparse
from pathlib import Path

import imageio.v2 as imageio

from mjhot.env import make_roam_env
from mjhot.render.topdown import TopDownMap
from mjhot.render.video import colourise_depth, side_by_side
from mjhot.walk import RandomWalk


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--size", default="large")
    parser.add_argument("--steps", type=int, default=150)
    parser.add_argument("--out", default="docs/media")
    args = parser.parse_args()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    env = make_roam_env(args.seed, args.size, max_steps=args.steps)
    walk = RandomWalk(args.seed)
    ts = env.reset()
    best = None
    while not ts.last():
        ts = env.step(walk(ts))
        rgb = ts.observation["robot/rgb"]
        score = float(ts.observation["robot/depth"].mean())  # keep a frame that looks down a room
        if best is None or score > best[0]:
            best = (
                score,
                rgb.copy(),
                ts.observation["robot/depth"].copy(),
                env.task.robot.true_pose(env.physics),
            )
    _, rgb, depth, pose = best
    imageio.imwrite(out / "frame.png", side_by_side([rgb, colourise_depth(depth)]))
    task = env.task
    imageio.imwrite(out / "topdown.png", TopDownMap(task.house, max_side_px=900).draw(pose=pose, path=task.path))
    env.close()
    print(f"wrote {out / 'frame.png'} and {out / 'topdown.png'}")


if __name__ == "__main__":
    main()
