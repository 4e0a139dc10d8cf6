"""`mjhot train nomap | oraclemap-occ | oraclemap-occobj | oraclemap-waypoints`: the paper's learned baselines
(`policies.learned.baselines`) trained with sb3-contrib's RecurrentPPO on Long-HOT episodes of a train-split
dataset, at the default level: `FlatTrainer`, an `SB3Trainer`, and a subclass a baseline.

Environments: ``--workers`` envs in one subprocess a core (`policies.learned.training.sb3.vec_env`; spawn, one
torch thread each), each playing its own houses of ``--train`` one after another (a new house costs an MJCF
compile), episodes cut at ``--max-steps``.
Val: the first episode of each of ``--val-episodes`` houses of ``--val`` (val split, spread from small to
large), actions sampled with a seeded generator, the LSTM state carried through the episode, the same step
limit; success, progress and SPL every ``--eval-every`` steps and at the end. The run folder
(`policies.learned.training.sb3`: settings, checkpoint, train and val curves, minutes per invocation,
TensorBoard) resumes when the command is rerun; a larger ``--steps`` continues.

The CPU default is sized for one working session on 2 cores and sits far below the paper's budget (about
40M steps, 24 simulators): the step budget goes on every card and table row. `GPU_SETTINGS` is the
full-scale run for a GPU machine with many CPU cores.
"""

from __future__ import annotations

import argparse
import json
import shlex
import time
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any, ClassVar

import numpy as np

from mjhot.bench.common import code_version
from mjhot.episodes.dataset import load_dataset
from policies.learned.baselines.specs import baseline
from policies.learned.cards import CURVE_BASELINES, code_text, plot_curves, refresh_baselines_curve
from policies.learned.safe import read_torch
from policies.learned.training import base
from policies.learned.training.base import Trainer, card_machine, jsonl, spread_episodes
from policies.learned.training.sb3 import EnvFactory, SB3Trainer, house_shards, shipped_actor
from policies.learned.training.sb3 import make_model as sb3_model
from policies.learned.training.sb3 import vec_env as sb3_vec_env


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
    t_k: int = 8  # OracleMap-Waypoints: environment steps per waypoint (`policies.learned.baselines.waypoints`)
    seed: int = 0
    device: str = "cpu"
    checkpoint_every: int = 10_000
    eval_every: int = 25_000

    RESUMABLE = ("steps", "device", "checkpoint_every", "eval_every", "val_episodes")

    def __post_init__(self) -> None:
        base.check_types(self)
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
    ds = load_dataset(name)
    if ds.split != split:
        raise ValueError(f"{name} is a {ds.split}-split dataset; the flat baselines {split} on {split} houses only")
    base.check_houses(ds, split, f"the flat baselines' {split} set")
    return ds


def make_env(settings: FlatTrainSettings, dataset, seed: int):
    from policies.learned.baselines.flat import make_baseline_env

    if settings.baseline == "oraclemap-waypoints":
        from policies.learned.baselines.waypoints import WaypointEnv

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
    ds = _dataset(settings.train, "train")
    shards = house_shards(ds.episodes, settings.workers, settings.seed)
    factories = [
        EnvFactory(make_env, settings, replace(ds, episodes=shard), settings.seed * 1000 + i)
        for i, shard in enumerate(shards)
    ]
    return sb3_vec_env(factories)


def make_model(env, settings: FlatTrainSettings, tensorboard_log: str | None = None):
    """A fresh RecurrentPPO over the baseline's encoder with ``settings``' hyper-parameters."""
    from sb3_contrib import RecurrentPPO

    from policies.learned.networks.flat import policy_kwargs

    kwargs = policy_kwargs(settings.lstm_hidden)
    return sb3_model(RecurrentPPO, "MultiInputLstmPolicy", env, settings, tensorboard_log, policy_kwargs=kwargs)


def val_episodes(settings: FlatTrainSettings) -> list:
    """The first episode of ``settings.val_episodes`` val houses spread over every size class."""
    _dataset(settings.val, "val")
    return spread_episodes(settings.val, settings.val_episodes, 1)


def evaluate_model(model, episodes: list, settings: FlatTrainSettings) -> dict:
    """Success, progress, SPL and steps of ``model`` (RecurrentPPO) on each of ``episodes`` once: actions
    sampled from the policy with a generator seeded by ``settings.seed`` (as `FlatAgent` evaluates), the LSTM
    state carried from step to step, ``settings.max_steps`` steps at most."""
    from policies.learned.networks.actors import recurrent_step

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


SAMPLED = "actions sampled from a generator seeded by the run's seed"
ARGMAX = "the most probable action"  # what cards exported before the baselines sampled measured


