"""`mjhot train objectnav`: HTP's object-navigation policy (paper section 4.1, eq. (2)) trained with
stable-baselines3 PPO on `mjhot.tasks.objectnav`.

Episodes: ``--per-house`` starts 1-5 m from one object of each scene of a Long-HOT dataset's houses (train
split for training, val split for the periodic evaluation), sampled once in the main process from
``--seed``; ``--starts in_view`` puts the object in sight and in the picture at every start (the starts
HTP's pick-drop hands over from; `mjhot.tasks.objectnav`; the CPU default), ``any`` faces anywhere, and
``--export`` measures the policy from both. Environments: ``--workers`` envs in one subprocess a core
(`sb3_run.vec_env`; ``spawn``: a forked renderer deadlocks), one torch thread each. Observations are SB3 images
(`mjhot.gym`): RGB and depth as channel-first uint8 at ``--resolution``, and the one-hot object;
`MultiInputPolicy` gives each image a NatureCNN.

With ``--imitation-frames N``, PPO starts from a policy that first imitated a privileged geodesic expert
(DAgger, `policies.learned.imitation`) for N env steps on the same train episodes and workers; with
``--steps 0`` as well, the last DAgger round is the result.

The run folder (default ``runs/train/objectnav``) holds ``settings.json``, ``checkpoint.zip`` (written every
``--checkpoint-every`` steps, on ``--max-minutes`` and at the end), TensorBoard logs (``tb/``) and
``val.jsonl`` (success, SPL and steps on the val episodes after every ``--eval-every`` steps, and at the
end). Rerunning the command resumes from the checkpoint (a larger ``--steps`` continues); other settings are
refused unless ``--fresh``.

The CPU default (`CPU_DEFAULTS`, the command's defaults) is the recipe of the shipped policy, sized for one
working session on 2 cores: in-view starts, 80,000 env steps of DAgger over 4 rounds, the previous move as an
input, no PPO after it (PPO after DAgger lowered val success at this budget: docs/design.md, "Imitation before
PPO", run E). `ObjectNavTrainSettings()`'s own defaults are the paper's recipe (PPO alone from any heading,
RGB-D and the object), which `--starts any --imitation-frames 0 --no-previous-action --steps N` selects. The
paper's scale (about 40M PPO steps over 24 simulators, mini-batches of 4 rollouts and 2 epochs per update,
MultiON's other hyper-parameters) after the same DAgger is `GPU_SETTINGS`, for a GPU machine with many cores.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from dataclasses import dataclass, replace
from pathlib import Path

import gymnasium as gym
import numpy as np

from policies.learned.sb3_run import CHECKPOINT, EnvFactory, append_val, jsonl, last_val, open_run

MIN_RESOLUTION = 36
KEYS = ("robot/rgb", "robot/depth", "objectgoal")


@dataclass(frozen=True)
class ObjectNavTrainSettings:
    steps: int = 200_000  # environment steps in all
    train: str = "train_mini"  # the Long-HOT dataset whose scenes the train episodes use
    val: str = "val_mini"
    per_house: int = 20  # train episodes per house
    val_per_house: int = 2
    # Sampling seeds each val figure averages (seed, seed + 1, ...): over 36 starts one seed's success spread
    # 0.47-0.69 for one policy (docs/design.md, "Imitation before PPO").
    val_seeds: int = 1
    houses: int = 0  # only the first N houses of each dataset (0: all), for quick runs
    # The train and val episodes' starts (`mjhot.tasks.objectnav`, STARTS): "any" heading 1-5 m from the
    # object, or "in_view", the object in sight and in the picture, as HTP's pick-drop hands over.
    starts: str = "any"
    resolution: int = 64  # camera width = height (px)
    max_steps: int = 200  # per episode (ObjectNavConfig); starts are 1-5 m away
    workers: int = 4  # more envs than the 2 cores: the policy batch grows, the cores stay busy
    n_steps: int = 128  # rollout length per worker
    batch: int = 64
    epochs: int = 2  # the paper: 2 epochs per PPO update
    lr: float = 2.5e-4
    gamma: float = 0.99
    # 0.01 (SB3's and MultiON's) drifted to turning on the spot within 100k steps here: the TURN moves cost
    # only the slack while a FORWARD that does not lead to the object also loses progress or bumps.
    ent_coef: float = 0.03
    seed: int = 0
    device: str = "cpu"
    checkpoint_every: int = 10_000
    eval_every: int = 50_000
    # An exported objectnav checkpoint whose weights (policy and value) a fresh run starts from ("shipped":
    # the package's; "": SB3's initialisation). A copy goes into the run folder (init.pt, init.json).
    init: str = ""
    # DAgger from the geodesic expert before PPO (`policies.learned.imitation`): expert-labelled env steps over
    # ``imitation_rounds`` rounds, on the train episodes (0: PPO alone, as the paper trains).
    imitation_frames: int = 0
    imitation_rounds: int = 4
    imitation_shift: int = 4  # px each fitted image is moved by at most (`imitation.random_shift`; 0: none)
    # The policy also sees its last move (`PreviousAction`); off here (the paper's inputs: RGB-D and the
    # object), on in CPU_DEFAULTS (the shipped policy).
    previous_action: bool = False
    # An LSTM of this many units between the features and the heads (sb3-contrib's RecurrentPPO; the DAgger
    # rounds then fit whole stretches of episodes); 0: the feed-forward policy the shipped one is.
    lstm_hidden: int = 0
    lstm_sequence: int = 32  # the DAgger fit's sequence length (frames), for a recurrent policy

    # What may differ between a run and its resumption (the budget and the schedule of side work).
    RESUMABLE = ("steps", "device", "checkpoint_every", "eval_every")

    def __post_init__(self) -> None:
        if self.resolution < MIN_RESOLUTION:
            raise ValueError(
                f"resolution {self.resolution} px is below {MIN_RESOLUTION}, the smallest image SB3's NatureCNN "
                "(kernels 8/4/3, strides 4/2/1) takes; use --resolution 64"
            )
        if self.imitation_frames < 0:
            raise ValueError(f"imitation_frames must be 0 (no imitation) or positive, got {self.imitation_frames}")
        if self.imitation_shift < 0:
            raise ValueError(f"imitation_shift must be 0 (no shift) or a number of pixels, got {self.imitation_shift}")
        from mjhot.tasks.objectnav import STARTS

        if self.starts not in STARTS:
            raise ValueError(f"starts must be one of {STARTS}, got {self.starts!r}")
        if self.lstm_hidden < 0:
            raise ValueError(f"lstm_hidden must be 0 (a feed-forward policy) or positive, got {self.lstm_hidden}")
        if self.steps < 0 or (self.steps == 0 and not self.imitation_frames):
            raise ValueError(
                f"steps must be a positive number of PPO env steps (0 only after --imitation-frames: the "
                f"policy of the last DAgger round is then the result), got {self.steps}"
            )
        for name in (
            "per_house",
            "val_per_house",
            "val_seeds",
            "max_steps",
            "workers",
            "n_steps",
            "batch",
            "epochs",
            "imitation_rounds",
            "lstm_sequence",
        ):
            if int(getattr(self, name)) < 1:
                raise ValueError(f"{name} must be a positive integer, got {getattr(self, name)!r}")


# The shipped policy's recipe (docs/models/objectnav_inview.md): DAgger alone from in-view starts.
CPU_DEFAULTS = replace(
    ObjectNavTrainSettings(),
    starts="in_view",
    imitation_frames=80_000,
    imitation_rounds=4,
    per_house=50,
    previous_action=True,
    val_seeds=2,
    steps=0,
)
# The paper's scale (section 4.1: ~40M steps, 24 simulators, 2 epochs, mini-batch 4 rollouts) on a GPU box.
GPU_SETTINGS = replace(
    CPU_DEFAULTS,
    steps=40_000_000,
    workers=24,
    n_steps=128,
    batch=24 * 128 // 4,
    resolution=128,
    per_house=200,
    device="cuda",
    checkpoint_every=500_000,
    eval_every=1_000_000,
)


def _episodes(dataset: str, per_house: int, seed: int, houses: int = 0, starts: str = "any") -> list:
    from mjhot.episodes.dataset import load_dataset
    from mjhot.tasks.objectnav import objectnav_episodes

    ds = load_dataset(dataset)
    if ds.split == "test":
        raise ValueError(f"{dataset} is a test-split dataset: train and validate on train / val houses only")
    if houses:
        keep = list(dict.fromkeys(_house(e) for e in ds.episodes))[:houses]
        ds = replace(ds, episodes=[e for e in ds.episodes if _house(e) in keep])
    return objectnav_episodes(ds, per_house=per_house, seed=seed, starts=starts)


def val_episodes(settings: ObjectNavTrainSettings) -> list:
    """The val episodes of ``settings`` (its val set, per-house count, starts; seed + 1)."""
    return _episodes(settings.val, settings.val_per_house, settings.seed + 1, settings.houses, settings.starts)


def _house(ep) -> tuple[str, int]:
    return (ep.house_size, ep.house_seed)


def _config(settings: ObjectNavTrainSettings):
    from mjhot.tasks.objectnav import ObjectNavConfig

    return ObjectNavConfig(max_steps=settings.max_steps)


def _camera(settings: ObjectNavTrainSettings):
    from mjhot.robot import CameraConfig

    return CameraConfig(width=settings.resolution, height=settings.resolution)


def make_env(episodes: list, settings: ObjectNavTrainSettings, seed: int, expert: bool = False, keep_houses: int = 1):
    """One SB3-ready ObjectNav env over ``episodes`` (`mjhot.gym.DmEnvToGym`, images on), run in their order:
    a new house costs an MJCF compile (seconds), so the episodes of a house run one after another.
    ``expert``: every info carries the geodesic expert's move (`policies.learned.imitation.ExpertLabels`).
    ``keep_houses``: built houses kept open (`mjhot.env.HouseSwitchingEnvironment`)."""
    from mjhot.gym import DmEnvToGym, _objectnav_info
    from mjhot.tasks.objectnav import make_objectnav_env

    env = make_objectnav_env(
        episodes,
        config=_config(settings),
        camera=_camera(settings),
        seed=seed,
        order="sequential",
        keep_houses=keep_houses,
    )
    gym_env = DmEnvToGym(env, keys=KEYS, info_fn=_objectnav_info, images=True)
    if settings.previous_action:
        gym_env = PreviousAction(gym_env)
    if expert:
        from policies.learned.imitation import ExpertLabels

        return ExpertLabels(gym_env)
    return gym_env


class PreviousAction(gym.ObservationWrapper):
    """Adds the one-hot of the last move (`policies.learned.models.PREVIOUS_ACTION`; zeros after a reset)
    to a discrete-move env's observations, as HTP's `PPOObjectNav` feeds it. A memoryless policy that knows
    its last turn need not undo it: without it, the imitated policy's most probable moves alternated left
    and right on the spot (docs/design.md, "Imitation before PPO")."""

    def __init__(self, env) -> None:
        from gymnasium import spaces

        from policies.learned.models import PREVIOUS_ACTION

        super().__init__(env)
        self._n = int(env.action_space.n)
        self._key = PREVIOUS_ACTION
        self._last: int | None = None
        self.observation_space = spaces.Dict(
            {**env.observation_space.spaces, PREVIOUS_ACTION: spaces.Box(0.0, 1.0, (self._n,), np.float32)}
        )

    def reset(self, **kwargs):
        self._last = None
        return super().reset(**kwargs)

    def step(self, action):
        self._last = int(action)
        return super().step(action)

    def observation(self, observation: dict) -> dict:
        from policies.learned.models import previous_action

        return {**observation, self._key: previous_action(self._last, self._n)}


def vec_env(episodes: list, settings: ObjectNavTrainSettings, processes: int | None = None):
    from policies.learned import sb3_run

    shards = sb3_run.house_shards(episodes, settings.workers, settings.seed)
    expert = settings.imitation_frames > 0  # the same workers serve the imitation rounds and PPO
    # A worker cycles through its few houses and keeps each built: a rebuild costs a compile and the task's
    # geodesic fields, up to a second in a large house (as long as ~100 moves).
    factories = [
        EnvFactory(make_env, shards[i], settings, settings.seed * 1000 + i, expert, len({_house(e) for e in shards[i]}))
        for i in range(settings.workers)
    ]
    return sb3_run.vec_env(factories, processes=processes)


def algorithm(settings: ObjectNavTrainSettings):
    """The SB3 algorithm class and its policy for ``settings``: PPO with SB3's multi-input policy, or with
    ``lstm_hidden`` sb3-contrib's RecurrentPPO with its LSTM policy."""
    if settings.lstm_hidden:
        from sb3_contrib import RecurrentPPO

        return RecurrentPPO, "MultiInputLstmPolicy"
    from stable_baselines3 import PPO

    return PPO, "MultiInputPolicy"


