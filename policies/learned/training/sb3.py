"""What the stable-baselines3 trainers of `mjhot train` (PPO, RecurrentPPO) share: `SB3Trainer`, whose loop is
SB3's ``model.learn`` with the base's run folder around it, the subprocess env workers (`vec_env`), and the
side work during learning (progress bar, periodic checkpoints and val rows, the time budget, the training curve
once per rollout, torch's threads by phase). `policies.learned.training.objectnav` (PPO) and
`policies.learned.training.flat` (RecurrentPPO) are its subclasses.

Their run folder holds, besides the base's files, ``checkpoint.pt`` (`save_run`: the policy's and its
optimiser's state dicts, SB3's counters and episode window, and how the shipped actor rebuilds the policy; plain
data with a digest, `policies.learned.safe`: SB3's own ``.zip`` holds cloudpickled objects, whose loading could
run code, and is neither written nor read), ``train.jsonl`` (per rollout: steps, mean return, length and
success of SB3's last 100 episodes) and ``val.jsonl`` (one row per evaluation). A resume builds the model
afresh from the settings, as SB3's own load does, and puts the saved state back (`restore_run`).
`SB3Trainer.finished_model` and `shipped_actor` are the first steps of every ``--export``.
"""

from __future__ import annotations

import json
import os
import time
from collections import deque
from collections.abc import Callable
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any, ClassVar

import numpy as np

from policies.learned import safe
from policies.learned.training.base import Trainer, card_machine, cores, jsonl, minutes, runs_code, usable_cores


class EnvFactory:
    """A picklable env constructor for the vectorised env's subprocesses: one torch thread, headless EGL."""

    def __init__(self, make: Callable[..., Any], *args: Any) -> None:
        self.make, self.args = make, args

    def __call__(self):
        os.environ.setdefault("MUJOCO_GL", "egl")
        import torch

        torch.set_num_threads(1)
        return self.make(*self.args)


def vec_env(factories: list[EnvFactory], info_keywords: tuple[str, ...] = ("success",), processes: int | None = None):
    """The envs of ``factories``: in-process for one; else in at most ``processes`` subprocesses (default:
    `usable_cores`), each stepping its group of consecutive envs one after another (`GroupedSubprocVecEnv`,
    groups as even as lock-step wants; ``spawn``: a forked renderer deadlocks). A group pays one round of messages for
    all its envs, where `SubprocVecEnv` (one env a process) pays one an env (docs/design.md, "Training
    throughput")."""
    from stable_baselines3.common.vec_env import DummyVecEnv, VecMonitor

    from policies.learned.training.grouped_vec_env import GroupedSubprocVecEnv

    n = len(factories)
    if n == 1:
        venv = DummyVecEnv(factories)
    else:
        venv = GroupedSubprocVecEnv(factories, processes or usable_cores())
    return VecMonitor(venv, info_keywords=info_keywords)


def house_shards(episodes: list, workers: int, seed: int) -> list[list]:
    """Each worker's episodes: its own houses (round robin), each house's episodes shuffled, one house after
    another (a new house costs an MJCF compile)."""

    def house(e) -> tuple[str, int]:
        return (e.house_size, e.house_seed)

    houses = list(dict.fromkeys(house(e) for e in episodes))
    shards = []
    for i in range(workers):
        mine = set(houses[i::workers]) or set(houses)
        rng = np.random.default_rng([seed, i])
        shard = []
        for key in [h for h in houses if h in mine]:
            group = [e for e in episodes if house(e) == key]
            shard += [group[j] for j in rng.permutation(len(group))]
        shards.append(shard)
    return shards


def make_model(cls, policy: str, env, settings: Any, tensorboard_log: str | None = None, **extra: Any):
    """An SB3 algorithm ``cls`` (PPO, RecurrentPPO) with ``settings``' rollout and optimiser settings."""
    return cls(
        policy,
        env,
        n_steps=settings.n_steps,
        batch_size=settings.batch,
        n_epochs=settings.epochs,
        learning_rate=settings.lr,
        gamma=settings.gamma,
        ent_coef=settings.ent_coef,
        seed=settings.seed,
        device=settings.device,
        tensorboard_log=tensorboard_log,
        verbose=0,
        **extra,
    )


