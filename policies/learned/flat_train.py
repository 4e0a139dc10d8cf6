"""`mjhot train nomap | oraclemap-occ | oraclemap-occobj | oraclemap-waypoints`: the paper's learned baselines
(`policies.learned.baselines`, `policies.learned.waypoints`) trained with sb3-contrib's RecurrentPPO on
Long-HOT episodes of a train-split dataset, at the default level.

Environments: ``--workers`` envs in one subprocess a core (`sb3_run.vec_env`; spawn, one torch thread each),
each playing its own houses of ``--train`` one after another (a new house costs an MJCF compile), episodes
cut at ``--max-steps``.
Val: the first episode of each of ``--val-episodes`` houses of ``--val`` (val split, spread from small to
large), actions sampled with a seeded generator, the LSTM state carried through the episode, the same step
limit; success, progress and SPL every ``--eval-every`` steps and at the end. The run folder
(`policies.learned.sb3_run`: settings, checkpoint, train and val curves, minutes per invocation, TensorBoard)
resumes when the command is rerun; a larger ``--steps`` continues.

The CPU default is sized for one working session on 2 cores and sits far below the paper's budget (about
40M steps, 24 simulators): the step budget goes on every card and table row. `GPU_SETTINGS` is the
full-scale run for a GPU machine with many CPU cores.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from dataclasses import asdict, dataclass, fields, replace
from pathlib import Path

import numpy as np

from policies.learned.sb3_run import CHECKPOINT, EnvFactory, append_val, jsonl, last_val, open_run


@dataclass(frozen=True)
class FlatTrainSettings:
    baseline: str = "nomap"
    steps: int = 100_000  # environment steps in all (OracleMap-Waypoints: waypoints, see DEFAULT_STEPS)
    train: str = "train_mini"
    val: str = "val_mini"
    val_episodes: int = 6  # val houses (the first episode of each)
    resolution: int = 64  # camera width = height (px); the paper: 256
    max_steps: int = 500  # Long-HOT's step limit while training and validating (the benchmark's T: 2,500)
    workers: int = 4
    n_steps: int = 128  # rollout length per worker
    batch: int = 128
    epochs: int = 2
    lr: float = 2.5e-4
    gamma: float = 0.99
    ent_coef: float = 0.01
    lstm_hidden: int = 256
    t_k: int = 8  # OracleMap-Waypoints: environment steps per waypoint (`policies.learned.waypoints`)
    seed: int = 0
    device: str = "cpu"
    checkpoint_every: int = 10_000
    eval_every: int = 25_000

    RESUMABLE = ("steps", "device", "checkpoint_every", "eval_every", "val_episodes")

    def __post_init__(self) -> None:
        from policies.learned.baselines import baseline

        baseline(self.baseline)
        for name in ("steps", "val_episodes", "max_steps", "workers", "n_steps", "batch", "epochs", "lstm_hidden"):
            if int(getattr(self, name)) < 1:
                raise ValueError(f"{name} must be a positive integer, got {getattr(self, name)!r}")
        if self.resolution < 36:
            raise ValueError(f"resolution {self.resolution} px is below 36, the smallest the conv stack (8/4/3) takes")


CPU_DEFAULTS = FlatTrainSettings()
# OracleMap-Waypoints counts its steps in waypoints (up to t_k = 8 environment steps each, most of them all
# 8): 20,000 of them are about 150,000 environment steps (no images to render, no conv over RGB-D) and take
# about as long here as the others' 100,000.
DEFAULT_STEPS = {"oraclemap-waypoints": 20_000}
# The paper's scale (section 5, appendix B: ~40M steps, 24 simulators, 256 x 256 RGB-D, T = 2,500).
GPU_SETTINGS = replace(
    CPU_DEFAULTS,
    steps=40_000_000,
    workers=24,
    resolution=256,
    max_steps=2500,
    batch=24 * 128 // 4,
    device="cuda",
    checkpoint_every=500_000,
    eval_every=1_000_000,
    val_episodes=18,
)


def _dataset(name: str, split: str):
    from mjhot.episodes.dataset import load_dataset

    ds = load_dataset(name)
    if ds.split != split:
        raise ValueError(f"{name} is a {ds.split}-split dataset; the flat baselines {split} on {split} houses only")
    return ds


def make_env(settings: FlatTrainSettings, dataset, seed: int):
    from policies.learned.baselines import make_baseline_env

    if settings.baseline == "oraclemap-waypoints":
        from policies.learned.waypoints import WaypointEnv

        return WaypointEnv(dataset, seed=seed, order="sequential", t_k=settings.t_k, max_steps=settings.max_steps)
    return make_baseline_env(
        settings.baseline,
        dataset,
        resolution=settings.resolution,
        seed=seed,
        order="sequential",
        max_steps=settings.max_steps,
    )


def vec_env(settings: FlatTrainSettings):
    from policies.learned import sb3_run

    ds = _dataset(settings.train, "train")
    shards = sb3_run.house_shards(ds.episodes, settings.workers, settings.seed)
    factories = [
        EnvFactory(make_env, settings, replace(ds, episodes=shard), settings.seed * 1000 + i)
        for i, shard in enumerate(shards)
    ]
    return sb3_run.vec_env(factories)


def make_model(env, settings: FlatTrainSettings, tensorboard_log: str | None = None):
    """A fresh RecurrentPPO over the baseline's encoder with ``settings``' hyper-parameters."""
    from sb3_contrib import RecurrentPPO

    from policies.learned.baselines import policy_kwargs
    from policies.learned.sb3_run import make_model as sb3_model

    kwargs = policy_kwargs(settings.lstm_hidden)
    return sb3_model(RecurrentPPO, "MultiInputLstmPolicy", env, settings, tensorboard_log, policy_kwargs=kwargs)


def val_episodes(settings: FlatTrainSettings) -> list:
    """The first episode of ``settings.val_episodes`` val houses spread over every size class."""
    from policies.learned.sb3_run import val_episodes as spread

    _dataset(settings.val, "val")
    return spread(settings.val, settings.val_episodes, 1)


def evaluate_model(model, episodes: list, settings: FlatTrainSettings) -> dict:
    """Success, progress, SPL and steps of ``model`` (RecurrentPPO) on each of ``episodes`` once: actions
    sampled from the policy with a generator seeded by ``settings.seed`` (as `FlatAgent` evaluates), the LSTM
    state carried from step to step, ``settings.max_steps`` steps at most."""
    from mjhot.episodes.dataset import load_dataset
    from policies.learned.models import recurrent_step

    ds = replace(load_dataset(settings.val), episodes=list(episodes))
    env = make_env(settings, ds, seed=settings.seed)
    rows, rng = [], np.random.default_rng(settings.seed)
    try:
        for _ in episodes:  # sequential order: each reset starts the next one
            obs, _ = env.reset()
            state, start, done = None, np.ones((1,), dtype=bool), False
            while not done:
                action, state = recurrent_step(model.policy, obs, state, start, rng)
                obs, _, terminated, truncated, _ = env.step(action)
                start[:] = False
                done = terminated or truncated
            rows.append(env.unwrapped.dm_env.task.episode_metrics())
    finally:
        env.close()
    return {
        "episodes": len(rows),
        "success": float(np.mean([r.success for r in rows])),
        "progress": float(np.mean([r.progress for r in rows])),
        "spl": float(np.mean([r.spl for r in rows])),
        "picked": float(np.mean([r.picked for r in rows])),
        "mean_steps": float(np.mean([r.steps for r in rows])),
    }


def train(
    settings: FlatTrainSettings, out: str | Path, fresh: bool = False, max_minutes: float = 85.0, progress=True
) -> dict:
    """Train (or resume) into ``out``; returns a summary (see the module docstring)."""
    from sb3_contrib import RecurrentPPO

    from policies.learned import sb3_run

    out = open_run(out, settings, settings.baseline, fresh)
    t0 = time.monotonic()
    val_eps = val_episodes(settings)

    def validate(model, logger) -> dict:
        return append_val(out, model.num_timesteps, evaluate_model(model, val_eps, settings), logger)

    env = vec_env(settings)
    try:
        if (out / CHECKPOINT).exists() and not fresh:
            model = RecurrentPPO.load(out / CHECKPOINT, env=env, device=settings.device)
        else:
            model = make_model(env, settings, tensorboard_log=str(out / "tb"))
        start, finished = sb3_run.learn(
            model, settings, out, f"train {settings.baseline}", validate, max_minutes, progress, t0
        )
    finally:
        env.close()
    return {
        "module": settings.baseline,
        "finished": finished,
        "steps": int(model.num_timesteps),
        "steps_this_run": int(model.num_timesteps) - start,
        "minutes_this_run": jsonl(out / "runs.jsonl")[-1]["minutes"] if int(model.num_timesteps) > start else 0.0,
        "val_episodes": len(val_eps),
        "val": last_val(out),
        "checkpoint": str(out / CHECKPOINT),
    }


def export(out: str | Path, command: str, card_path: Path | None, dest: Path | None = None) -> Path:
    """Ship the finished run in ``out``: the policy alone (`FlatActor`, float16, no optimiser state) into the
    package (or to ``dest``), with its card (markdown, learning-curve PNG and JSON beside it). The shipped
    weights are evaluated again on the run's val episodes (actions sampled, as the agent acts)."""
    import torch
    from sb3_contrib import RecurrentPPO

    from policies.learned import sb3_run, store
    from policies.learned.baselines import OCCUPANCY
    from policies.learned.models import FlatActor, recurrent_step

    out = Path(out)
    settings, model = sb3_run.finished_run(out, RecurrentPPO, "flat-baseline")
    run = FlatTrainSettings(**settings)
    space = model.observation_space
    kwargs = {
        "baseline": run.baseline,
        "k": int(space["goal_state"].shape[0]),
        "resolution": int(space["robot/rgb"].shape[-1]) if "robot/rgb" in space.spaces else 0,
        "cells": int(space[OCCUPANCY].shape[-1]) if OCCUPANCY in space.spaces else 64,
        "lstm_hidden": run.lstm_hidden,
    }
    actor, shipped = sb3_run.shipped_actor(FlatActor, kwargs, model)
    val, curve = jsonl(out / "val.jsonl"), jsonl(out / "train.jsonl")
    val_eps = val_episodes(run)
    shipped_val = {"steps": int(model.num_timesteps), **evaluate_model(shipped, val_eps, run)}
    torch.set_num_threads(1)
    probe = {k: np.zeros(b.shape, b.dtype) for k, b in space.spaces.items()}
    times, state, start, rng = [], None, np.ones((1,), dtype=bool), np.random.default_rng(0)
    for _ in range(30):  # the agent's step (FlatAgent), sampled
        t0 = time.perf_counter()
        _, state = recurrent_step(actor.policy, probe, state, start, rng)
        times.append(time.perf_counter() - t0)
        start[:] = False
    card = {
        "command": command,
        "settings": asdict(run),
        "steps": int(model.num_timesteps),
        "parameters": int(sum(p.numel() for p in actor.parameters())),
        "cpu_inference_ms": round(float(np.median(times[5:])) * 1e3, 3),
        "val": val[-1],
        "val_shipped": shipped_val,
        "val_curve": val,
        "train_curve": curve,
        "val_houses": [f"{e.house_size} {e.house_seed}" for e in val_eps],
        "val_actions": SAMPLED,  # of every row (the cards before measured the argmax: see remeasure)
        "minutes": sb3_run.minutes(out),
        "runs": jsonl(out / "runs.jsonl"),
        "code": sb3_run.runs_code(jsonl(out / "runs.jsonl")),
        "machine": sb3_run.card_machine(),
    }
    dest = store.checkpoint_path(run.baseline) if dest is None else Path(dest)
    store.save(dest, store.pack(run.baseline, actor, kwargs, card))
    if card_path is not None:
        from policies.learned.cards import write_flat_card

        write_flat_card(card, dest, Path(card_path))
    return dest