def make_ppo(env, settings: ObjectNavTrainSettings, tensorboard_log: str | None = None):
    """A fresh SB3 PPO (RecurrentPPO with ``lstm_hidden``) with ``settings``' hyper-parameters on ``env`` (the
    trainer's and the benchmark's)."""
    from policies.learned.models import objectnav_lstm_kwargs
    from policies.learned.sb3_run import make_model

    cls, policy = algorithm(settings)
    extra = {"policy_kwargs": objectnav_lstm_kwargs(settings.lstm_hidden)} if settings.lstm_hidden else {}
    return make_model(cls, policy, env, settings, tensorboard_log, **extra)


def rollouts(
    model, episodes: list, settings: ObjectNavTrainSettings, sample_seed: int | None = 0, on_reset=None
) -> list:
    """Each of ``episodes`` once with ``model`` (SB3 PPO or an `ObjectNavActor`), its actions sampled from a
    generator seeded with ``sample_seed``, as HTP's `PPOObjectNav` acts by default, or (``sample_seed=None``)
    its most probable action: ``(metrics, at_start)`` for each, its `ObjectNavMetrics` and
    ``on_reset(env, episode)``'s value (called after each reset, the built world at its start; None without)."""
    from mjhot.env import HouseSwitchingEnvironment
    from policies.learned.models import policy_step

    rng = None if sample_seed is None else np.random.default_rng(sample_seed)

    env = make_env(episodes, settings, seed=settings.seed)
    inner = env.unwrapped.dm_env
    rows = []
    try:
        for ep in episodes:  # grouped by house, so a house is built once
            (inner if isinstance(inner, HouseSwitchingEnvironment) else inner.task).set_next_episode(ep)
            obs, _ = env.reset()
            at_start = None if on_reset is None else on_reset(inner, ep)
            done, state = False, None
            while not done:
                p, state = policy_step(model.policy, obs, state)
                action = int(np.argmax(p)) if rng is None else int(rng.choice(len(p), p=p / p.sum()))
                obs, _, terminated, truncated, _ = env.step(action)
                done = terminated or truncated
            rows.append((inner.task.episode_metrics(), at_start))
    finally:
        env.close()
    return rows


