"""Where an object-navigation policy fails: its val success broken down by what the robot sees at the start.

Runs a policy (the shipped one, an exported checkpoint, or a training run's folder: its last checkpoint, or
its last DAgger round's weights while PPO has not started) on the ObjectNav val episodes of
`policies.learned.training.objectnav` with a start kind (``--starts any|in_view``), several sampling seeds, and
groups the episodes by: whether the object is in sight (the reach rule's rays) and in the picture (within
35 degrees of the heading) at the start, the geodesic start-object distance (whole metres), the house's
size class and the object's kind. Val houses only; nothing here looks at a test house.

    python experiments/objectnav_breakdown.py --policy shipped --starts any --seeds 4 \\
        --out docs/results/objectnav_breakdown_shipped_any.json
    python experiments/objectnav_breakdown.py --policy runs/train/objectnav_inview --starts in_view --per-house 4
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from collections import defaultdict
from dataclasses import replace
from pathlib import Path

import numpy as np

os.environ.setdefault("MUJOCO_GL", "egl")


def load_policy(where: str):
    """(model with a ``.policy``, ObjectNavTrainSettings it runs under) for ``where``: "shipped", an exported
    checkpoint (.pt) or a training run's folder."""
    from policies.learned import store
    from policies.learned.training import objectnav as on

    if where == "shipped" or where.endswith(".pt"):
        path = store.checkpoint_path("objectnav") if where == "shipped" else Path(where)
        actor, card = store.load("objectnav", path)
        settings = on.ObjectNavTrainSettings(**card["settings"])
        return actor, replace(settings, previous_action=actor.previous_action), str(path)
    run = Path(where)
    if not (run / "settings.json").exists():
        raise FileNotFoundError(f"{run}: no settings.json; give 'shipped', an exported .pt, or a run folder")
    settings = on.ObjectNavTrainSettings(**json.loads((run / "settings.json").read_text()))
    checkpoint = run / on.ObjectNavTrainer.CHECKPOINT
    if checkpoint.exists():  # plain data with a digest (policies.learned.training.sb3.save_run)
        from policies.learned.training.sb3 import saved_model

        return saved_model(checkpoint), settings, str(checkpoint)
    weights = run / "imitation" / "policy.pt"
    if not weights.exists():
        raise FileNotFoundError(f"{run}: neither {checkpoint.name} nor imitation/policy.pt; train it first")
    from policies.learned.training.imitation import load_round_policy

    episodes = on._episodes(settings.val, 1, settings.seed + 1, houses=1)
    env = on.make_env(episodes[:1], settings, seed=0)
    model = on.make_ppo(env, settings)
    env.close()
    model.policy.load_state_dict(load_round_policy(weights.parent))
    return model, settings, str(weights)


def start_view(inner, ep) -> dict:
    """What the robot has at the start of ``ep`` in the built world ``inner`` (a composer env)."""
    from mjhot.tasks.objectnav import VIEW_HALF_ANGLE

    in_sight, bearing_deg = inner.task.start_view(inner.physics)
    k = ep.scene.k
    return {
        "in_sight": in_sight,
        "in_picture": abs(bearing_deg) <= VIEW_HALF_ANGLE,
        "bearing_deg": round(bearing_deg, 1),
        "size": ep.scene.house_size,
        "object": "target" if ep.target < k else ("container" if ep.target == k else "goal"),
    }


def groups(rows: list[dict]) -> dict:
    def by(key) -> dict:
        out: dict = defaultdict(list)
        for r in rows:
            out[key(r)].append(r["success"])
        return {str(k): {"episodes": len(v), "success": round(float(np.mean(v)), 3)} for k, v in sorted(out.items())}

    return {
        "all": by(lambda r: "all"),
        "in_sight_and_picture": by(lambda r: f"sight={r['in_sight']}, picture={r['in_picture']}"),
        "geodesic_m": by(lambda r: f"{int(r['geodesic_distance'])}-{int(r['geodesic_distance']) + 1} m"),
        "size": by(lambda r: r["size"]),
        "object": by(lambda r: r["object"]),
    }


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--policy", default="shipped", help="'shipped', an exported .pt, or a training run folder")
    p.add_argument("--starts", default="any", choices=("any", "in_view"))
    p.add_argument("--per-house", type=int, default=0, help="val starts per house (0: the policy's val_per_house)")
    p.add_argument("--seeds", type=int, default=4, help="sampling seeds, from the policy's seed")
    p.add_argument("--out", default="", help="write the rows and groups here as JSON")
    args = p.parse_args(argv)
    if args.seeds < 1 or args.per_house < 0:
        p.error("--seeds must be >= 1 and --per-house >= 0")

    import torch

    from mjhot.bench.common import machine_info
    from policies.learned.training import objectnav as on

    torch.set_num_threads(1)
    model, settings, source = load_policy(args.policy)
    settings = replace(settings, starts=args.starts, val_per_house=args.per_house or settings.val_per_house)
    episodes = on.val_episodes(settings)
    t0 = time.time()
    rows = []
    for i in range(args.seeds):
        for metrics, view in on.rollouts(model, episodes, settings, settings.seed + i, start_view):
            rows.append({"seed": settings.seed + i, **metrics.as_dict(), **view})
        print(f"seed {settings.seed + i}: {np.mean([r['success'] for r in rows[-len(episodes) :]]):.3f}", flush=True)
    report = {
        "command": " ".join(
            ["python", "experiments/objectnav_breakdown.py", *(sys.argv[1:] if argv is None else argv)]
        ),
        "policy": source,
        "starts": args.starts,
        "val": settings.val,
        "val_starts": len(episodes),
        "seeds": args.seeds,
        "minutes": round((time.time() - t0) / 60, 1),
        "groups": groups(rows),
        "rows": rows,
        **machine_info(),
    }
    print(json.dumps(report["groups"], indent=1))
    if args.out:
        Path(args.out).parent.mkdir(parents=True, exist_ok=True)
        Path(args.out).write_text(json.dumps(report, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
