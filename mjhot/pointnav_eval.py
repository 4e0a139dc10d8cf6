"""`mjhot evaluate --task pointnav`: a PointNav agent (`mjhot.tasks.pointnav`) in both of its modes on the
same episodes: the ground-truth map against mapping as it goes.

The agent is found by its registered name (``pointnav``: `policies.pointnav.PointNavAgent`, mjhot never
imports it) or a ``module:Class``, and built once per mode and house with ``mode`` and ``planner``. The
episodes: ``episodes_per_house`` (10) sampled with `mjhot.tasks.pointnav.sample_pointnav_episodes`
(geodesic 2-20 m, ``episode_seed``) in each of the given medium and large houses (0-4 of each). Work is
split by (mode, house) over ``workers`` processes (each builds the house's environment once). The result
(`evaluate_pointnav`) holds the command, machine, date, setup, a summary per mode and size class, its
Markdown table (success %, SPL %, mean steps, mean collisions; what docs/results.md's ``pointnav`` block
shows) and every episode's record.
"""

from __future__ import annotations

import os
import time
from concurrent.futures import as_completed

from tqdm import tqdm

from mjhot.agents import bind, make_agent, registered_agents
from mjhot.bench.common import machine_info
from mjhot.house import generate_house
from mjhot.parallel import process_pool
from mjhot.tasks.pointnav import PointNavConfig, make_pointnav_env, sample_pointnav_episodes

MODES = ("ground_truth", "mapping")
AGENT = "pointnav"
EPISODES_PER_HOUSE = 10
DEFAULT_HOUSES = tuple((size, seed) for size in ("medium", "large") for seed in range(5))
GEODESIC_RANGE_M = (2.0, 20.0)
PLANNERS = ("astar", "ompl")


def run_house(
    agent_spec: str,
    agent_kwargs: dict,
    mode: str,
    size: str,
    house_seed: int,
    episodes: int,
    episode_seed: int,
    planner: str,
    max_steps: int,
) -> list[dict]:
    """Run ``episodes`` episodes of one house in one mode; returns per-episode records."""
    os.environ.setdefault("MUJOCO_GL", "egl")
    house = generate_house(house_seed, size)
    lo, hi = GEODESIC_RANGE_M
    eps = sample_pointnav_episodes(house, episodes, seed=episode_seed, min_distance=lo, max_distance=hi)
    env = make_pointnav_env(house, eps, config=PointNavConfig(max_steps=max_steps, privileged=mode == "ground_truth"))
    agent = make_agent(agent_spec, {"mode": mode, "planner": planner, **agent_kwargs})
    policy = bind(agent, env)  # configures the agent with the environment's EnvInfo at each episode start
    stats = lambda: dict(getattr(agent, "stats", {}))  # noqa: E731  (counters of the agent's own, if any)
    records = []
    try:
        for ep in eps:
            env.task.set_next_episode(ep)
            before = stats()
            t0 = time.perf_counter()
            ts = env.reset()
            while not ts.last():
                ts = env.step(policy(ts))
            m = env.task.episode_metrics()
            after = stats()
            rec = {
                "mode": mode,
                "house": f"{size}/{house_seed}",
                "size": size,
                **m.to_json(),
                "seconds": round(time.perf_counter() - t0, 3),
                "agent": {k: after[k] - before[k] for k in after},
            }
            records.append(rec)
    finally:
        env.close()
    return records


def summarise(records: list[dict]) -> dict:
    """Success, SPL, steps, collisions, geodesic and time of ``records``, with the failed episodes' ids."""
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
    """The Markdown table of a result's ``summary`` (mode -> size class -> `summarise`)."""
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


def _agent_text(agent: str, planner: str) -> str:
    """How the setup names the agent: its class and the arguments each job gives it."""
    spec = registered_agents().get(agent, agent)
    return f"{spec.replace(':', '.')}(mode, planner={planner!r})"