def evaluate_policy(model, episodes: list, settings: ObjectNavTrainSettings, sample_seed: int | None = 0) -> dict:
    """Success, SPL and steps over `rollouts` of ``model`` on ``episodes``."""
    rows = [metrics for metrics, _ in rollouts(model, episodes, settings, sample_seed)]
    return {
        "episodes": len(rows),
        "success": float(np.mean([r.success for r in rows])),
        "spl": float(np.mean([r.spl for r in rows])),
        "mean_steps": float(np.mean([r.steps for r in rows])),
    }


def evaluate_sampled(model, episodes: list, settings: ObjectNavTrainSettings) -> dict:
    """`evaluate_policy` sampling with ``settings.val_seeds`` seeds (``settings.seed``, + 1, ...), averaged; with
    more than one, the row also lists each seed's success."""
    rows = [evaluate_policy(model, episodes, settings, settings.seed + i) for i in range(settings.val_seeds)]
    if len(rows) == 1:
        return rows[0]
    mean = {k: float(np.mean([r[k] for r in rows])) for k in ("success", "spl", "mean_steps")}
    by_seed = [r["success"] for r in rows]
    return {"episodes": rows[0]["episodes"], **mean, "seeds": len(rows), "success_by_seed": by_seed}


def record_val(model, episodes: list, settings: ObjectNavTrainSettings, out: Path, logger=None) -> dict:
    """Evaluate on the val episodes, append the row to ``out/val.jsonl`` (and to TensorBoard via ``logger``)."""
    return append_val(out, model.num_timesteps, evaluate_sampled(model, episodes, settings), logger)


