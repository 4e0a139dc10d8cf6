"""The paper's flat end-to-end baselines (section 5, appendix B.1 and B.2): NoMap and OracleMap (Occ) /
(Occ+Obj), as stable-baselines3 feature extractors for sb3-contrib's `RecurrentPPO`, and the Long-HOT
Gymnasium env each one sees.

`FlatAgentExtractor` is the architecture of B.1, with B.2's map branch when the observation space holds the
ground-truth maps:

- RGB-D (RGB and depth stacked, 4 channels, scaled to 0..1): three conv layers (kernels 8/4/3, strides
  4/2/1, channels 32/64/32), flattened, a linear layer to 512;
- the hand state (K + 1) and the goal state (K), each through a dense layer to 32;
- the previous action (-1 before the first step) through a 32-d embedding;
- OracleMap only: the 10 m x 10 m egocentric ground-truth map (`privileged/occupancy_map`, with
  `privileged/object_map` for Occ+Obj), one class per cell (free, obstacle, and for Occ+Obj each object's
  id) embedded to 16, a map encoder (kernels 4/3/2, strides 3/1/1, channels 32/64/32) to 256.

The features are concatenated; RecurrentPPO's LSTM (`MultiInputLstmPolicy`) takes them and feeds the policy
and value heads. Actions: FORWARD, TURN_LEFT, TURN_RIGHT, PICKUP, DROP; reward: the task's (appendix
eq. (1), `mjhot.tasks.longhot`). OracleMap-Waypoints (`policies.learned.waypoints`) is the same extractor
over the maps, hand and goal state alone (no images, no previous action), choosing waypoints instead.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar

import gymnasium as gym
import numpy as np
import torch
from gymnasium import spaces
from stable_baselines3.common.torch_layers import BaseFeaturesExtractor
from torch import nn

from mjhot.agents import AgentBase

OCCUPANCY, OBJECTS = "privileged/occupancy_map", "privileged/object_map"
IMAGE_KEYS = ("robot/rgb", "robot/depth")
STATE_KEYS = ("hand_state", "goal_state")
BASE_KEYS = (*IMAGE_KEYS, *STATE_KEYS, "prev_action")


@dataclass(frozen=True)
class Baseline:
    """What a flat baseline observes (the base keys, or only the hand and goal state without ``images``,
    and the ground-truth maps it adds) and how many actions it chooses from."""

    name: str
    label: str
    maps: tuple[str, ...] = ()
    images: bool = True  # RGB-D and the previous action (OracleMap-Waypoints: neither)
    actions: int = 5  # FORWARD, TURN_LEFT, TURN_RIGHT, PICKUP, DROP

    @property
    def keys(self) -> tuple[str, ...]:
        return (BASE_KEYS if self.images else STATE_KEYS) + self.maps

    @property
    def privileged(self) -> bool:
        return bool(self.maps)


BASELINES: dict[str, Baseline] = {
    b.name: b
    for b in (
        Baseline("nomap", "NoMap"),
        Baseline("oraclemap-occ", "OracleMap (Occ)", (OCCUPANCY,)),
        Baseline("oraclemap-occobj", "OracleMap (Occ+Obj)", (OCCUPANCY, OBJECTS)),
        # M = 100 waypoint bins x {PICKUP, DROP} (`policies.learned.waypoints`).
        Baseline("oraclemap-waypoints", "OracleMap-Waypoints", (OCCUPANCY, OBJECTS), images=False, actions=200),
    )
}


def baseline(name: str) -> Baseline:
    if name not in BASELINES:
        raise ValueError(f"unknown flat baseline {name!r}: choose from {sorted(BASELINES)}")
    return BASELINES[name]


def _conv(in_channels: int, kernels: tuple[int, ...], strides: tuple[int, ...], channels: tuple[int, ...]):
    layers: list[nn.Module] = []
    for k, s, c in zip(kernels, strides, channels, strict=True):
        layers += [nn.Conv2d(in_channels, c, kernel_size=k, stride=s), nn.ReLU()]
        in_channels = c
    return nn.Sequential(*layers, nn.Flatten())


def _flat_size(net: nn.Module, shape: tuple[int, ...]) -> int:
    with torch.no_grad():
        return int(net(torch.zeros(1, *shape)).shape[1])


class FlatAgentExtractor(BaseFeaturesExtractor):
    """NoMap's (B.1) encoder, with OracleMap's map branch (B.2) when the space holds the maps."""

    IMAGE: ClassVar[dict] = {"kernels": (8, 4, 3), "strides": (4, 2, 1), "channels": (32, 64, 32)}
    MAP: ClassVar[dict] = {"kernels": (4, 3, 2), "strides": (3, 1, 1), "channels": (32, 64, 32)}

    def __init__(
        self,
        observation_space: spaces.Dict,
        image_dim: int = 512,
        state_dim: int = 32,
        map_embedding: int = 16,
        map_dim: int = 256,
    ) -> None:
        have = observation_space.spaces
        self.images = all(k in have for k in IMAGE_KEYS)
        self.maps = tuple(k for k in (OCCUPANCY, OBJECTS) if k in have)
        need = BASE_KEYS if self.images or not self.maps else STATE_KEYS
        missing = [k for k in need if k not in have]
        if missing:
            raise ValueError(
                f"a flat baseline needs the observations {list(BASE_KEYS)} (or, with the maps, at least "
                f"{list(STATE_KEYS)}); missing {missing}"
            )
        if self.maps and self.maps[0] != OCCUPANCY:
            raise ValueError("the object map comes with the occupancy map (OracleMap (Occ+Obj))")
        k = int(have["goal_state"].shape[0])
        self.k = k
        # Cell classes: 0 free, 1 obstacle, and with the object map 1 + id for ids 1..K+2 (targets,
        # container, goal).
        self.classes = 2 + (k + 2 if OBJECTS in self.maps else 0)
        features = (image_dim + state_dim if self.images else 0) + 2 * state_dim + (map_dim if self.maps else 0)
        super().__init__(observation_space, features)
        if self.images:
            rgb, depth = have["robot/rgb"].shape, have["robot/depth"].shape
            if rgb[0] != 3 or depth[0] != 1 or rgb[1:] != depth[1:]:
                raise ValueError(f"RGB {rgb} and depth {depth} must be channel-first images of one size")
            self.image = _conv(4, **self.IMAGE)
            self.image_fc = nn.Sequential(nn.Linear(_flat_size(self.image, (4, *rgb[1:])), image_dim), nn.ReLU())
            self.prev_action = nn.Embedding(6, state_dim)  # -1 (none yet) and the 5 actions
        self.hand = nn.Sequential(nn.Linear(k + 1, state_dim), nn.ReLU())
        self.goal = nn.Sequential(nn.Linear(k, state_dim), nn.ReLU())
        if self.maps:
            cells = observation_space[OCCUPANCY].shape[-2:]
            self.map_embedding = nn.Embedding(self.classes, map_embedding)
            self.map = _conv(map_embedding, **self.MAP)
            self.map_fc = nn.Sequential(nn.Linear(_flat_size(self.map, (map_embedding, *cells)), map_dim), nn.ReLU())

    def cell_classes(self, obs: dict[str, torch.Tensor]) -> torch.Tensor:
        """(B, H, W) long: 0 free, 1 obstacle, 1 + id where the object map marks object id."""
        occ = obs[OCCUPANCY].long().clamp(0, 1)
        if OBJECTS not in self.maps:
            return occ
        ids = obs[OBJECTS].long().clamp(0, self.k + 2)
        return torch.where(ids > 0, ids + 1, occ)

    def forward(self, obs: dict[str, torch.Tensor]) -> torch.Tensor:
        # The order of the parts is the LSTM's input layout: trained checkpoints depend on it.
        parts = [self.hand(obs["hand_state"].float()), self.goal(obs["goal_state"].float())]
        if self.images:
            rgbd = torch.cat([obs["robot/rgb"], obs["robot/depth"]], dim=1).float() / 255.0
            action = self.prev_action(obs["prev_action"].long().reshape(-1).clamp(-1, 4) + 1)
            parts = [self.image_fc(self.image(rgbd)), *parts, action]
        if self.maps:
            cells = self.map_embedding(self.cell_classes(obs)).permute(0, 3, 1, 2)
            parts.append(self.map_fc(self.map(cells)))
        return torch.cat(parts, dim=1)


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
    from mjhot.gym import make_longhot_gym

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


def policy_kwargs(lstm_hidden: int = 256) -> dict[str, Any]:
    """RecurrentPPO's `MultiInputLstmPolicy` over `FlatAgentExtractor` (which scales the images itself)."""
    return {
        "features_extractor_class": FlatAgentExtractor,
        "normalize_images": False,
        "lstm_hidden_size": int(lstm_hidden),
        "n_lstm_layers": 1,
    }