RUN_FORMAT = 1
RUN_KIND = "sb3-run"
LEGACY_CHECKPOINT = "checkpoint.zip"  # SB3's own file, written by runs before `save_run`


def save_run(path: Path, model, actor: tuple[type, dict[str, Any]]) -> None:
    """An SB3 model's training state as plain data (`policies.learned.safe.save`): the policy and its
    optimiser, the step and update counters, the episode window the training curve averages, and the actor
    class and arguments that rebuild the policy without SB3's pickled spaces."""
    import torch

    infos = list(model.ep_info_buffer or [])
    keys = list(infos[0]) if infos else []
    if any(list(e) != keys for e in infos):
        raise ValueError("the episode infos do not share their keys")
    columns = {k: torch.from_numpy(np.asarray([e[k] for e in infos])) for k in keys}
    safe.save(
        path,
        {
            "format": RUN_FORMAT,
            "kind": RUN_KIND,
            "algorithm": type(model).__name__,
            "policy": model.policy.state_dict(),
            "optimizer": model.policy.optimizer.state_dict(),
            "num_timesteps": int(model.num_timesteps),
            "n_updates": int(model._n_updates),
            "episode_infos": {"keys": keys, "columns": columns},
            "successes": [bool(x) for x in (model.ep_success_buffer or [])],
            "actor": {"class": actor[0].__name__, "kwargs": actor[1]},
        },
    )


def read_run(path: str | Path, fix: str = "start the run over with --fresh", map_location: Any = "cpu") -> dict:
    """A checkpoint `save_run` wrote, checked (its digest, its kind); ``fix`` ends every error."""
    saved = safe.load(path, fix, map_location, what="training checkpoint")
    if saved.get("kind") != RUN_KIND or saved.get("format") != RUN_FORMAT:
        got = (saved.get("kind"), saved.get("format"))
        raise safe.CorruptFileError(f"{path} is not a format-{RUN_FORMAT} SB3 training checkpoint (found {got}): {fix}")
    return saved


def restore_run(model, saved: dict) -> None:
    """Put a `read_run` checkpoint's state into ``model``, built afresh from the run's settings (SB3's own load
    rebuilds it so too, seeding it from the settings' seed, and resets the env before learning)."""
    if type(model).__name__ != saved["algorithm"]:
        raise ValueError(f"the checkpoint is a {saved['algorithm']} run's, this run trains a {type(model).__name__}")
    model.policy.load_state_dict(saved["policy"])
    model.policy.optimizer.load_state_dict(saved["optimizer"])
    model.num_timesteps = int(saved["num_timesteps"])
    model._n_updates = int(saved["n_updates"])
    infos, window = saved["episode_infos"], model._stats_window_size
    columns = [infos["columns"][k].numpy() for k in infos["keys"]]
    rows = [dict(zip(infos["keys"], values, strict=True)) for values in zip(*columns, strict=True)]
    model.ep_info_buffer = deque(rows, maxlen=window)
    model.ep_success_buffer = deque(saved["successes"], maxlen=window)


@dataclass
class SavedModel:
    """What an export reads of a finished run (an SB3 model's attributes of the same names): the policy
    (an actor's, float32, eval mode), its spaces, its steps, and the actor it belongs to."""

    actor: Any
    num_timesteps: int

    @property
    def policy(self):
        return self.actor.policy

    @property
    def observation_space(self):
        return self.actor.policy.observation_space

    @property
    def action_space(self):
        return self.actor.policy.action_space