def train(
    settings: ObjectNavTrainSettings,
    out: str | Path,
    fresh: bool = False,
    max_minutes: float = 85.0,
    progress: bool = True,
) -> dict:
    """Train (or resume) into ``out``; returns a summary (see the module docstring)."""
    from policies.learned import sb3_run

    out = open_run(out, settings, "objectnav", fresh)
    ckpt = out / CHECKPOINT
    t0 = time.monotonic()
    train_eps = _episodes(settings.train, settings.per_house, settings.seed, settings.houses, settings.starts)
    val_eps = val_episodes(settings)
    env = vec_env(train_eps, settings)
    try:
        if ckpt.exists() and not fresh:
            model = algorithm(settings)[0].load(ckpt, env=env, device=settings.device)
        else:
            model = make_ppo(env, settings, tensorboard_log=str(out / "tb"))
            if settings.init:
                warm_start(model, settings.init, out)
            if settings.imitation_frames:
                imitate(model, env, settings, out, val_eps, progress)
        if settings.imitation_frames:  # the expert's labels are for the rounds alone: PPO's steps skip them
            env.set_attr("labelling", False)
        start, finished = sb3_run.learn(
            model,
            settings,
            out,
            "train objectnav",
            lambda m, logger: record_val(m, val_eps, settings, out, logger),
            max_minutes,
            progress,
            t0,
            tb_log_name="ppo",
        )
    finally:
        env.close()
    minutes = sb3_run.jsonl(out / "runs.jsonl")[-1]["minutes"] if start < int(model.num_timesteps) else 0.0
    return {
        "module": "objectnav",
        "finished": finished,
        "steps": int(model.num_timesteps),
        "steps_this_run": int(model.num_timesteps) - start,
        "minutes_this_run": minutes,
        "train_episodes": len(train_eps),
        "val_episodes": len(val_eps),
        "val": last_val(out),
        "checkpoint": str(ckpt),
    }


