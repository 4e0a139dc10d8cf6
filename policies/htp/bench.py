"""HTP decision-time benchmark: ``mjhot bench htp`` (or ``python -m policies.htp.bench``) prints JSON.

`run_benchmark` runs each HTP variant named (by default HTP-NearestFrontier with the non-learned modules and
the paper's three variants with the learned ones: `AGENTS`) on the first episode of each of ``houses`` large
houses of ``large_default`` (side > 40 m) for up to ``steps`` steps, and times only the agent's ``__call__``
on the real observations: median / p90 / p99 / max per step, and the per-stage split (perception, mapping,
graph, frontiers, scoring, acting) from the agent's profiler; the learned networks run inside the graph
stage (F_O's closeness, F_A's node feature) and the scoring stage (the exploration CNN, the GCN). Beside
each, the cost of the same steps in the simulator alone (``env.step``: physics substeps plus one RGB-D
render), measured in the same run.

Right after each variant's run, the per-frame networks it runs (F_O, the exploration CNN, F_A; not the GCN,
whose pass is over the graph) are timed alone on frames of that run: the frame's resize and scaling to each
network's input once, then each network's forward pass. Their sum (``networks_floor_ms``) is what every step of
that variant costs before any of its other work, and its ratio to the env step (``networks_floor_over_env``) a
floor under ``agent_over_env_median``.
"""

from __future__ import annotations

import json
import time

import numpy as np
from tqdm import tqdm

from mjhot.agents import make_agent, registered_agents
from mjhot.env import make_longhot_env
from mjhot.episodes.dataset import load_dataset
from policies.htp.agent import HTPAgent
from policies.learned.infer import FrameModel, frame_tensor


def _ms(samples: list[float]) -> dict[str, float]:
    a = np.asarray(samples, dtype=np.float64) * 1e3
    if a.size == 0:
        return {"n": 0}
    return {
        "n": int(a.size),
        "median": round(float(np.median(a)), 3),
        "mean": round(float(a.mean()), 3),
        "p90": round(float(np.percentile(a, 90)), 3),
        "p99": round(float(np.percentile(a, 99)), 3),
        "max": round(float(a.max()), 3),
    }


# The variants timed by default: the colour / servo HTP and the paper's three (learned closeness, PPO object
# navigation, and the nearest / CNN / GCN frontier scorer).
AGENTS = ("htp-nearest", "htp-nearest-paper", "htp-cnn", "htp-gcn")


def run_benchmark(
    dataset: str = "large_default",
    houses: int = 4,
    steps: int = 1000,
    seed: int = 0,
    agents: tuple[str, ...] | list[str] = AGENTS,
    progress: bool = True,
) -> dict:
    known = registered_agents()
    for name in agents:
        if name not in known or not known[name].startswith("policies.htp."):
            htp = sorted(n for n, v in known.items() if v.startswith("policies.htp."))
            raise ValueError(f"mjhot bench htp times HTP variants; {name!r} is not one: choose from {htp}")
    ds = load_dataset(dataset)
    firsts = []
    for e in ds.episodes:
        if all((e.house_size, e.house_seed) != (f.house_size, f.house_seed) for f in firsts):
            firsts.append(e)
    firsts = firsts[:houses]
    # At most this many steps (an episode may end sooner): the bar on stderr, the JSON on stdout.
    with tqdm(total=len(agents) * len(firsts) * steps, unit="step", disable=not progress) as bar:
        rows = {name: _time_agent(name, firsts, steps, seed, bar) for name in agents}
    first = next(iter(rows.values()))
    return {
        "benchmark": "htp",
        "setup": {
            "agents": {name: row.pop("description") for name, row in rows.items()},
            "dataset": dataset,
            "houses": len(firsts),
            "max_steps_per_episode": steps,
            "camera": first.pop("camera"),
        },
        "agents": {name: {k: v for k, v in row.items() if k != "camera"} for name, row in rows.items()},
        "target": {"agent_over_env_median_max": 0.6, "agent_call_median_ms_max": 10.0},
    }