SAMPLED = "actions sampled from a generator seeded by the run's seed"
ARGMAX = "the most probable action"  # what cards exported before the baselines sampled measured


def remeasure(baseline: str, command: str, card_path: Path | None, checkpoint: str | Path | None = None) -> Path:
    """Measure a shipped checkpoint's val figures again as its agent acts (actions sampled from the run's
    seeded generator), with no run folder: the cards exported before the flat baselines sampled measured the
    most probable action. The card's ``val_shipped`` row is replaced and says how it was measured
    (``val_shipped_actions``, ``remeasured``: the command, machine and code); the run's own rows (its float32
    weights, the learning curve) keep the rule they were measured with. The weights are written back
    unchanged, tensor for tensor; only the card in the file changes."""
    import torch

    from mjhot.bench.common import code_version
    from policies.learned import sb3_run, store

    path = store.resolve(baseline, checkpoint)
    actor, card = store.load(baseline, path)
    if card.get("settings", {}).get("baseline") != baseline:
        raise ValueError(
            f"{path}'s card names no {baseline} training run: export it from one with `mjhot train {baseline} --export`"
        )
    run = FlatTrainSettings(**card["settings"])
    val_eps = val_episodes(run)
    houses = [f"{e.house_size} {e.house_seed}" for e in val_eps]
    if houses != card["val_houses"]:
        raise ValueError(
            f"{path}'s card was measured on val houses {card['val_houses']}, {run.val} now gives {houses}: "
            f"the val set changed since; retrain and export with `mjhot train {baseline} --export`"
        )
    packed = torch.load(path, map_location="cpu", weights_only=True)
    card.setdefault("val_actions", ARGMAX)  # the rule of the run's rows (absent on cards that predate it)
    card["val_shipped"] = {"steps": int(card["steps"]), **evaluate_model(actor, val_eps, run)}
    card["val_shipped_actions"] = SAMPLED
    version = code_version()
    card["remeasured"] = {
        "command": command,
        **sb3_run.card_machine(),
        **{k: version[k] for k in ("commit", "dirty", "code_id")},
    }
    store.save(path, {**packed, "card": card})
    if card_path is not None:
        from policies.learned.cards import write_flat_card

        write_flat_card(card, path, Path(card_path))
    return path