def imitate(model, env, settings: ObjectNavTrainSettings, out: Path, val_eps: list, progress: bool = True) -> list:
    """The DAgger rounds before PPO (`policies.learned.imitation`), each validated on ``val_eps`` as PPO's
    rows are; the policy ``model`` holds afterwards is where PPO starts."""
    from policies.learned import imitation

    return imitation.imitate(
        model,
        env,
        imitation.ImitationSettings(
            frames=settings.imitation_frames,
            rounds=settings.imitation_rounds,
            sequence=settings.lstm_sequence,
            shift=settings.imitation_shift,
        ),
        out,
        gamma=settings.gamma,
        seed=settings.seed,
        validate=lambda m: evaluate_sampled(m, val_eps, settings),
        progress=progress,
    )


def warm_start(model, init: str, out: Path) -> dict:
    """Load an exported policy's weights into a fresh PPO ``model`` (its optimiser starts afresh); keep a
    copy of the checkpoint and what made it in ``out`` (init.pt, init.json) for the card."""
    import hashlib
    import shutil

    from policies.learned import store

    path = store.checkpoint_path("objectnav") if init == "shipped" else Path(init)
    actor, card = store.load("objectnav", path)
    from policies.learned.models import is_recurrent

    lstm = model.policy.lstm_actor.hidden_size if is_recurrent(model.policy) else 0
    if actor.lstm_hidden != lstm:
        raise ValueError(
            f"--init {path}: its policy has an LSTM of {actor.lstm_hidden} units (0: none), this run's "
            f"--lstm-hidden is {lstm}; train with the checkpoint's"
        )
    if actor.observation_space != model.observation_space:
        raise ValueError(
            f"--init {path}: its policy sees {actor.observation_space}, this run's env gives "
            f"{model.observation_space}; train with the checkpoint's --resolution, or without --init"
        )
    model.policy.load_state_dict(actor.policy.state_dict())
    if path.resolve() != (out / "init.pt").resolve():
        shutil.copyfile(path, out / "init.pt")
    record = {
        "from": str(path),
        "sha": hashlib.sha256((out / "init.pt").read_bytes()).hexdigest()[:16],
        "steps": int(card.get("steps", 0)) + int((card.get("init") or {}).get("steps", 0)),
        "command": card.get("command"),
        "val_sampled": card.get("val_sampled"),
    }
    (out / "init.json").write_text(json.dumps(record, indent=2) + "\n")
    return record


