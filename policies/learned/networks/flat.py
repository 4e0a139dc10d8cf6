"""The flat baselines' encoder (paper appendix B.1, with B.2's map branch) as a stable-baselines3 feature
extractor for sb3-contrib's `RecurrentPPO`, and the policy and observation space it is built over.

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
and value heads. OracleMap-Waypoints is the same extractor over the maps, hand and goal state alone (no
images, no previous action). What each baseline observes: `policies.learned.baselines.specs`.
"""

from __future__ import annotations

from typing import Any, ClassVar

import torch
from gymnasium import spaces
from stable_baselines3.common.torch_layers import BaseFeaturesExtractor
from torch import nn

from policies.learned.baselines.specs import BASE_KEYS, IMAGE_KEYS, OBJECTS, OCCUPANCY, STATE_KEYS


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


def policy_kwargs(lstm_hidden: int = 256) -> dict[str, Any]:
    """RecurrentPPO's `MultiInputLstmPolicy` over `FlatAgentExtractor` (which scales the images itself)."""
    return {
        "features_extractor_class": FlatAgentExtractor,
        "normalize_images": False,
        "lstm_hidden_size": int(lstm_hidden),
        "n_lstm_layers": 1,
    }
