"""The paper's flat end-to-end baselines (section 5, appendix B.1 and B.2) as Long-HOT sees them: NoMap and
OracleMap (Occ) / (Occ+Obj), the Gymnasium env each one trains on (`make_baseline_env`) and the agent of the
benchmark that runs a trained policy (`FlatAgent`).

Their networks are `policies.learned.networks.flat` (the encoder, for sb3-contrib's `RecurrentPPO`), what
each one observes `policies.learned.baselines.specs`, their training `policies.learned.training.flat`.
Actions: FORWARD, TURN_LEFT, TURN_RIGHT, PICKUP, DROP; reward: the task's (appendix eq. (1),
`mjhot.tasks.longhot`). OracleMap-Waypoints (`policies.learned.baselines.waypoints`) chooses waypoints instead.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import torch
from gymnasium import spaces

from mjhot.agents import AgentBase
from mjhot.gym import make_longhot_gym, sb3_images
from policies.learned import store
from policies.learned.baselines.specs import OBJECTS, OCCUPANCY, Baseline, baseline
from policies.learned.networks.actors import recurrent_step
from policies.learned.safe import UnsafeFileError, read_torch
from policies.learned.training.sb3 import RUN_KIND, saved_model


class MapCells(gym.ObservationWrapper):
    """The ground-truth maps as (cells, cells) integer grids (not images): SB3 neither transposes nor scales
    them, so the extractor sees the cell classes as the task gives them."""

    def __init__(self, env: gym.Env) -> None:
        super().__init__(env)
        spaces_ = dict(env.observation_space.spaces)
        for key in (OCCUPANCY, OBJECTS):
            if key in spaces_:
                h, w = spaces_[key].shape[:2]
                spaces_[key] = spaces.Box(0, 255, (h, w), np.uint8)
        self.observation_space = spaces.Dict(spaces_)

    def observation(self, observation: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
        out = dict(observation)
        for key in (OCCUPANCY, OBJECTS):
            if key in out:
                out[key] = np.ascontiguousarray(out[key].reshape(out[key].shape[:2]))
        return out


def make_baseline_env(
    name: str, dataset: str = "train_mini", resolution: int = 64, seed: int = 0, order: str = "random", **config: Any
) -> gym.Env:
    """Long-HOT over ``dataset`` as baseline ``name`` sees it: SB3 images at ``resolution`` px, the hand and
    goal states, the previous action, and for OracleMap the ground-truth maps (the task's privileged
    observations). ``order``: the dataset's episodes in ``"random"`` or ``"sequential"`` order (a new house
    costs an MJCF compile). ``config``: `LongHOTConfig` fields (e.g. ``max_steps``)."""
    b = baseline(name)
    env = make_longhot_gym(
        dataset,
        keys=b.keys,
        seed=seed,
        order=order,
        camera={"width": resolution, "height": resolution},
        privileged=b.privileged,
        **config,
    )
    return MapCells(env) if b.maps else env


def policy_observation(spec: Baseline, obs: dict, space: spaces.Dict) -> dict[str, np.ndarray]:
    """A benchmark observation (a dm_env time step's) as ``spec``'s policy, trained on ``space``, sees it:
    SB3 images at the training resolution from the benchmark's camera (`mjhot.gym.sb3_images`), the hand
    and goal states, the previous action, and the maps as (cells, cells) class grids."""
    k, trained = int(np.asarray(obs["goal_state"]).shape[0]), int(space["goal_state"].shape[0])
    if k != trained:
        raise ValueError(
            f"the {spec.label} policy was trained for K = {trained} targets, this episode has K = {k}: train one "
            f"for it with `mjhot train {spec.name}` on such a dataset"
        )
    out = {
        "hand_state": np.asarray(obs["hand_state"], np.float32),
        "goal_state": np.asarray(obs["goal_state"], np.float32),
    }
    if spec.images:
        size = int(space["robot/rgb"].shape[-1])
        out["robot/rgb"], out["robot/depth"] = sb3_images(
            np.asarray(obs["robot/rgb"]), np.asarray(obs["robot/depth"]), size
        )
        out["prev_action"] = np.asarray(obs["prev_action"], np.int32).reshape(1)
    for key in spec.maps:
        if key not in obs:
            raise ValueError(f"{spec.label} reads {key}: run it in a privileged environment")
        grid = np.asarray(obs[key])
        out[key] = np.ascontiguousarray(grid.reshape(grid.shape[:2]).astype(np.uint8))
        if out[key].shape != space[key].shape:
            raise ValueError(
                f"{key} is {out[key].shape} here, the policy was trained on {space[key].shape}: evaluate with the "
                "training's oracle_map_cells"
            )
    return out


class FlatAgent(AgentBase):
    """A flat baseline as an agent of the contract (`mjhot.agents`): the trained policy (an `FlatActor`
    checkpoint of `policies.learned.store`, or a training run's ``checkpoint.pt``; never an SB3 ``.zip``,
    which unpickles code) fed the observations as
    its training env gives them (`mjhot.gym.sb3_images` from the benchmark's camera, the hand and goal
    states, the previous action, the maps for OracleMap), the LSTM state carried through the episode. Actions
    are sampled from the policy with the agent's seeded generator, as the paper's habitat-baselines
    evaluation samples them (``deterministic``: the most probable action)."""

    BASELINE = "nomap"

    def __init__(self, checkpoint: str | None = None, deterministic: bool = False, seed: int = 0) -> None:
        torch.set_num_threads(1)  # evaluation parallelises over episodes, one process each
        self.spec = baseline(self.BASELINE)
        self.requires_privileged = self.spec.privileged
        if checkpoint is not None and str(checkpoint).endswith(".zip"):
            raise UnsafeFileError(
                f"{checkpoint}: an SB3 .zip holds cloudpickled objects, whose loading could run code, and mjhot does "
                f"not load one; give a training run's checkpoint.pt, or export the run (`mjhot train {self.BASELINE} "
                "--export --checkpoint FILE.pt`)"
            )
        fix = f"train and export it again (`mjhot train {self.BASELINE} --export`)"
        if checkpoint is not None and _is_run_checkpoint(checkpoint, fix):
            model = saved_model(checkpoint, fix)
            self.card = {"command": None, "steps": int(model.num_timesteps)}
            settings = Path(checkpoint).with_name("settings.json")  # the run folder's (policies.learned.training.base)
            if settings.exists():
                self.card["settings"] = json.loads(settings.read_text())
            self.policy = model.policy
            space = model.observation_space
        else:
            net, self.card = store.load(self.BASELINE, checkpoint)
            self.policy, space = net.policy, net.observation_space
        self.space = space
        self.deterministic = bool(deterministic)
        self.rng = np.random.default_rng(seed)
        self.reset()

    def seed(self, seed: int) -> None:
        self.rng = np.random.default_rng(seed)

    def reset(self) -> None:
        self.state = None
        self.start = np.ones((1,), dtype=bool)

    def observation(self, obs: dict) -> dict[str, np.ndarray]:
        return policy_observation(self.spec, obs, self.space)

    def __call__(self, time_step) -> int:
        action, self.state = recurrent_step(
            self.policy,
            self.observation(time_step.observation),
            self.state,
            self.start,
            None if self.deterministic else self.rng,
        )
        self.start[:] = False
        return action


def _is_run_checkpoint(path: str | Path, fix: str) -> bool:
    """Whether ``path`` is a training run's checkpoint (`policies.learned.training.sb3.save_run`, e.g. a run
    folder's ``checkpoint.pt``), not an exported one (read as plain data, `policies.learned.safe`)."""
    path = Path(path)
    if path.suffix != ".pt" or not path.exists():
        return False
    saved = read_torch(path, fix)
    return isinstance(saved, dict) and saved.get("kind") == RUN_KIND


class NoMapAgent(FlatAgent):
    BASELINE = "nomap"


class OracleMapOccAgent(FlatAgent):
    BASELINE = "oraclemap-occ"


class OracleMapOccObjAgent(FlatAgent):
    BASELINE = "oraclemap-occobj"