def build_parser(baseline: str = "nomap") -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog=f"mjhot train {baseline}", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    for f in fields(FlatTrainSettings):
        if f.name == "baseline":
            continue
        default = DEFAULT_STEPS.get(baseline, f.default) if f.name == "steps" else f.default
        p.add_argument(f"--{f.name.replace('_', '-')}", type=type(f.default), default=default)
    p.add_argument("--max-minutes", type=float, default=85.0, help="checkpoint and stop after this long")
    p.add_argument("--out", default=None, help="run folder (default runs/train/<baseline>); a rerun resumes")
    p.add_argument("--fresh", action="store_true", help="start over instead of resuming")
    p.add_argument("--export", action="store_true", help="ship the finished policy in the package, with its card")
    p.add_argument("--card", default=f"docs/models/{baseline}.md", help="card path for --export and --remeasure")
    p.add_argument(
        "--remeasure",
        action="store_true",
        help="train nothing: measure the shipped checkpoint (or --checkpoint) on its card's val episodes again, "
        "actions sampled as the agent acts, and rewrite its card (the weights stay as they are)",
    )
    p.add_argument("--checkpoint", default=None, help="for --remeasure: a checkpoint other than the shipped one")
    return p


def main(baseline: str, argv: list[str] | None = None) -> int:
    argv = sys.argv[2:] if argv is None else argv
    args = build_parser(baseline).parse_args(argv)
    if args.remeasure:
        import shlex

        if args.checkpoint is not None and args.card == f"docs/models/{baseline}.md":
            raise SystemExit(
                f"--remeasure --checkpoint {args.checkpoint}: name its card with --card (default: the shipped card)"
            )

        path = remeasure(baseline, shlex.join(["mjhot", "train", baseline, *argv]), Path(args.card), args.checkpoint)
        card = json.loads(Path(args.card).with_suffix(".json").read_text())
        print(json.dumps({"remeasured": str(path), "card": args.card, "val_shipped": card["val_shipped"]}, indent=2))
        return 0
    values = {k: v for k, v in vars(args).items() if k in FlatTrainSettings.__dataclass_fields__}
    settings = FlatTrainSettings(baseline=baseline, **values)
    out = args.out or f"runs/train/{baseline}"
    summary = train(settings, out, fresh=args.fresh, max_minutes=args.max_minutes)
    if args.export and summary["finished"]:
        import shlex

        command = shlex.join(["mjhot", "train", baseline, *argv])
        summary["exported"] = str(export(out, command, Path(args.card)))
        summary["card"] = args.card
    print(json.dumps({**summary, "settings": asdict(settings)}, indent=2))
    if not summary["finished"]:
        print("stopped after --max-minutes: run the same command to resume", file=sys.stderr)
    return 0