def observation_space(
    k: int, resolution: int, maps: tuple[str, ...] = (), cells: int = 64, images: bool = True
) -> spaces.Dict:
    """The observation space a flat baseline's env gives (`make_baseline_env`), from plain arguments."""
    d: dict[str, spaces.Space] = {
        "goal_state": spaces.Box(0.0, 1.0, (k,), np.float32),
        "hand_state": spaces.Box(0.0, 1.0, (k + 1,), np.float32),
    }
    if images:
        d["prev_action"] = spaces.Box(-1, 4, (1,), np.int32)
        d["robot/depth"] = spaces.Box(0, 255, (1, resolution, resolution), np.uint8)
        d["robot/rgb"] = spaces.Box(0, 255, (3, resolution, resolution), np.uint8)
    d.update({m: spaces.Box(0, 255, (cells, cells), np.uint8) for m in maps})
    return spaces.Dict(d)


def policy_observation(spec: Baseline, obs: dict, space: spaces.Dict) -> dict[str, np.ndarray]:
    """A benchmark observation (a dm_env time step's) as ``spec``'s policy, trained on ``space``, sees it:
    SB3 images at the training resolution from the benchmark's camera (`mjhot.gym.sb3_images`), the hand
    and goal states, the previous action, and the maps as (cells, cells) class grids."""
    from mjhot.gym import sb3_images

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
    checkpoint of `policies.learned.store`, or a training run's ``checkpoint.zip``) fed the observations as
    its training env gives them (`mjhot.gym.sb3_images` from the benchmark's camera, the hand and goal
    states, the previous action, the maps for OracleMap), the LSTM state carried through the episode. Actions
    are sampled from the policy with the agent's seeded generator, as the paper's habitat-baselines
    evaluation samples them (``deterministic``: the most probable action)."""

    BASELINE = "nomap"

    def __init__(self, checkpoint: str | None = None, deterministic: bool = False, seed: int = 0) -> None:
        import torch

        torch.set_num_threads(1)  # evaluation parallelises over episodes, one process each
        self.spec = baseline(self.BASELINE)
        self.requires_privileged = self.spec.privileged
        if checkpoint is not None and str(checkpoint).endswith(".zip"):
            import json
            from pathlib import Path

            from sb3_contrib import RecurrentPPO

            model = RecurrentPPO.load(checkpoint, device="cpu")
            self.card = {"command": None, "steps": int(model.num_timesteps)}
            settings = Path(checkpoint).with_name("settings.json")  # the run folder's (policies.learned.sb3_run)
            if settings.exists():
                self.card["settings"] = json.loads(settings.read_text())
            self.policy = model.policy
            space = model.observation_space
        else:
            from policies.learned import store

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
        from policies.learned.models import recurrent_step

        action, self.state = recurrent_step(
            self.policy,
            self.observation(time_step.observation),
            self.state,
            self.start,
            None if self.deterministic else self.rng,
        )
        self.start[:] = False
        return action


class NoMapAgent(FlatAgent):
    BASELINE = "nomap"


class OracleMapOccAgent(FlatAgent):
    BASELINE = "oraclemap-occ"


class OracleMapOccObjAgent(FlatAgent):
    BASELINE = "oraclemap-occobj"