def saved_model(path: str | Path, fix: str = "start the run over with --fresh") -> SavedModel:
    """The policy of a `save_run` checkpoint as its actor rebuilds it (`policies.learned.networks.actors`)."""
    from policies.learned.networks import actors

    saved = read_run(path, fix)
    spec = saved["actor"]
    classes = {"FlatActor": actors.FlatActor, "ObjectNavActor": actors.ObjectNavActor}
    if spec.get("class") not in classes:
        raise safe.CorruptFileError(f"{path} names no actor this code has ({spec.get('class')!r}): {fix}")
    actor = classes[spec["class"]](**spec["kwargs"])
    try:
        actor.policy.load_state_dict(saved["policy"])
    except RuntimeError as e:
        raise ValueError(f"{path} does not fit this code's {spec['class']} ({safe.first_line(e)}): {fix}") from None
    return SavedModel(actor.eval(), int(saved["num_timesteps"]))


def shipped_actor(cls, kwargs: dict[str, Any], model) -> tuple[Any, Any]:
    """The run's policy rebuilt as ``cls(**kwargs)`` (an actor of `policies.learned.networks.actors` with a
    ``policy`` and an ``observation_space``), and a copy with its weights rounded to float16 as the package
    stores them (what the shipped figures are measured on); both in eval mode."""
    actor = cls(**kwargs)
    if actor.observation_space != model.observation_space:
        space = model.observation_space
        raise ValueError(f"the run's observation space {space} is not the one {cls.__name__} rebuilds")
    actor.policy.load_state_dict(model.policy.state_dict())
    shipped = cls(**kwargs)
    rounded = {k: v.half().float() if v.is_floating_point() else v for k, v in actor.state_dict().items()}
    shipped.load_state_dict(rounded)
    return actor.eval(), shipped.eval()


def last_val(out: Path) -> dict | None:
    rows = jsonl(Path(out) / "val.jsonl")
    return rows[-1] if rows else None


def append_val(out: Path, steps: int, figures: dict, logger=None) -> dict:
    """A val row for ``out/val.jsonl`` (and TensorBoard via ``logger``)."""
    if logger is not None:
        for k, v in figures.items():
            if isinstance(v, (int, float)) and k != "episodes":
                logger.record(f"val/{k}", v)
    row = {"steps": int(steps), **figures}
    with open(Path(out) / "val.jsonl", "a") as f:
        f.write(json.dumps(row) + "\n")
    return row


def side_callback(trainer: SB3Trainer, on_checkpoint: Callable[[int], None] = lambda steps: None):
    """Progress bar, a checkpoint every ``checkpoint_every`` steps, `SB3Trainer.validate` every
    ``eval_every`` steps, a stop at the trainer's deadline, and the training curve."""
    from stable_baselines3.common.callbacks import BaseCallback

    settings, out = trainer.settings, trainer.out

    class Side(BaseCallback):
        def _on_training_start(self) -> None:
            self.bar = trainer.progress_bar(settings.steps, self.model.num_timesteps)
            self.last_ckpt = self.last_eval = self.model.num_timesteps

        def _on_step(self) -> bool:
            t = self.model.num_timesteps
            self.bar.update(t - self.bar.n)
            if t - self.last_ckpt >= settings.checkpoint_every:
                trainer.save_model(self.model)
                on_checkpoint(t)
                self.last_ckpt = t
            if t - self.last_eval >= settings.eval_every:
                trainer.validate(self.model, self.logger)
                self.last_eval = t
            return time.monotonic() <= trainer.deadline

        def _on_rollout_end(self) -> None:
            # The training curve: the episodes that ended in the last 100 (SB3's window), once per rollout.
            infos = list(self.model.ep_info_buffer)
            if not infos:
                return
            row = {
                "steps": int(self.model.num_timesteps),
                "return": round(float(np.mean([e["r"] for e in infos])), 4),
                "length": round(float(np.mean([e["l"] for e in infos])), 2),
                "success": round(float(np.mean([e.get("success", 0.0) for e in infos])), 4),
                "episodes": len(infos),
            }
            with open(out / "train.jsonl", "a") as f:
                f.write(json.dumps(row) + "\n")

        def _on_training_end(self) -> None:
            self.bar.close()

    return Side()


