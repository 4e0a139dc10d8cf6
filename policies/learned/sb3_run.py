"""One home for what every stable-baselines3 trainer of `mjhot train` does around ``model.learn``: the run
folder (settings checked on resume, ``--fresh``), the subprocess env workers, the side work during learning
(progress bar, periodic checkpoints and val rows, the time budget, the training curve once per rollout)
and the minutes of each invocation. `policies.learned.objectnav` (PPO) and `policies.learned.flat_train`
(RecurrentPPO) build on it; the GCN's Q-learning trainer shares its run files and val episodes.

A run folder holds ``settings.json``, ``checkpoint.zip``, ``train.jsonl`` (per rollout: steps, mean return,
length and success of SB3's last 100 episodes), ``val.jsonl`` (one row per evaluation), ``runs.jsonl``
(steps and minutes per invocation) and TensorBoard logs (``tb/``). `finished_run` and `shipped_actor` are
the first steps of every ``--export``.
"""

from __future__ import annotations

import json
import os
import shutil
import time
from collections.abc import Callable
from dataclasses import asdict, fields
from pathlib import Path
from typing import Any

import numpy as np

CHECKPOINT = "checkpoint.zip"
RUN_FILES = (CHECKPOINT, "val.jsonl", "train.jsonl", "runs.jsonl", "imitation.jsonl")
RUN_FOLDERS = ("imitation",)  # policies.learned.imitation's rounds


def same_run(settings: Any, other: dict, resumable: tuple[str, ...]) -> bool:
    """Whether saved settings ``other`` describe the run ``settings`` would continue (a setting added since
    the run was made counts as its default)."""
    defaults = {f.name: f.default for f in fields(settings)}
    mine = {k: v for k, v in asdict(settings).items() if k not in resumable}
    return mine == {k: other.get(k, defaults[k]) for k in mine} and not set(other) - set(defaults)


def open_run(out: str | Path, settings: Any, module: str, fresh: bool) -> Path:
    """The run folder ``out`` for ``settings`` (a dataclass with ``RESUMABLE`` and ``device``): emptied with
    ``fresh``, refused when it holds a run with other settings, and a CUDA device checked."""
    import torch

    invocation_code()  # the code this invocation starts with (cached for the process: see invocation_code)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    settings_path = out / "settings.json"
    if fresh:
        for name in RUN_FILES:
            (out / name).unlink(missing_ok=True)
        for name in RUN_FOLDERS:
            shutil.rmtree(out / name, ignore_errors=True)
    elif settings_path.exists() and any((out / name).exists() for name in (CHECKPOINT, "imitation.jsonl")):
        old = json.loads(settings_path.read_text())
        if not same_run(settings, old, settings.RESUMABLE):
            diff = {k: (old.get(k), v) for k, v in asdict(settings).items() if old.get(k) != v}
            raise ValueError(
                f"{out} holds a {module} run with other settings {diff} (old, new); use another --out or --fresh"
            )
    settings_path.write_text(json.dumps(asdict(settings), indent=2))
    if settings.device.startswith("cuda") and not torch.cuda.is_available():
        raise ValueError("--device cuda: torch sees no CUDA device here; use --device cpu")
    return out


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

    from policies.learned.grouped_vec_env import GroupedSubprocVecEnv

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


def val_episodes(dataset: str, n: int, per_house: int = 1) -> list:
    """The first ``per_house`` episodes of ``n`` houses of a val-split dataset spread evenly over its house
    list (which runs small to large: every size class is in the figure)."""
    from mjhot.episodes.dataset import load_dataset

    ds = load_dataset(dataset)
    if ds.split != "val":
        raise ValueError(f"{dataset} is a {ds.split}-split dataset: val figures come from val houses")
    houses: dict[tuple[str, int], list] = {}
    for ep in ds.episodes:
        houses.setdefault((ep.house_size, ep.house_seed), [])
        if len(houses[(ep.house_size, ep.house_seed)]) < per_house:
            houses[(ep.house_size, ep.house_seed)].append(ep)
    groups = list(houses.values())
    picks = sorted({int(i * len(groups) / max(n, 1)) for i in range(min(n, len(groups)))})
    return [ep for i in picks for ep in groups[i]]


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


def finished_run(out: str | Path, cls, module: str) -> tuple[dict, Any]:
    """The saved settings and the model (an SB3 class ``cls``, on the CPU) of the finished run in ``out``, or
    an error saying what to run first: no run there, steps left to train, no val figures for the card."""
    out = Path(out)
    ckpt, settings_path = out / CHECKPOINT, out / "settings.json"
    if not ckpt.exists() or not settings_path.exists():
        raise FileNotFoundError(f"{out} holds no {module} run (checkpoint.zip, settings.json): train it first")
    settings = json.loads(settings_path.read_text())
    model = cls.load(ckpt, device="cpu")
    if int(model.num_timesteps) < int(settings["steps"]):
        raise ValueError(
            f"{out} has trained {model.num_timesteps:,} of its {settings['steps']:,} steps: run the command again "
            "to finish before --export"
        )
    if not jsonl(out / "val.jsonl"):
        raise ValueError(f"{out}/val.jsonl is empty: the run has no val figures to put on the card")
    return settings, model


