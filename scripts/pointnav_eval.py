"""PointNav evaluation of `policies.pointnav.PointNavAgent`: ground-truth map vs mapping as it goes.

    python scripts/pointnav_eval.py                      # 100 + 100 episodes, writes docs/bench/pointnav.json
    python scripts/pointnav_eval.py --episodes-per-house 2 --out /tmp/pn.json   # a quick check

The same episodes run in both modes: ``--episodes-per-house`` (10) episodes sampled with
`mjhot.tasks.pointnav.sample_pointnav_episodes` (geodesic 2-20 m, ``--episode-seed``) in each of the medium
houses ``--medium-seeds`` (0-4) and the large houses ``--large-seeds`` (0-4). Work is split by (mode, house)
over ``--workers`` processes (each builds the house's environment once). Prints a Markdown table
(success %, SPL %, mean steps, mean collisions) and writes the JSON (command, machine, date, per-episode
records).
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
MODES = ("ground_truth", "mapping")


def run_house(mode: str, size: str, house_seed: int, episodes: int, episode_seed: int, planner: str, max_steps: int):
    """Run ``episodes`` episodes of one house in one mode; returns per-episode records."""
    os.environ.setdefault("MUJOCO_GL", "egl")
    from mjhot.agents import bind
    from mjhot.house import generate_house
    from mjhot.tasks.pointnav import PointNavConfig, make_pointnav_env, sample_pointnav_episodes
    from policies.pointnav import PointNavAgent

    house = generate_house(house_seed, size)
    eps = sample_pointnav_episodes(house, episodes, seed=episode_seed, min_distance=2.0, max_distance=20.0)
    env = make_pointnav_env(house, eps, config=PointNavConfig(max_steps=max_steps, privileged=mode == "ground_truth"))
    agent = PointNavAgent(mode, planner)
    policy = bind(agent, env)  # configures the agent with the environment's EnvInfo at each episode start
    records = []
    try:
        for ep in eps:
            env.task.set_next_episode(ep)
            before = dict(agent.stats)
            t0 = time.perf_counter()
            ts = env.reset()
            while not ts.last():
                ts = env.step(policy(ts))
            m = env.task.episode_metrics()
            rec = {
                "mode": mode,
                "house": f"{size}/{house_seed}",
                "size": size,
                **m.to_json(),
                "seconds": round(time.perf_counter() - t0, 3),
                "agent": {k: agent.stats[k] - before[k] for k in agent.stats},
            }
            records.append(rec)
    finally:
        env.close()
    return records


def summarise(records: list[dict]) -> dict:
    n = len(records)
    if n == 0:
        return {"episodes": 0}
    mean = lambda key: sum(float(r[key]) for r in records) / n  # noqa: E731
    return {
        "episodes": n,
        "success_pct": round(100.0 * mean("success"), 1),
        "spl_pct": round(100.0 * mean("spl"), 1),
        "mean_steps": round(mean("steps"), 1),
        "mean_collisions": round(mean("collisions"), 2),
        "mean_geodesic_m": round(mean("geodesic_distance"), 2),
        "mean_seconds": round(mean("seconds"), 2),
        "failures": [r["episode_id"] for r in records if not r["success"]],
    }


def table(summary: dict) -> str:
    lines = [
        "| mode | houses | episodes | success (%) | SPL (%) | mean steps | mean collisions | s / episode |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for mode, by_size in summary.items():
        for size, s in by_size.items():
            if not s["episodes"]:
                continue
            lines.append(
                f"| {mode} | {size} | {s['episodes']} | {s['success_pct']:.1f} | {s['spl_pct']:.1f} | "
                f"{s['mean_steps']:.1f} | {s['mean_collisions']:.2f} | {s['mean_seconds']:.2f} |"
            )
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> dict:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--modes", nargs="+", default=list(MODES), choices=MODES)
    p.add_argument("--medium-seeds", type=int, nargs="*", default=[0, 1, 2, 3, 4])
    p.add_argument("--large-seeds", type=int, nargs="*", default=[0, 1, 2, 3, 4])
    p.add_argument("--episodes-per-house", type=int, default=10)
    p.add_argument("--episode-seed", type=int, default=0)
    p.add_argument("--planner", default="astar", choices=("astar", "ompl"))
    p.add_argument("--max-steps", type=int, default=500)
    p.add_argument("--workers", type=int, default=min(2, os.cpu_count() or 1))
    p.add_argument("--out", default=str(ROOT / "docs/bench/pointnav.json"), help="JSON path ('' to skip)")
    args = p.parse_args(argv)

    houses = [("medium", s) for s in args.medium_seeds] + [("large", s) for s in args.large_seeds]
    jobs = [
        (mode, size, seed, args.episodes_per_house, args.episode_seed, args.planner, args.max_steps)
        for mode in args.modes
        for size, seed in houses
    ]
    jobs.sort(key=lambda j: (j[1] != "large", j[0] != "mapping"))  # longest first, for load balance
    t0 = time.perf_counter()
    records: list[dict] = []
    if args.workers <= 1:
        for job in jobs:
            records += run_house(*job)
    else:
        from mjhot.parallel import process_pool

        with process_pool(args.workers) as pool:
            for recs in pool.map(run_house, *zip(*jobs, strict=True)):
                records += recs
    wall = time.perf_counter() - t0
    records.sort(key=lambda r: (MODES.index(r["mode"]), r["episode_id"]))

    summary: dict[str, dict] = {}
    for mode in args.modes:
        mine = [r for r in records if r["mode"] == mode]
        summary[mode] = {"all": summarise(mine)}
        for size in ("medium", "large"):
            summary[mode][size] = summarise([r for r in mine if r["size"] == size])
    md = table(summary)
    print(md)
    print(f"\n{len(records)} episodes in {wall:.0f} s on {args.workers} worker(s)")

    from mjhot.bench.common import machine_info

    result = {
        "benchmark": "pointnav",
        "command": " ".join(["python scripts/pointnav_eval.py", *(argv if argv is not None else sys.argv[1:])]),
        **machine_info(),
        "wall_s": round(wall, 1),
        "workers": args.workers,
        "setup": {
            "agent": f"policies.pointnav.PointNavAgent(mode, planner={args.planner!r})",
            "houses": [f"{s}/{k}" for s, k in houses],
            "episodes_per_house": args.episodes_per_house,
            "episode_seed": args.episode_seed,
            "geodesic_range_m": [2.0, 20.0],
            "success_distance_m": 0.5,
            "max_steps": args.max_steps,
            "camera": "256x256, 90 deg",
        },
        "targets": {"ground_truth_success_pct": 98.0, "mapping_success_pct": 90.0},
        "summary": summary,
        "table_markdown": md,
        "episodes": records,
    }
    if args.out:
        out = Path(args.out)
        out.parent.mkdir(parents=True, exist_ok=True)
        out.write_text(json.dumps(result, indent=1) + "\n")
        print(f"wrote {out}")
    return result


if __name__ == "__main__":
    main()