def export(out: str | Path, command: str, card_path: Path | None, dest: Path | None = None) -> Path:
    """Ship the finished run in ``out``: the policy alone (`ObjectNavActor`, float16, no optimiser state) into
    the package (or to ``dest``), with its card (markdown, learning-curve PNG and JSON beside it)."""
    import torch

    from mjhot.tasks.objectnav import STARTS
    from policies.learned import sb3_run, store
    from policies.learned.imitation import rows as imitation_rows
    from policies.learned.models import PREVIOUS_ACTION, ObjectNavActor

    out = Path(out)
    saved = json.loads((out / "settings.json").read_text()) if (out / "settings.json").exists() else {}
    cls = algorithm(ObjectNavTrainSettings(**saved))[0] if saved else algorithm(CPU_DEFAULTS)[0]
    settings, model = sb3_run.finished_run(out, cls, "objectnav")
    space = model.observation_space
    kwargs = {
        "resolution": int(space["robot/rgb"].shape[-1]),
        "objects": int(space["objectgoal"].shape[0]),
        "actions": int(model.action_space.n),
        "previous_action": PREVIOUS_ACTION in space.spaces,
        "lstm_hidden": int(settings.get("lstm_hidden", 0)),
    }
    actor, shipped = sb3_run.shipped_actor(ObjectNavActor, kwargs, model)
    val, curve = jsonl(out / "val.jsonl"), jsonl(out / "train.jsonl")
    # The shipped weights as HTP runs them (sampled actions), on the same val episodes as the curve's rows.
    run = ObjectNavTrainSettings(**settings)
    val_eps = val_episodes(run)
    steps = {"steps": int(model.num_timesteps)}
    sampled = {**steps, **evaluate_sampled(shipped, val_eps, run)}
    # The other kind of val starts too, so every card says how the policy does from both.
    by_starts = {run.starts: sampled}
    for other in STARTS:
        if other != run.starts:
            by_starts[other] = {**steps, **evaluate_sampled(shipped, val_episodes(replace(run, starts=other)), run)}
    argmax = {**steps, **evaluate_policy(shipped, val_eps, run, sample_seed=None)}
    r = kwargs["resolution"]
    probe = {
        "robot/rgb": np.zeros((3, r, r), np.uint8),
        "robot/depth": np.zeros((1, r, r), np.uint8),
        "objectgoal": np.eye(kwargs["objects"], dtype=np.float32)[0],
    }
    if kwargs["previous_action"]:
        probe[PREVIOUS_ACTION] = np.zeros(kwargs["actions"], np.float32)
    torch.set_num_threads(1)
    times = []
    for _ in range(30):
        t0 = time.perf_counter()
        actor.step(probe)
        times.append(time.perf_counter() - t0)
    card = {
        "command": command,
        "settings": settings,
        "steps": int(model.num_timesteps),
        "parameters": int(sum(p.numel() for p in actor.parameters())),
        "cpu_inference_ms": round(float(np.median(times[5:])) * 1e3, 3),
        "val": val[-1],
        "val_sampled": sampled,
        "val_sampled_by_starts": by_starts,
        "val_argmax": argmax,
        "val_curve": val,
        "train_curve": curve,
        "init": json.loads((out / "init.json").read_text()) if run.init else None,
        "imitation": imitation_rows(out) if run.imitation_frames else None,
        "minutes": sb3_run.minutes(out),
        "runs": jsonl(out / "runs.jsonl"),
        # DAgger's rounds, then PPO's invocations: a run shipped at its last round (--steps 0) has no PPO row.
        "code": sb3_run.runs_code(imitation_rows(out) + jsonl(out / "runs.jsonl")),
        "machine": sb3_run.card_machine(),
    }
    dest = store.checkpoint_path("objectnav") if dest is None else Path(dest)
    store.save(dest, store.pack("objectnav", actor, kwargs, card))
    if card_path is not None:
        from policies.learned.cards import write_objectnav_card

        write_objectnav_card(card, dest, Path(card_path))
    return dest