def shipped_actor(cls, kwargs: dict[str, Any], model) -> tuple[Any, Any]:
    """The run's policy rebuilt as ``cls(**kwargs)`` (an actor of `policies.learned.models` with a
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


def jsonl(path: Path) -> list[dict]:
    if not path.exists():
        return []
    return [json.loads(line) for line in path.read_text().splitlines() if line.strip()]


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


def invocation_code() -> dict:
    """The code this process runs (commit, uncommitted changes, digest), to be taken when a training
    invocation starts: `code_version` is cached per process, so the first call fixes it, and a commit made
    while the run trains must not be credited with it."""
    from mjhot.bench.common import code_version

    code = code_version()
    return {k: code[k] for k in ("commit", "dirty", "code_id")}


def runs_code(rows: list[dict]) -> dict:
    """The code a run was trained with, from its invocations' rows (``runs.jsonl``, ``imitation.jsonl`` or
    any rows with a ``code``), in order: the first recorded, with ``commits`` listing each recorded commit in
    order when a resumed run changed code, and ``unrecorded`` counting rows written before runs recorded
    their code (with none recorded, this process's code stands in, flagged so)."""
    codes = [r["code"] for r in rows if r.get("code")]
    unrecorded = len(rows) - len(codes)
    if not codes:
        return {**invocation_code(), "unrecorded": unrecorded, "stand_in": True} if unrecorded else invocation_code()
    commits = list(dict.fromkeys(c["commit"] for c in codes))
    code = dict(codes[0], dirty=any(c["dirty"] for c in codes))
    if len(commits) > 1:
        code["commits"] = commits
    return {**code, "unrecorded": unrecorded} if unrecorded else code


def card_machine() -> dict:
    """The machine a card's export ran on, without `code_version`'s keys: a card's code is its run's
    (`runs_code`), not the export's."""
    from mjhot.bench.common import code_version, machine_info

    return {k: v for k, v in machine_info().items() if k not in code_version()}


def record_minutes(
    out: Path, run_id: str, start: int, to: int, minutes: float, device: str, code: dict | None = None
) -> None:
    """This invocation's row of ``out/runs.jsonl`` (steps from, to, minutes so far, the code it started
    with), rewritten at every checkpoint: a run stopped by a kill keeps the time it trained up to its last
    checkpoint."""
    path = Path(out) / "runs.jsonl"
    rows = [r for r in jsonl(path) if r.get("run") != run_id]
    row = {"run": run_id, "from": int(start), "to": int(to), "minutes": round(minutes, 2), "device": device}
    rows.append({**row, "code": code} if code else row)
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text("".join(json.dumps(r) + "\n" for r in rows))
    tmp.replace(path)


def side_callback(
    desc: str,
    settings: Any,
    out: Path,
    validate: Callable[[Any, Any], dict],
    deadline: float,
    progress: bool,
    on_checkpoint: Callable[[int], None] = lambda steps: None,
):
    """Progress bar, a checkpoint every ``settings.checkpoint_every`` steps, ``validate(model, logger)``
    every ``settings.eval_every`` steps, a stop at ``deadline`` (time.monotonic), and the training curve."""
    from stable_baselines3.common.callbacks import BaseCallback
    from tqdm import tqdm

    class Side(BaseCallback):
        def _on_training_start(self) -> None:
            self.bar = tqdm(
                total=settings.steps, initial=self.model.num_timesteps, desc=desc, unit="step", disable=not progress
            )
            self.last_ckpt = self.last_eval = self.model.num_timesteps

        def _on_step(self) -> bool:
            t = self.model.num_timesteps
            self.bar.update(t - self.bar.n)
            if t - self.last_ckpt >= settings.checkpoint_every:
                self.model.save(out / CHECKPOINT)
                on_checkpoint(t)
                self.last_ckpt = t
            if t - self.last_eval >= settings.eval_every:
                validate(self.model, self.logger)
                self.last_eval = t
            return time.monotonic() <= deadline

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


def usable_cores() -> int:
    """The cores this process may run on (its CPU affinity where the OS has one): the vectorised env's
    processes. Not capped by ``OMP_NUM_THREADS``, which caps torch's threads a process (`cores`): a user who
    sets it to 1 to keep torch off the env workers' cores still wants a process a core."""
    return max(1, len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1)


def cores() -> int:
    """Torch threads for the heavy phases (policy updates, fits): ``OMP_NUM_THREADS`` where it is set (the
    usual cap, e.g. for test workers sharing the cores), else `usable_cores`."""
    cap = os.environ.get("OMP_NUM_THREADS", "").strip()
    return max(1, int(cap)) if cap.isdigit() else usable_cores()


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


def learn(
    model,
    settings: Any,
    out: Path,
    desc: str,
    validate: Callable[[Any, Any], dict],
    max_minutes: float,
    progress: bool,
    t0: float,
    tb_log_name: str = "run",
) -> tuple[int, bool]:
    """Learn up to ``settings.steps`` (resuming from ``model.num_timesteps``), save the checkpoint, validate
    at the end unless the last row is already there, and log the invocation's minutes; (start, finished)."""
    start = int(model.num_timesteps)
    run_id = time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())
    code = invocation_code()

    from stable_baselines3.common.callbacks import CallbackList

    def log(to: int) -> None:
        record_minutes(out, run_id, start, to, (time.monotonic() - t0) / 60, settings.device, code)

    side = side_callback(desc, settings, out, validate, t0 + 60 * max_minutes, progress, on_checkpoint=log)
    callback = CallbackList([side, phase_threads()])
    if start < settings.steps:
        model.learn(settings.steps - start, callback=callback, reset_num_timesteps=False, tb_log_name=tb_log_name)
    model.save(out / CHECKPOINT)
    finished = int(model.num_timesteps) >= settings.steps
    last = last_val(out)
    if finished and (last is None or last["steps"] != int(model.num_timesteps)):
        validate(model, None)
    if int(model.num_timesteps) > start:
        log(int(model.num_timesteps))  # each training invocation's share, for the card's training time
    return start, finished


def minutes(out: Path) -> float:
    """The training minutes of every invocation of the run in ``out``, summed (the card's figure)."""
    return round(sum(r["minutes"] for r in jsonl(Path(out) / "runs.jsonl")), 1)