def phase_threads(update_threads: int | None = None):
    """A callback giving the learner's process one torch thread while it collects rollouts and
    ``update_threads`` (default: `cores`) for the policy updates, then the count it found.

    While the envs step, the learner only runs the policy's forward pass between their steps, and a second
    OpenMP thread there spins on the cores the env workers need; during an update every worker waits and the
    cores are the learner's (docs/design.md, object-nav training, has the figures)."""
    import torch
    from stable_baselines3.common.callbacks import BaseCallback

    update = max(1, int(update_threads or cores()))

    class PhaseThreads(BaseCallback):
        def _on_training_start(self) -> None:
            self.found = torch.get_num_threads()

        def _on_rollout_start(self) -> None:
            torch.set_num_threads(1)

        def _on_rollout_end(self) -> None:
            torch.set_num_threads(update)

        def _on_step(self) -> bool:
            return True

        def _on_training_end(self) -> None:
            torch.set_num_threads(self.found)

    return PhaseThreads()


class SB3Trainer(Trainer):
    """A trainer whose loop is SB3's ``model.learn`` over vectorised envs (module docstring). A subclass gives
    the algorithm (`algorithm`), its envs (`vec_env`), a fresh model (`new_model`), the val figures
    (`evaluate`), and what it prepares before the envs (`prepare`) or does before learning (`before_learn`).
    SB3 seeds the model from the settings' seed when it builds it, and the threads follow its phases
    (`phase_threads`): the base's `seed` is not run."""

    RUN_FILES = ("val.jsonl", "train.jsonl", "imitation.jsonl", LEGACY_CHECKPOINT)
    RUN_FOLDERS = ("imitation",)  # policies.learned.training.imitation's rounds
    RESUME_FROM = ("imitation.jsonl",)
    RESUMABLE = ("steps", "device", "checkpoint_every", "eval_every")
    TB_LOG_NAME: ClassVar[str] = "run"

    def seed(self) -> None:
        pass

    def algorithm(self) -> type:
        raise NotImplementedError

    def prepare(self) -> None:
        """What the run needs before its envs (its episodes)."""

    def vec_env(self):
        raise NotImplementedError

    def new_model(self, env):
        raise NotImplementedError

    def bare_model(self, env):
        """The model a resume puts its checkpoint into: SB3's fresh one of the settings (no warm start)."""
        raise NotImplementedError

    def actor_spec(self, model) -> tuple[type, dict[str, Any]]:
        """The shipped actor class of ``model``'s policy and its constructor arguments."""
        raise NotImplementedError

    def open(self) -> None:
        legacy = self.out / LEGACY_CHECKPOINT
        if legacy.exists() and not self.fresh:
            raise safe.UnsafeFileError(
                f"{legacy} is an SB3 checkpoint, which holds cloudpickled objects whose loading could run code: "
                "mjhot no longer loads it; start the run over with --fresh (or use another --out)"
            )
        super().open()

    def save_model(self, model) -> None:
        """The run's checkpoint (`save_run`), the actor's spaces checked against the model's once."""
        spec = self.actor_spec(model)
        if not getattr(self, "_actor_checked", False):
            import torch

            with torch.random.fork_rng(devices=[]):  # building the actor must not move the training's RNG
                actor = spec[0](**spec[1])
            if actor.observation_space != model.observation_space:
                space = model.observation_space
                raise ValueError(f"the run's observation space {space} is not the one {spec[0].__name__} rebuilds")
            self._actor_checked = True
        save_run(self.checkpoint, model, spec)

    def load_model(self, env):
        """The run's model from its checkpoint, on ``env``, ready to learn on."""
        saved = read_run(self.checkpoint, map_location=self.settings.device)  # refused before the model is built
        model = self.bare_model(env)
        restore_run(model, saved)
        return model

    def before_learn(self, model, env) -> None:
        """After the model is built or loaded, before ``model.learn``."""

    def evaluate(self, model) -> dict:
        """The val figures of ``model`` (a row of ``val.jsonl``)."""
        raise NotImplementedError

    def counts(self) -> dict:
        """Episode counts the summary shows."""
        return {}

    def validate(self, model, logger=None) -> dict:
        return append_val(self.out, model.num_timesteps, self.evaluate(model), logger)

    def make_model(self, cls, policy: str, env, **extra: Any):
        """A fresh SB3 algorithm ``cls`` (PPO, RecurrentPPO) with the settings' rollout and optimiser settings,
        logging to the run's TensorBoard folder."""
        return make_model(cls, policy, env, self.settings, str(self.tb_dir), **extra)

    def fit(self) -> dict:
        self.prepare()
        env = self.vec_env()
        try:
            if self.resuming():
                model = self.load_model(env)
            else:
                model = self.new_model(env)
            self.before_learn(model, env)
            start, finished = self.learn(model)
        finally:
            env.close()
        steps = int(model.num_timesteps)
        return {
            "module": self.name,
            "finished": finished,
            "steps": steps,
            "steps_this_run": steps - start,
            "minutes_this_run": jsonl(self.out / "runs.jsonl")[-1]["minutes"] if steps > start else 0.0,
            **self.counts(),
            "val": last_val(self.out),
            "checkpoint": str(self.checkpoint),
        }

    def learn(self, model) -> tuple[int, bool]:
        """Learn up to the settings' steps (resuming from ``model.num_timesteps``), save the checkpoint,
        validate at the end unless the last row is already there, and log the invocation; (start, finished)."""
        from stable_baselines3.common.callbacks import CallbackList

        start, steps = int(model.num_timesteps), self.settings.steps

        def log(to: int) -> None:
            self.log_invocation(start, to)

        callback = CallbackList([side_callback(self, on_checkpoint=log), phase_threads()])
        if start < steps:
            model.learn(steps - start, callback=callback, reset_num_timesteps=False, tb_log_name=self.TB_LOG_NAME)
        self.save_model(model)
        finished = int(model.num_timesteps) >= steps
        last = last_val(self.out)
        if finished and (last is None or last["steps"] != int(model.num_timesteps)):
            self.validate(model)
        if int(model.num_timesteps) > start:
            log(int(model.num_timesteps))  # each training invocation's share, for the card's training time
        return start, finished

    def policy_card(self, command: str, model, actor, inference_ms: float, code_rows: list, **figures) -> dict:
        """The card of an exported policy: the command, settings, steps, size and CPU step time of ``actor``,
        the run's last val row, ``figures``, then the minutes and rows of its invocations, the code of
        ``code_rows`` and the export's machine."""
        return {
            "command": command,
            "settings": asdict(self.settings),
            "steps": int(model.num_timesteps),
            "parameters": int(sum(p.numel() for p in actor.parameters())),
            "cpu_inference_ms": inference_ms,
            "val": jsonl(self.out / "val.jsonl")[-1],
            **figures,
            "minutes": minutes(self.out),
            "runs": jsonl(self.out / "runs.jsonl"),
            "code": runs_code(code_rows),
            "machine": card_machine(),
        }

    def finished_model(self) -> SavedModel:
        """The finished run's policy (`saved_model`, on the CPU), or an error saying what to run first: no run
        there, steps left to train, no val figures for the card."""
        if not self.checkpoint.exists():
            raise FileNotFoundError(f"{self.out} holds no {self.name} run ({self.CHECKPOINT}): train it first")
        model = saved_model(self.checkpoint)
        steps = int(self.settings.steps)
        if int(model.num_timesteps) < steps:
            raise ValueError(
                f"{self.out} has trained {model.num_timesteps:,} of its {steps:,} steps: run the command again "
                "to finish before --export"
            )
        if not jsonl(self.out / "val.jsonl"):
            raise ValueError(f"{self.out}/val.jsonl is empty: the run has no val figures to put on the card")
        return model
