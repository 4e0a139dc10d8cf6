"""`mjhot bench task`: episode sampling rate, geodesic field time, Long-HOT env steps beside raw MuJoCo,
reset times (same house, new house), and evaluation throughput with parallel workers."""

from __future__ import annotations

import tempfile
import time

import numpy as np

from mjhot.bench.common import machine_info, median_ms
from mjhot.bench.world import steps_against_raw
from mjhot.env import make_longhot_env
from mjhot.episodes.dataset import load_dataset
from mjhot.episodes.levels import LEVELS
from mjhot.episodes.sampling import sample_episode
from mjhot.evaluate import evaluate
from mjhot.geodesic import GeodesicCache, distance_field
from mjhot.house import generate_house


def bench_sampling(repeats: int) -> dict:
    out = {}
    for size, level in (("medium", "default"), ("large", "default"), ("large", "harder")):
        house = generate_house(2_000_000, size)
        cache = GeodesicCache(house.grid, house.reachable)
        rng = np.random.default_rng(0)
        t0 = time.perf_counter()
        for j in range(repeats):
            sample_episode(house, LEVELS[level], 4, rng, f"b{j}", cache)
        dt = (time.perf_counter() - t0) / repeats
        out[f"{size}_{level}"] = {
            "episodes_per_s": round(1 / dt, 2),
            "ms_per_episode": round(dt * 1e3, 1),
            "fields_computed": cache.computed,
        }
    return out


def bench_geodesic(repeats: int) -> dict:
    house = generate_house(2_000_000, "large")
    pts = house.sample_reachable(np.random.default_rng(0), repeats)
    times = []
    for p in pts:
        t0 = time.perf_counter()
        distance_field(house.grid, house.reachable, tuple(p))
        times.append(time.perf_counter() - t0)
    return {
        "large_field_ms": median_ms(times),
        "grid_cells": int(house.grid.data.size),
        "footprint_m": list(house.footprint),
    }


def bench_task_env(steps: int, seed: int = 0) -> dict:
    """Long-HOT on the first house of ``large_default``: ``steps`` moves against bare MuJoCo (``steps_256``:
    per move kind, the medians of env and raw, the per-move ratio's median, quartiles and 95% interval, as
    `mjhot.bench.world.steps_against_raw` reports them), then reset and first-step times."""
    ds = load_dataset("large_default")
    first = ds.episodes[0]
    same = [e for e in ds.episodes if (e.house_size, e.house_seed) == (first.house_size, first.house_seed)]
    env = make_longhot_env(episodes=same)
    env.reset()
    try:
        # Interleaved with bare MuJoCo, medians with their spread: see `steps_against_raw`.
        out, _, raw = steps_against_raw(env, 256, steps, seed)
    except BaseException:
        env.close()
        raise
    try:
        resets = []
        for i in range(10):  # distinct episodes, so every reset renders a new first frame
            env.task.set_next_episode(same[i % len(same)])
            t0 = time.perf_counter()
            env.reset()
            resets.append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        env.step(0)  # the first step computes the episode's geodesic fields for the shaping rewards
        first_step = time.perf_counter() - t0
    finally:
        env.close()
        raw.close()  # after the env: see steps_against_raw
    other = next(e for e in ds.episodes if e.house_seed != first.house_seed)
    switching = make_longhot_env(episodes=[first, other])
    switching.set_next_episode(first)
    switching.reset()
    switching.set_next_episode(other)
    t0 = time.perf_counter()
    switching.reset()
    new_house = time.perf_counter() - t0
    switching.close()
    return {
        "steps_256": out,
        "reset_same_house_ms": median_ms(resets),
        "first_step_with_shaping_ms": round(first_step * 1e3, 1),
        "reset_new_large_house_ms": round(new_house * 1e3, 1),
    }


def bench_evaluation(episodes: int, workers: int) -> dict:
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        summary = evaluate("oracle", "standard", tmp, episodes=episodes, workers=workers, progress=False)
        wall = time.perf_counter() - t0
    return {
        "agent": "oracle",
        "dataset": "standard",
        "episodes": episodes,
        "workers": workers,
        "wall_s": round(wall, 1),
        "episodes_per_hour": round(episodes / wall * 3600),
        "mean_steps": round(summary["mean_steps"], 1),
        "%Success": summary["%Success"],
    }


def run_task_benchmark(repeats: int = 5, steps: int = 1000, eval_episodes: int = 10, workers: int = 2) -> dict:
    result = {"benchmark": "task", **machine_info(), "repeats": repeats}
    result["sampling"] = bench_sampling(repeats)
    result["geodesic"] = bench_geodesic(repeats)
    result["env_large"] = bench_task_env(steps)
    result["evaluation"] = bench_evaluation(eval_episodes, workers)
    env = result["env_large"]
    result["targets"] = {
        "geodesic_field_large_ms<=100": result["geodesic"]["large_field_ms"] <= 100,
        "reset_same_house_ms<=50": env["reset_same_house_ms"] <= 50,
        "reset_new_house_ms<=2000": env["reset_new_large_house_ms"] <= 2000,
        "env_step_ratio<=1.3": all(env["steps_256"][k]["ratio"] <= 1.3 for k in ("forward", "turn")),
    }
    return result