class FlatTrainer(SB3Trainer):
    """A flat baseline trained with RecurrentPPO (module docstring); a subclass names the baseline (``name``,
    the settings' fixed ``baseline``). ``--remeasure`` measures a shipped checkpoint again (`remeasure`)."""

    Settings = FlatTrainSettings
    RESUMABLE = FlatTrainSettings.RESUMABLE
    BY_NAME: ClassVar[dict[str, type[FlatTrainer]]] = {}  # the baselines' trainers, by name

    def __init_subclass__(cls, **kwargs: Any) -> None:
        super().__init_subclass__(**kwargs)
        FlatTrainer.BY_NAME[cls.name] = cls

    @classmethod
    def fixed(cls) -> dict[str, Any]:
        return {"baseline": cls.name}

    @classmethod
    def defaults(cls) -> FlatTrainSettings:
        return replace(CPU_DEFAULTS, baseline=cls.name, steps=DEFAULT_STEPS.get(cls.name, CPU_DEFAULTS.steps))

    @classmethod
    def trainer_of(cls, settings: FlatTrainSettings) -> type[Trainer]:
        return FlatTrainer.BY_NAME[settings.baseline]

    def algorithm(self) -> type:
        from sb3_contrib import RecurrentPPO

        return RecurrentPPO

    def inputs(self) -> dict[str, Any]:
        s = self.settings
        return {"dataset train": base.dataset_sha(s.train), "dataset val": base.dataset_sha(s.val)}

    def prepare(self) -> None:
        self.val_eps = val_episodes(self.settings)
        train = _dataset(self.settings.train, "train")
        given = f"--train {train.name} --val {self.settings.val}"
        base.check_disjoint(base.houses_of(train.episodes), base.houses_of(self.val_eps), given)

    def vec_env(self):
        return vec_env(self.settings)

    def new_model(self, env):
        return make_model(env, self.settings, tensorboard_log=str(self.tb_dir))

    bare_model = new_model

    def actor_spec(self, model) -> tuple[type, dict[str, Any]]:
        from policies.learned.baselines.specs import OCCUPANCY
        from policies.learned.networks.actors import FlatActor

        space = model.observation_space
        return FlatActor, {
            "baseline": self.settings.baseline,
            "k": int(space["goal_state"].shape[0]),
            "resolution": int(space["robot/rgb"].shape[-1]) if "robot/rgb" in space.spaces else 0,
            "cells": int(space[OCCUPANCY].shape[-1]) if OCCUPANCY in space.spaces else 64,
            "lstm_hidden": self.settings.lstm_hidden,
        }

    def evaluate(self, model) -> dict:
        return evaluate_model(model, self.val_eps, self.settings)

    def counts(self) -> dict:
        return {"val_episodes": len(self.val_eps)}

    def shippable(self, command: str) -> dict:
        """The policy alone (`FlatActor`, float16, no optimiser state), its shipped weights evaluated again on
        the run's val episodes (actions sampled, as the agent acts) for its card."""
        import torch

        from policies.learned.networks.actors import recurrent_step
        from policies.learned.store import pack

        out, run = self.out, self.settings
        model = self.finished_model()
        space = model.observation_space
        cls, kwargs = self.actor_spec(model)
        actor, shipped = shipped_actor(cls, kwargs, model)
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
        card = self.policy_card(
            command,
            model,
            actor,
            round(float(np.median(times[5:])) * 1e3, 3),
            jsonl(out / "runs.jsonl"),
            val_shipped=shipped_val,
            val_curve=val,
            train_curve=curve,
            val_houses=[f"{e.house_size} {e.house_seed}" for e in val_eps],
            val_actions=SAMPLED,  # of every row (the cards before measured the argmax: see remeasure)
        )
        return pack(run.baseline, actor, kwargs, card)

    @classmethod
    def remeasure(cls, command: str, card_path: Path | None, checkpoint: str | Path | None = None) -> Path:
        """Measure a shipped checkpoint's val figures again as its agent acts (actions sampled from the run's
        seeded generator), with no run folder: the cards exported before the flat baselines sampled measured the
        most probable action. The card's ``val_shipped`` row is replaced and says how it was measured
        (``val_shipped_actions``, ``remeasured``: the command, machine and code); the run's own rows (its float32
        weights, the learning curve) keep the rule they were measured with. The weights are written back
        unchanged, tensor for tensor; only the card in the file changes."""
        from policies.learned.store import load, resolve, save

        name = cls.name
        path = resolve(name, checkpoint)
        actor, card = load(name, path)
        if card.get("settings", {}).get("baseline") != name:
            raise ValueError(
                f"{path}'s card names no {name} training run: export it from one with `mjhot train {name} --export`"
            )
        run = FlatTrainSettings(**card["settings"])
        val_eps = val_episodes(run)
        houses = [f"{e.house_size} {e.house_seed}" for e in val_eps]
        if houses != card["val_houses"]:
            raise ValueError(
                f"{path}'s card was measured on val houses {card['val_houses']}, {run.val} now gives {houses}: "
                f"the val set changed since; retrain and export with `mjhot train {name} --export`"
            )
        packed = read_torch(path, f"export it again with `mjhot train {name} --export`")  # checked by load above
        card.setdefault("val_actions", ARGMAX)  # the rule of the run's rows (absent on cards that predate it)
        card["val_shipped"] = {"steps": int(card["steps"]), **evaluate_model(actor, val_eps, run)}
        card["val_shipped_actions"] = SAMPLED
        version = code_version()
        card["remeasured"] = {
            "command": command,
            **card_machine(),
            **{k: version[k] for k in ("commit", "dirty", "code_id")},
        }
        save(path, {**packed, "card": card})
        if card_path is not None:
            cls(run).write_card(card, path, Path(card_path))
        return path

    def record_keys(self, card: dict) -> tuple[str, ...]:
        keys = ("command", "steps", "parameters", "cpu_inference_ms", "minutes", "val", "val_shipped", "val_curve")
        again = tuple(k for k in ("val_actions", "val_shipped_actions", "remeasured") if k in card)
        return (*keys, *again, "settings")

    @classmethod
    def build_parser(cls) -> argparse.ArgumentParser:
        p = super().build_parser()
        p.add_argument(
            "--remeasure",
            action="store_true",
            help="train nothing: measure the shipped checkpoint (or --checkpoint) on its card's val episodes again, "
            "actions sampled as the agent acts, and rewrite its card (the weights stay as they are)",
        )
        return p

    @classmethod
    def command(cls, args: argparse.Namespace, argv: list[str]) -> dict:
        if not args.remeasure:
            return super().command(args, argv)
        if args.checkpoint is not None and args.card == f"docs/models/{cls.name}.md":
            raise SystemExit(
                f"--remeasure --checkpoint {args.checkpoint}: name its card with --card (default: the shipped card)"
            )
        path = cls.remeasure(shlex.join(["mjhot", "train", cls.name, *argv]), Path(args.card), args.checkpoint)
        card = json.loads(Path(args.card).with_suffix(".json").read_text())
        return {"remeasured": str(path), "card": args.card, "val_shipped": card["val_shipped"]}

    def write_card(self, card: dict, checkpoint: Path, path: Path) -> None:
        super().write_card(card, checkpoint, path)
        if self.name in CURVE_BASELINES:  # the figure that shows this card beside the other: current with it
            refresh_baselines_curve(Path(path).parent)

    def card_lines(self, card: dict, checkpoint: Path, curve: Path) -> list[str]:
        """The card of a flat baseline (NoMap, OracleMap), its learning curve beside it."""
        s, code, runs = card["settings"], card.get("code", {}), card.get("runs", [])
        spec = baseline(s["baseline"])
        train, val = card["train_curve"], card["val_curve"]
        series, xs = {}, {}
        if train:
            series["train return (last 100 episodes)"] = [r["return"] for r in train]
            series["train success (last 100 episodes)"] = [r["success"] for r in train]
            xs["train return (last 100 episodes)"] = xs["train success (last 100 episodes)"] = [
                r["steps"] for r in train
            ]
        series["val progress"] = [r["progress"] for r in val]
        series["val success"] = [r["success"] for r in val]
        xs["val progress"] = xs["val success"] = [r["steps"] for r in val]
        maps = " + ".join(m.split("/")[-1] for m in spec.maps) or "none"
        # How val was measured: one rule for every row, or (a card measured again by `mjhot train <baseline>
        # --remeasure`, FlatTrainer.remeasure) the run's rule for its rows and the shipped weights' own.
        run_rule = card.get("val_actions", "the most probable action")
        shipped_rule = card.get("val_shipped_actions", run_rule)
        val_rule, run_tag, shipped_tag = run_rule, "", ""
        if shipped_rule != run_rule:
            again = card.get("remeasured", {})
            val_rule = (
                f"the run's rows with {run_rule}; the shipped weights' row with {shipped_rule}, measured again by "
                f"`{again.get('command', '?')}` ({again.get('when', '?')}, code {str(again.get('commit'))[:7]})"
            )
            run_tag, shipped_tag = f", {run_rule}", f", {shipped_rule.split(' from ')[0]}"
        if spec.images:
            inputs = (
                f"{s['resolution']} x {s['resolution']} px RGB-D (the paper: 256 x 256), hand and goal state, previous "
                f"action; ground-truth maps: {maps}"
            )
            count, unit = "env steps", "env steps"
        else:  # OracleMap-Waypoints (policies.learned.baselines.waypoints)
            inputs = (
                f"ground-truth maps {maps}, hand and goal state (no images); actions: 100 waypoint bins x "
                f"{{PICKUP, DROP}}, each driven for at most t_k = {s['t_k']} env steps"
            )
            count, unit = "waypoints", f"waypoints (at most {s['t_k']} env steps each)"
        plot_curves(series, curve, xs=xs, x_label=f"{count} 0 .. {card['steps']:,}")
        lines = [
            *self.card_header(
                f"The {spec.label} baseline (`mjhot evaluate --agent {spec.name}`)",
                card,
                checkpoint,
                "float16, the policy alone",
            ),
            f"- CPU inference: {card['cpu_inference_ms']} ms per step (one thread, batch 1, LSTM state carried)",
            f"- Inputs: {inputs}",
            f"- Training: sb3-contrib RecurrentPPO (LSTM {s['lstm_hidden']}), **{card['steps']:,} {unit}** (the "
            f"paper: about 40M env steps), {s['workers']} workers x {s['n_steps']} steps a rollout, "
            f"mini-batch {s['batch']}, "
            f"{s['epochs']} epochs an update, lr {s['lr']}, gamma {s['gamma']}, entropy {s['ent_coef']}; "
            f"{card['minutes']} minutes over {len(runs)} invocation(s) on "
            f"{', '.join(sorted({r['device'] for r in runs})) or '?'}",
            f"- Train episodes: `{s['train']}` (train split, default level), each cut at {s['max_steps']} steps "
            "(the benchmark's T is 2,500)",
            f"- Val episodes: the first episode of each of {len(card['val_houses'])} houses of `{s['val']}` "
            f"({', '.join(card['val_houses'])}), {val_rule}, cut at {s['max_steps']} steps",
            f"- Machine: {card.get('machine', {}).get('machine')}; code: {code_text(code)}",
            "",
            "## Quality on val",
            "",
            f"| policy | {count} | val episodes | success | progress | SPL | share of targets picked "
            "| mean env steps |",
            "|---|---|---|---|---|---|---|---|",
            *[
                f"| {who} | {r['steps']:,} | {r['episodes']} | {r['success']:.3f} | {r['progress']:.3f} "
                f"| {r['spl']:.3f} | {r['picked']:.2f} | {r['mean_steps']:.1f} |"
                for who, r in (
                    (f"the run's float32 weights (the curve below){run_tag}", card["val"]),
                    (f"the shipped float16 weights{shipped_tag}", card["val_shipped"]),
                )
            ],
            "",
            "## Learning curve",
            "",
            f"![learning curve]({curve.name})",
            "",
            f"| {count} | val success | val progress | val SPL |",
            "|---|---|---|---|",
            *[f"| {r['steps']:,} | {r['success']:.3f} | {r['progress']:.3f} | {r['spl']:.3f} |" for r in val],
        ]
        return lines