def _time_agent(name: str, episodes: list, steps: int, seed: int, bar) -> dict:
    agent_s: list[float] = []
    env_s: list[float] = []
    stages: dict[str, list[float]] = {}
    played = []
    frames: list[tuple[np.ndarray, np.ndarray]] = []  # every FRAME_EVERY-th observation, for _time_networks
    agent: HTPAgent | None = None
    info = None
    for ep in episodes:
        bar.set_description(f"{name} in {ep.house_size}/{ep.house_seed}")
        env = make_longhot_env(episodes=[ep])
        agent = make_agent(name, {"seed": seed})
        assert isinstance(agent, HTPAgent), f"{name} is not an HTPAgent"
        agent.profile = {}
        env.task.set_next_episode(ep)
        ts = env.reset()
        info = env.task.env_info()
        agent.configure(info)
        agent.reset()
        n = 0
        try:
            while not ts.last() and n < steps:
                if n % FRAME_EVERY == 0:
                    frames.append((np.array(ts.observation["robot/rgb"]), np.array(ts.observation["robot/depth"])))
                t0 = time.perf_counter()
                action = agent(ts)
                t1 = time.perf_counter()
                ts = env.step(action)
                t2 = time.perf_counter()
                agent_s.append(t1 - t0)
                env_s.append(t2 - t1)
                n += 1
                bar.update()
            m = env.task.episode_metrics()
        finally:
            env.close()
        bar.update(steps - n)  # an episode that ended early: the bar counts the steps it did not need
        for k, v in agent.profile.items():
            stages.setdefault(k, []).extend(v)
        played.append(
            {
                "episode_id": ep.episode_id,
                "house": f"{ep.house_size}/{ep.house_seed}",
                "steps": n,
                "progress": m.progress,
                "nodes": agent.graph.num_nodes if agent.graph else 0,
                "explored_box_cells": _box_cells(agent),
                "agent_ms": _ms(agent_s[-n:]),
            }
        )
    assert agent is not None and info is not None
    cfg = agent.config
    networks = _time_networks(_frame_networks(agent), frames)
    floor = sum(v["median"] for v in networks.values()) / 1e3 if networks else 0.0
    return {
        "description": f"{type(agent).__name__}: scorer {_slot(cfg.scorer)}, closeness {_slot(cfg.closeness)}, "
        f"encoder {_slot(cfg.encoder)}, object_nav {_slot(cfg.object_nav)}, planner {_slot(cfg.planner)}",
        "camera": f"{info.camera.width}x{info.camera.height}, {info.camera.fovy:g} deg",
        "agent_call_ms": _ms(agent_s),
        "env_step_ms": _ms(env_s),
        "agent_over_env_median": round(float(np.median(agent_s) / np.median(env_s)), 3),
        "stages_ms": {k: _ms(v) for k, v in stages.items()},
        "networks_ms": networks,
        "networks_floor_ms": round(floor * 1e3, 3),
        "networks_floor_over_env": round(float(floor / np.median(env_s)), 3),
        "episodes": played,
    }


FRAME_EVERY = 10  # the networks are timed on every 10th frame of a variant's run


def _frame_networks(agent) -> dict:
    """The networks ``agent`` runs on every frame, by checkpoint name, each as (`FrameModel`, its forward):
    F_O (a learned closeness source), the exploration CNN (a CNN scorer) and F_A (an auto-encoder encoder, run
    only for a scorer that reads node features, as `HTPAgent.step` does)."""
    found = {}
    for module, forward in (
        (agent.closeness_source, "forward"),
        (agent.scorer, "forward"),
        (agent.encoder, "encode" if getattr(agent.scorer, "reads_features", False) else None),
    ):
        net = getattr(module, "net", None)
        if forward and isinstance(net, FrameModel):
            found[net.name] = (net, getattr(net.model, forward))
    return found


def _time_networks(networks: dict, frames: list[tuple[np.ndarray, np.ndarray]]) -> dict[str, dict[str, float]]:
    """Per frame: the input (resize and scaling, once per resolution, as the agent's modules share it) and
    each network's forward pass on it, one thread, as `FrameModel` runs them (`frame_tensor`)."""
    if not networks:
        return {}
    import torch

    samples: dict[str, list[float]] = {"input": [], **{name: [] for name in networks}}
    with torch.inference_mode():
        for rgb, depth in frames:
            inputs, prep = {}, 0.0
            for net, _ in networks.values():
                if net.resolution not in inputs:
                    t0 = time.perf_counter()
                    inputs[net.resolution] = frame_tensor(rgb, depth, net.resolution)
                    prep += time.perf_counter() - t0
            samples["input"].append(prep)
            for name, (net, forward) in networks.items():
                t0 = time.perf_counter()
                forward(inputs[net.resolution])
                samples[name].append(time.perf_counter() - t0)
    return {name: _ms(v) for name, v in samples.items()}


def _slot(spec) -> str:
    return spec if isinstance(spec, str) else str(spec["name"])


def _box_cells(agent) -> int:
    b = agent.map.explored_box
    return 0 if b is None else int((b[2] - b[0]) * (b[3] - b[1]))


if __name__ == "__main__":
    from mjhot.bench.common import machine_info

    print(json.dumps({**machine_info(), **run_benchmark()}, indent=1))
