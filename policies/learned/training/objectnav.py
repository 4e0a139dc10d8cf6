"""`mjhot train objectnav`: HTP's object-navigation policy (paper section 4.1, eq. (2)) trained with
stable-baselines3 PPO on `mjhot.tasks.objectnav` (`ObjectNavTrainer`, an `SB3Trainer`).

Episodes: ``--per-house`` starts 1-5 m from one object of each scene of a Long-HOT dataset's houses (train
split for training, val split for the periodic evaluation), sampled once in the main process from
``--seed``; ``--starts in_view`` puts the object in sight and in the picture at every start (the starts
HTP's pick-drop hands over from; `mjhot.tasks.objectnav`; the CPU default), ``any`` faces anywhere, and
``--export`` measures the policy from both. Environments: ``--workers`` envs in one subprocess a core
(`policies.learned.training.sb3.vec_env`; ``spawn``: a forked renderer deadlocks), one torch thread each.
Observations are SB3 images (`mjhot.gym`): RGB and depth as channel-first uint8 at ``--resolution``, and the
one-hot object; `MultiInputPolicy` gives each image a NatureCNN.

With ``--imitation-frames N``, PPO starts from a policy that first imitated a privileged geodesic expert
(DAgger, `policies.learned.training.imitation`) for N env steps on the same train episodes and workers; with
``--steps 0`` as well, the last DAgger round is the result.

The run folder (default ``runs/train/objectnav``) holds ``settings.json``, ``checkpoint.pt`` (written every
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

import json
import shutil
import time
from collections.abc import Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import ClassVar

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from mjhot.env import HouseSwitchingEnvironment
from mjhot.episodes.dataset import load_dataset
from mjhot.gym import DmEnvToGym, _objectnav_info
from mjhot.robot import CameraConfig
from mjhot.tasks.objectnav import STARTS, ObjectNavConfig, make_objectnav_env, objectnav_episodes
from policies.learned.cards import code_text, plot_curves
from policies.learned.training.base import (
    check_disjoint,
    check_houses,
    check_types,
    dataset_sha,
    file_sha,
    houses_of,
    jsonl,
)
from policies.learned.training.imitation import ExpertLabels, ImitationSettings, imitate
from policies.learned.training.imitation import rows as imitation_rows
from policies.learned.training.sb3 import EnvFactory, SB3Trainer, house_shards, make_model, shipped_actor
from policies.learned.training.sb3 import vec_env as sb3_vec_env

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
    # DAgger from the geodesic expert before PPO (`policies.learned.training.imitation`): expert-labelled env steps over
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
        check_types(self)
        if self.resolution < MIN_RESOLUTION:
            raise ValueError(
                f"resolution {self.resolution} px is below {MIN_RESOLUTION}, the smallest image SB3's NatureCNN "
                "(kernels 8/4/3, strides 4/2/1) takes; use --resolution 64"
            )
        if self.imitation_frames < 0:
            raise ValueError(f"imitation_frames must be 0 (no imitation) or positive, got {self.imitation_frames}")
        if self.imitation_shift < 0:
            raise ValueError(f"imitation_shift must be 0 (no shift) or a number of pixels, got {self.imitation_shift}")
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


def _episodes(
    dataset: str, per_house: int, seed: int, houses: int = 0, starts: str = "any", split: str | None = None
) -> list:
    """ObjectNav episodes from the scenes of Long-HOT ``dataset`` (its houses in the split it claims, and of
    ``split`` where given: train or val, never test)."""
    ds = load_dataset(dataset)
    if ds.split == "test":
        raise ValueError(f"{dataset} is a test-split dataset: train and validate on train / val houses only")
    check_houses(ds, split, "object-nav training")
    if houses:
        keep = list(dict.fromkeys(_house(e) for e in ds.episodes))[:houses]
        ds = replace(ds, episodes=[e for e in ds.episodes if _house(e) in keep])
    return objectnav_episodes(ds, per_house=per_house, seed=seed, starts=starts)


def val_episodes(settings: ObjectNavTrainSettings) -> list:
    """The val episodes of ``settings`` (its val set, per-house count, starts; seed + 1)."""
    return _episodes(settings.val, settings.val_per_house, settings.seed + 1, settings.houses, settings.starts, "val")


def _house(ep) -> tuple[str, int]:
    return (ep.house_size, ep.house_seed)


def _config(settings: ObjectNavTrainSettings) -> ObjectNavConfig:
    return ObjectNavConfig(max_steps=settings.max_steps)


def _camera(settings: ObjectNavTrainSettings) -> CameraConfig:
    return CameraConfig(width=settings.resolution, height=settings.resolution)


def make_env(episodes: list, settings: ObjectNavTrainSettings, seed: int, expert: bool = False, keep_houses: int = 1):
    """One SB3-ready ObjectNav env over ``episodes`` (`mjhot.gym.DmEnvToGym`, images on), run in their order:
    a new house costs an MJCF compile (seconds), so the episodes of a house run one after another.
    ``expert``: every info carries the geodesic expert's move (`imitation.ExpertLabels`).
    ``keep_houses``: built houses kept open (`mjhot.env.HouseSwitchingEnvironment`)."""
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
        return ExpertLabels(gym_env)
    return gym_env


class PreviousAction(gym.ObservationWrapper):
    """Adds the one-hot of the last move (`policies.learned.networks.actors.PREVIOUS_ACTION`; zeros after a reset)
    to a discrete-move env's observations, as HTP's `PPOObjectNav` feeds it. A memoryless policy that knows
    its last turn need not undo it: without it, the imitated policy's most probable moves alternated left
    and right on the spot (docs/design.md, "Imitation before PPO")."""

    def __init__(self, env) -> None:
        from policies.learned.networks.actors import PREVIOUS_ACTION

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
        from policies.learned.networks.actors import previous_action

        return {**observation, self._key: previous_action(self._last, self._n)}


def vec_env(episodes: list, settings: ObjectNavTrainSettings, processes: int | None = None):
    shards = house_shards(episodes, settings.workers, settings.seed)
    expert = settings.imitation_frames > 0  # the same workers serve the imitation rounds and PPO
    # A worker cycles through its few houses and keeps each built: a rebuild costs a compile and the task's
    # geodesic fields, up to a second in a large house (as long as ~100 moves).
    factories = [
        EnvFactory(make_env, shards[i], settings, settings.seed * 1000 + i, expert, len({_house(e) for e in shards[i]}))
        for i in range(settings.workers)
    ]
    return sb3_vec_env(factories, processes=processes)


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
    from policies.learned.networks.actors import objectnav_lstm_kwargs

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
    from policies.learned.networks.actors import policy_step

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


def warm_start(model, init: str, out: Path) -> dict:
    """Load an exported policy's weights into a fresh PPO ``model`` (its optimiser starts afresh); keep a
    copy of the checkpoint and what made it in ``out`` (init.pt, init.json) for the card."""
    from policies.learned.networks.actors import is_recurrent
    from policies.learned.store import checkpoint_path, load

    path = checkpoint_path("objectnav") if init == "shipped" else Path(init)
    actor, card = load("objectnav", path)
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
        "sha": file_sha(out / "init.pt"),
        "steps": int(card.get("steps", 0)) + int((card.get("init") or {}).get("steps", 0)),
        "command": card.get("command"),
        "val_sampled": card.get("val_sampled"),
    }
    (out / "init.json").write_text(json.dumps(record, indent=2) + "\n")
    return record


_STARTS_WORDS = {
    "any": "any heading",
    "in_view": "the object in sight and in the picture (HTP's hand-over)",
}


def _seeds_words(seeds: int) -> str:
    return "once each" if seeds == 1 else f"each figure the mean over {seeds} sampling seeds"


class ObjectNavTrainer(SB3Trainer):
    """`mjhot train objectnav` (module docstring): PPO (RecurrentPPO with ``--lstm-hidden``) after the DAgger
    rounds of ``--imitation-frames``, from a fresh policy or an exported one (``--init``)."""

    name = "objectnav"
    description = "HTP's object-navigation policy: DAgger from a geodesic expert, then PPO (object_nav='ppo')"
    Settings = ObjectNavTrainSettings
    RESUMABLE = ObjectNavTrainSettings.RESUMABLE
    TB_LOG_NAME = "ppo"
    CHOICES: ClassVar[dict[str, Sequence[str]]] = {"starts": STARTS}
    HELP: ClassVar[dict[str, str]] = {
        "steps": "PPO environment steps in all (a rerun resumes; 0 with --imitation-frames: DAgger alone)",
        "train": "Long-HOT dataset (train split) whose scenes to use",
        "val": "Long-HOT dataset (val split) for the periodic evaluation",
        "val_seeds": "sampling seeds each val figure averages",
        "starts": "train and val starts: any heading 1-5 m from the object, or the object in view (HTP's hand-over)",
        "houses": "only the first N houses of each dataset (0: all)",
        "resolution": "camera width = height, px",
        "max_steps": "episode step limit",
        "workers": "envs (the policy's batch), in one subprocess a core",
        "n_steps": "rollout length per worker",
        "ent_coef": "PPO's entropy bonus",
        "device": "cpu or cuda",
        "init": "start a fresh run from an exported policy (a path, or 'shipped': the package's)",
        "imitation_frames": "DAgger from the geodesic expert before PPO: expert-labelled env steps in all (0: PPO "
        "alone)",
        "imitation_shift": "move each image the imitation fits by up to this many px (0: none)",
        "previous_action": "the policy also sees its last move (as the shipped policy; --no-previous-action: RGB-D "
        "and the object alone)",
        "lstm_hidden": "a recurrent policy (RecurrentPPO) with an LSTM of this many units (0: feed-forward, as "
        "shipped)",
        "lstm_sequence": "DAgger fit sequence length for --lstm-hidden",
    }

    @classmethod
    def defaults(cls) -> ObjectNavTrainSettings:
        return CPU_DEFAULTS

    def algorithm(self) -> type:
        return algorithm(self.settings)[0]

    def inputs(self) -> dict:
        """The datasets' content, and the ``--init`` checkpoint's digest (`policies.learned.store.digest_of`)."""
        from policies.learned.store import digest_of

        s = self.settings
        found = {"dataset train": dataset_sha(s.train), "dataset val": dataset_sha(s.val)}
        if s.init:
            found["checkpoint init"] = digest_of("objectnav", None if s.init == "shipped" else Path(s.init))
        return found

    def prepare(self) -> None:
        s = self.settings
        self.train_eps = _episodes(s.train, s.per_house, s.seed, s.houses, s.starts, "train")
        self.val_eps = val_episodes(s)
        check_disjoint(houses_of(self.train_eps), houses_of(self.val_eps), f"--train {s.train} --val {s.val}")

    def vec_env(self):
        return vec_env(self.train_eps, self.settings)

    def new_model(self, env):
        model = make_ppo(env, self.settings, tensorboard_log=str(self.tb_dir))
        if self.settings.init:
            warm_start(model, self.settings.init, self.out)
        if self.settings.imitation_frames:
            self.imitate(model, env)
        return model

    def bare_model(self, env):
        return make_ppo(env, self.settings, tensorboard_log=str(self.tb_dir))

    def actor_spec(self, model) -> tuple[type, dict]:
        from policies.learned.networks.actors import PREVIOUS_ACTION, ObjectNavActor

        space = model.observation_space
        return ObjectNavActor, {
            "resolution": int(space["robot/rgb"].shape[-1]),
            "objects": int(space["objectgoal"].shape[0]),
            "actions": int(model.action_space.n),
            "previous_action": PREVIOUS_ACTION in space.spaces,
            "lstm_hidden": int(self.settings.lstm_hidden),
        }

    def imitate(self, model, env) -> list:
        """The DAgger rounds before PPO (`policies.learned.training.imitation`), each validated on the val
        episodes as PPO's rows are; the policy ``model`` holds afterwards is where PPO starts."""
        s = self.settings
        return imitate(
            model,
            env,
            ImitationSettings(
                frames=s.imitation_frames, rounds=s.imitation_rounds, sequence=s.lstm_sequence, shift=s.imitation_shift
            ),
            self.out,
            gamma=s.gamma,
            seed=s.seed,
            validate=lambda m: evaluate_sampled(m, self.val_eps, s),
            progress=self.progress,
        )

    def before_learn(self, model, env) -> None:
        if self.settings.imitation_frames:  # the expert's labels are for the rounds alone: PPO's steps skip them
            env.set_attr("labelling", False)

    def evaluate(self, model) -> dict:
        return evaluate_sampled(model, self.val_eps, self.settings)

    def counts(self) -> dict:
        return {"train_episodes": len(self.train_eps), "val_episodes": len(self.val_eps)}

    def shippable(self, command: str) -> dict:
        """The policy alone (`ObjectNavActor`, float16, no optimiser state), measured again as HTP runs it
        (sampled actions, from both kinds of val starts, and the most probable action) for its card."""
        import torch

        from policies.learned.networks.actors import PREVIOUS_ACTION
        from policies.learned.store import pack

        out, run = self.out, self.settings
        model = self.finished_model()
        cls, kwargs = self.actor_spec(model)
        actor, shipped = shipped_actor(cls, kwargs, model)
        val, curve = jsonl(out / "val.jsonl"), jsonl(out / "train.jsonl")
        # The shipped weights as HTP runs them (sampled actions), on the same val episodes as the curve's rows.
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
        card = self.policy_card(
            command,
            model,
            actor,
            round(float(np.median(times[5:])) * 1e3, 3),
            # DAgger's rounds, then PPO's invocations: a run shipped at its last round (--steps 0) has no PPO row.
            imitation_rows(out) + jsonl(out / "runs.jsonl"),
            val_sampled=sampled,
            val_sampled_by_starts=by_starts,
            val_argmax=argmax,
            val_curve=val,
            train_curve=curve,
            init=json.loads((out / "init.json").read_text()) if run.init else None,
            imitation=imitation_rows(out) if run.imitation_frames else None,
        )
        return pack(self.name, actor, kwargs, card)

    def record_keys(self, card: dict) -> tuple[str, ...]:
        keys = ("command", "steps", "parameters", "cpu_inference_ms", "minutes", "val", "val_sampled", "val_argmax")
        return (
            *keys,
            *(("val_sampled_by_starts",) if card.get("val_sampled_by_starts") else ()),
            *(("imitation",) if card.get("imitation") else ()),
            "settings",
            *(("init",) if card.get("init") else ()),
        )

    def card_lines(self, card: dict, checkpoint: Path, curve: Path) -> list[str]:
        """The card of the PPO object-navigation policy; its curve beside it (a candidate has its own)."""
        train, val = card["train_curve"], card["val_curve"]
        series, xs = {}, {}
        if train:
            series["train success (last 100 episodes)"] = [r["success"] for r in train]
            series["train return"] = [r["return"] for r in train]
            xs["train success (last 100 episodes)"] = xs["train return"] = [r["steps"] for r in train]
        series["val success"] = [r["success"] for r in val]
        series["val SPL"] = [r["spl"] for r in val]
        xs["val success"] = xs["val SPL"] = [r["steps"] for r in val]
        plot_curves(series, curve, xs=xs, x_label=f"env steps 0 .. {card['steps']:,}")
        s, code, last = card["settings"], card.get("code", {}), card["val"]
        runs = card.get("runs", [])
        imitated = card.get("imitation") or []
        houses = f" (its first {s['houses']} houses)" if s["houses"] else ""
        lstm = s.get("lstm_hidden", 0)
        algorithm = f"sb3-contrib RecurrentPPO (an LSTM of {lstm} units)" if lstm else "SB3 PPO"
        stem = checkpoint.stem
        title = (
            'The object-navigation policy (`object_nav="ppo"`)'
            if stem == self.stem()
            else f"A candidate object-navigation policy, `{stem}` "
            f'(`object_nav={{"name": "ppo", "checkpoint": "{stem}"}}`)'
        )
        training = (
            f"- Training: {algorithm}, "
            f"{card['steps']:,} env steps, {s['workers']} workers x {s['n_steps']} steps a rollout, "
            f"mini-batch {s['batch']}, {s['epochs']} epochs an update, lr {s['lr']}, gamma {s['gamma']}, entropy "
            f"{s['ent_coef']}; {card['minutes']} minutes over {len(runs)} invocation(s) on "
            f"{', '.join(sorted({r['device'] for r in runs})) or '?'}"
            if card["steps"]
            else f"- Training: DAgger alone (below), {s['workers']} env workers; no PPO step"
        )
        lines = [
            *self.card_header(title, card, checkpoint, "float16, the policy alone"),
            f"- CPU inference: {card['cpu_inference_ms']} ms per step (one thread, batch 1)",
            training,
            *(
                [
                    f"- Started from an exported policy of {card['init']['steps']:,} env steps "
                    f"(`{card['init']['command']}`, "
                    f"sha {card['init']['sha']}, val success {card['init']['val_sampled']['success']:.3f} sampling); "
                    f"the env steps here are this run's, {card['init']['steps'] + card['steps']:,} in all"
                ]
                if card.get("init")
                else []
            ),
            *(
                [
                    "- Imitation before PPO: DAgger from the geodesic expert (`policies.learned.training.imitation`: "
                    f"privileged, train houses only), {s['imitation_frames']:,} expert-labelled env steps over "
                    f"{s['imitation_rounds']} rounds ({sum(r['minutes'] for r in imitated):.1f} minutes; images "
                    f"shifted by up to {s.get('imitation_shift', 0)} px in the fit); "
                    + (
                        f"PPO starts from the policy of the last round; {s['imitation_frames'] + card['steps']:,} env "
                        "steps in all"
                        if card["steps"]
                        else "no PPO after it (`--steps 0`): the shipped policy is the last round's"
                    )
                ]
                if imitated
                else []
            ),
            f"- Train episodes: {s['per_house']} starts 1-5 m (geodesic) from an object in each house of `{s['train']}`"
            f"{houses}, {_STARTS_WORDS[s.get('starts', 'any')]}; "
            f"{s['resolution']} x {s['resolution']} px RGB-D; episodes end on success or after {s['max_steps']} steps",
            f"- Val episodes: {s['val_per_house']} per house of `{s['val']}` (the same starts as the train episodes), "
            f"{_seeds_words(s.get('val_seeds', 1))}, actions sampled from a seeded generator (as HTP acts); at export "
            "the shipped weights again, sampling and taking the most probable action, and sampling from the other "
            "kind of starts",
            f"- Machine: {card.get('machine', {}).get('machine')}; code: {code_text(code)}",
            "",
            "## Quality on val",
            "",
            "| policy | env steps | val episodes | success | SPL | mean steps |",
            "|---|---|---|---|---|---|",
            *[
                f"| {who} | {r['steps']:,} | {r['episodes']} | {r['success']:.3f} | {r['spl']:.3f} "
                f"| {r['mean_steps']:.1f} |"
                for who, r in (
                    ("sampled actions, the run's float32 weights (the curve below)", last),
                    ("sampled actions, the shipped float16 weights (HTP's default)", card["val_sampled"]),
                    ("the most probable action, the shipped weights", card["val_argmax"]),
                    *(
                        (f"sampled actions, the shipped weights, val starts {_STARTS_WORDS[k]}", r)
                        for k, r in (card.get("val_sampled_by_starts") or {}).items()
                        if k != s.get("starts", "any")
                    ),
                )
            ],
            "",
            "## Learning curve",
            "",
            f"![learning curve]({curve.name})",
            "",
            *(
                [
                    "DAgger rounds (before PPO; frames: the expert-labelled env steps of all rounds so far; agreement: "
                    "the policy's most probable move against the expert's on those frames):",
                    "",
                    "| round | beta | frames | agreement | val success | val SPL |",
                    "|---|---|---|---|---|---|",
                    *[
                        f"| {r['round'] + 1} | {r['beta']:g} | {r['frames_in_all']:,} | {r['agreement']:.3f} "
                        f"| {r['val']['success']:.3f} | {r['val']['spl']:.3f} |"
                        for r in imitated
                    ],
                    "",
                    "PPO (env steps of PPO alone):",
                    "",
                ]
                if imitated
                else []
            ),
            "| env steps | val success | val SPL |",
            "|---|---|---|",
            *[f"| {r['steps']:,} | {r['success']:.3f} | {r['spl']:.3f} |" for r in val],
        ]
        return lines