def _trainer(cls_name: str, name: str, description: str) -> type[FlatTrainer]:
    """The trainer of flat baseline ``name``: a `FlatTrainer` subclass that names it (registered in
    `FlatTrainer.BY_NAME` as it is made)."""
    doc = f"`mjhot train {name}`: {description}."
    return type(
        cls_name, (FlatTrainer,), {"name": name, "description": description, "__doc__": doc, "__module__": __name__}
    )


NoMapTrainer = _trainer(
    "NoMapTrainer", "nomap", "the NoMap baseline (appendix B.1): RGB-D, hand and goal state, RecurrentPPO"
)
OracleMapOccTrainer = _trainer(
    "OracleMapOccTrainer",
    "oraclemap-occ",
    "the OracleMap (Occ) baseline (B.2): NoMap and the ground-truth occupancy map",
)
OracleMapOccObjTrainer = _trainer(
    "OracleMapOccObjTrainer",
    "oraclemap-occobj",
    "the OracleMap (Occ+Obj) baseline (B.2): NoMap and the ground-truth occupancy and object maps",
)
OracleMapWaypointsTrainer = _trainer(
    "OracleMapWaypointsTrainer",
    "oraclemap-waypoints",
    "the OracleMap-Waypoints baseline (B.2): the maps, hand and goal state; waypoint actions",
)