def build_parser() -> argparse.ArgumentParser:
    from mjhot.tasks.objectnav import STARTS
    from policies.learned import store

    p = argparse.ArgumentParser(
        prog="mjhot train objectnav", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    d = CPU_DEFAULTS
    p.add_argument(
        "--steps",
        type=int,
        default=d.steps,
        help="PPO environment steps in all (a rerun resumes; 0 with --imitation-frames: DAgger alone)",
    )
    p.add_argument("--train", default=d.train, help="Long-HOT dataset (train split) whose scenes to use")
    p.add_argument("--val", default=d.val, help="Long-HOT dataset (val split) for the periodic evaluation")
    p.add_argument("--per-house", type=int, default=d.per_house)
    p.add_argument("--val-per-house", type=int, default=d.val_per_house)
    p.add_argument("--val-seeds", type=int, default=d.val_seeds, help="sampling seeds each val figure averages")
    p.add_argument(
        "--starts",
        choices=STARTS,
        default=d.starts,
        help="train and val starts: any heading 1-5 m from the object, or the object in view (HTP's hand-over)",
    )
    p.add_argument("--houses", type=int, default=d.houses, help="only the first N houses of each dataset (0: all)")
    p.add_argument("--resolution", type=int, default=d.resolution, help="camera width = height, px")
    p.add_argument("--max-steps", type=int, default=d.max_steps, help="episode step limit")
    p.add_argument("--workers", type=int, default=d.workers, help="envs (the policy's batch), in one subprocess a core")
    p.add_argument("--n-steps", type=int, default=d.n_steps, help="rollout length per worker")
    p.add_argument("--batch", type=int, default=d.batch)
    p.add_argument("--epochs", type=int, default=d.epochs)
    p.add_argument("--lr", type=float, default=d.lr)
    p.add_argument("--ent-coef", type=float, default=d.ent_coef, help="PPO's entropy bonus")
    p.add_argument("--seed", type=int, default=d.seed)
    p.add_argument("--device", default=d.device, help="cpu or cuda")
    p.add_argument("--checkpoint-every", type=int, default=d.checkpoint_every)
    p.add_argument("--eval-every", type=int, default=d.eval_every)
    p.add_argument(
        "--init", default=d.init, help="start a fresh run from an exported policy (a path, or 'shipped': the package's)"
    )
    p.add_argument(
        "--imitation-frames",
        type=int,
        default=d.imitation_frames,
        help="DAgger from the geodesic expert before PPO: expert-labelled env steps in all (0: PPO alone)",
    )
    p.add_argument("--imitation-rounds", type=int, default=d.imitation_rounds)
    p.add_argument(
        "--imitation-shift",
        type=int,
        default=d.imitation_shift,
        help="move each image the imitation fits by up to this many px (0: none)",
    )
    p.add_argument(
        "--previous-action",
        action=argparse.BooleanOptionalAction,
        default=d.previous_action,
        help="the policy also sees its last move (as the shipped policy; --no-previous-action: RGB-D and the "
        "object alone)",
    )
    p.add_argument(
        "--lstm-hidden",
        type=int,
        default=d.lstm_hidden,
        help="a recurrent policy (RecurrentPPO) with an LSTM of this many units (0: feed-forward, as shipped)",
    )
    p.add_argument(
        "--lstm-sequence", type=int, default=d.lstm_sequence, help="DAgger fit sequence length for --lstm-hidden"
    )
    p.add_argument("--max-minutes", type=float, default=85.0, help="checkpoint and stop after this long")
    p.add_argument("--out", default="runs/train/objectnav", help="run folder; a rerun resumes")
    p.add_argument("--fresh", action="store_true", help="start over instead of resuming")
    p.add_argument("--export", action="store_true", help="ship the finished policy in the package, with its card")
    default = store.default_stem("objectnav")
    p.add_argument("--card", default=f"docs/models/{default}.md", help="card path for --export")
    p.add_argument(
        "--checkpoint",
        default="",
        help=f"where --export writes the policy (default: the package's {default}.pt, HTP's object_nav='ppo'); "
        "another path ships a candidate that PPOObjectNav(checkpoint=...) loads",
    )
    return p


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(sys.argv[1:] if argv is None else argv)
    fields = {k: v for k, v in vars(args).items() if k in ObjectNavTrainSettings.__dataclass_fields__}
    settings = ObjectNavTrainSettings(**fields)
    summary = train(settings, args.out, fresh=args.fresh, max_minutes=args.max_minutes)
    if args.export and summary["finished"]:
        import shlex

        command = shlex.join(["mjhot", "train", "objectnav", *(sys.argv[1:] if argv is None else argv)])
        dest = Path(args.checkpoint) if args.checkpoint else None
        summary["exported"] = str(export(args.out, command, Path(args.card), dest))
        summary["card"] = args.card
    print(json.dumps(summary, indent=2))
    if not summary["finished"]:
        print("stopped after --max-minutes: run the same command to resume", file=sys.stderr)
    return 0
