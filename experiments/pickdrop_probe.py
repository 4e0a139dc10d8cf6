"""Where an HTP configuration spends its steps: per episode, the steps in each pick-drop phase (idle =
exploring or deciding, navigate, orient, object_nav) and how each hand-over to object navigation ended
(acted: PICKUP / DROP fired; timeout: T_p object-nav steps ran out; lost: the object-nav module gave up;
unreachable / forgotten: the approach failed before it), with the true distance to the target at every
object-nav time-out (the segmentation render: None when the target is out of view or over 5 m away).

    python experiments/pickdrop_probe.py --config '{"preset": "nearest_paper"}' --dataset val_mini --episodes 2
    python experiments/pickdrop_probe.py --config '{"preset": "nearest_paper", "object_nav": "servo"}' --episodes 2

Prints one JSON line per episode. Val or train datasets only (this is a tuning tool).
"""

from __future__ import annotations

import argparse
import collections
import json
import sys

from mjhot.agents import env_info, episode_seed
from mjhot.env import make_longhot_env
from mjhot.episodes.dataset import load_dataset
from policies.htp.agent import HTPAgent
from policies.learned.frames import true_view


def probe(config: dict, episode, max_steps: int | None = None) -> dict:
    env = make_longhot_env(episodes=[episode])
    try:
        agent = HTPAgent(config, seed=0)
        agent.configure(env_info(env))
        agent.seed(episode_seed(episode.episode_id))
        ts = env.reset()
        agent.reset()
        phases: collections.Counter = collections.Counter()
        outcomes: collections.Counter = collections.Counter()
        timeouts: list = []
        prev, steps = "idle", 0
        while not ts.last() and (max_steps is None or steps < max_steps):
            pd = agent.pickdrop
            target = pd.target
            action = agent(ts)
            phases[pd.phase] += 1
            if pd.phase == "idle" and prev != "idle":
                outcomes[pd.outcome or "acted"] += 1
                if pd.outcome == "timeout" and target is not None:
                    c = float(true_view(env.task, env.physics, episode.k).closeness[target])
                    timeouts.append(round(5 * (1 - c), 2) if c > 0 else None)
            prev = pd.phase
            ts = env.step(action)
            steps += 1
        m = env.task.episode_metrics()
    finally:
        env.close()
    return {
        "episode": episode.episode_id,
        "steps": steps,
        "success": bool(m.success),
        "phases": dict(phases),
        "outcomes": dict(outcomes),
        "timeout_distances_m": timeouts,
    }


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--config", default="{}", help="HTP configuration as JSON (a preset and slots)")
    p.add_argument("--dataset", default="val_mini")
    p.add_argument("--episodes", type=int, default=2, help="the first N episodes")
    p.add_argument("--max-steps", type=int, default=None)
    args = p.parse_args(argv)
    ds = load_dataset(args.dataset)
    if ds.split == "test":
        raise SystemExit(f"{args.dataset} is a test-split dataset: probe on train or val houses")
    for ep in ds.episodes[: args.episodes]:
        print(json.dumps(probe(json.loads(args.config), ep, args.max_steps)), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