def evaluate_pointnav(
    agent: str = AGENT,
    modes: tuple[str, ...] | list[str] = MODES,
    houses: tuple | list = DEFAULT_HOUSES,
    episodes_per_house: int = EPISODES_PER_HOUSE,
    episode_seed: int = 0,
    planner: str = "astar",
    max_steps: int | None = None,
    workers: int = 1,
    agent_kwargs: dict | None = None,
    command: str = "",
    progress: bool = True,
) -> dict:
    """Evaluate a PointNav agent (module docstring); returns the result as a JSON-able dict.

    :param agent: a registered agent name or ``module:Class`` that takes ``mode`` and ``planner``.
    :param modes: which of `MODES` to run (each on the same episodes).
    :param houses: ``(size class, house seed)`` pairs.
    :param episodes_per_house: episodes sampled in each house.
    :param episode_seed: the sampling seed.
    :param planner: ``astar`` or ``ompl``.
    :param max_steps: the episode step limit (None: `PointNavConfig`'s, 500).
    :param workers: processes; each runs one (mode, house) at a time.
    :param agent_kwargs: more constructor arguments of the agent.
    :param command: the command line to record.
    :param progress: show a progress bar over the houses.
    """
    agent_kwargs = dict(agent_kwargs or {})
    bad = [m for m in modes if m not in MODES]
    if bad or not modes:
        raise ValueError(f"PointNav modes are {', '.join(MODES)}; got {list(modes)}")
    if planner not in PLANNERS:
        raise ValueError(f"--planner must be one of {', '.join(PLANNERS)}, got {planner!r}")
    if not houses:
        raise ValueError("no houses: give --medium-seeds or --large-seeds some house seeds")
    if episodes_per_house <= 0:
        raise ValueError(f"--episodes-per-house must be positive, got {episodes_per_house}")
    max_steps = PointNavConfig().max_steps if max_steps is None else max_steps
    for mode in modes:  # fail here, naming the problem, rather than in every worker
        make_agent(agent, {"mode": mode, "planner": planner, **agent_kwargs})
    jobs = [
        (agent, agent_kwargs, mode, size, seed, episodes_per_house, episode_seed, planner, max_steps)
        for mode in modes
        for size, seed in houses
    ]
    jobs.sort(key=lambda j: (j[3] != "large", j[2] != "mapping"))  # longest first, for load balance
    t0 = time.perf_counter()
    records: list[dict] = []
    with tqdm(total=len(jobs), desc=f"evaluate {agent} on PointNav", unit="house", disable=not progress) as bar:
        if workers <= 1:
            for job in jobs:
                records += run_house(*job)
                bar.update(1)
        else:
            with process_pool(workers) as pool:
                for done in as_completed([pool.submit(run_house, *job) for job in jobs]):
                    records += done.result()
                    bar.update(1)
    wall = time.perf_counter() - t0
    records.sort(key=lambda r: (MODES.index(r["mode"]), r["episode_id"]))

    summary: dict[str, dict] = {}
    for mode in modes:
        mine = [r for r in records if r["mode"] == mode]
        summary[mode] = {"all": summarise(mine)}
        for size in ("medium", "large"):
            summary[mode][size] = summarise([r for r in mine if r["size"] == size])
    return {
        "benchmark": "pointnav",
        "command": command,
        **machine_info(),
        "wall_s": round(wall, 1),
        "workers": workers,
        "setup": {
            "agent": _agent_text(agent, planner),
            "houses": [f"{s}/{k}" for s, k in houses],
            "episodes_per_house": episodes_per_house,
            "episode_seed": episode_seed,
            "geodesic_range_m": list(GEODESIC_RANGE_M),
            "success_distance_m": PointNavConfig().success_distance,
            "max_steps": max_steps,
            "camera": "256x256, 90 deg",
        },
        "targets": {"ground_truth_success_pct": 98.0, "mapping_success_pct": 90.0},
        "summary": summary,
        "table_markdown": table(summary),
        "episodes": records,
    }
