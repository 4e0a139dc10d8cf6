"""The networks of HTP's learned perception (paper section 4.1, appendix B.3), on 4-channel RGB-D input
(`policies.learned.frames.network_input`: RGB and depth / 8 m in [0, 1], channel-first).

* `ClosenessCNN` -- F_O: one closeness score in [0, 1] per target colour, the container and the goal.
* `ExplorationCNN` -- the CNN exploration scorer: three sector scores (>= 0) for the node-directions
  theta - 1, theta, theta + 1.
* `AutoEncoder` -- F_A: a ResNet-18-style encoder (four stages of two basic residual blocks, at a quarter of
  ResNet-18's widths) to a 32-d latent, and a decoder back to the RGB-D frame; the latent is the node-direction
  feature of the topological graph.

The paper fixes none of the input sizes. The CNNs read 128 x 128 frames (a target 5 m away is still about
3 x 6 pixels there) and the auto-encoder 64 x 64 (it encodes a room's look, not small objects): with these
each trainer's CPU default fits its time budget (`policies.learned.train`).
"""

from __future__ import annotations

import numpy as np
import torch
from torch import nn
from torch.nn import functional as F


def _conv(cin: int, cout: int, kernel: int, stride: int) -> nn.Sequential:
    return nn.Sequential(
        nn.Conv2d(cin, cout, kernel, stride, kernel // 2, bias=False), nn.BatchNorm2d(cout), nn.ReLU(inplace=True)
    )


class ConvTrunk(nn.Module):
    """Five stride-2 convolutions, 128 x 128 x 4 -> 4 x 4 x 128, flattened."""

    def __init__(self, in_channels: int = 4, resolution: int = 128) -> None:
        super().__init__()
        if resolution % 32:
            raise ValueError(f"the CNNs need a resolution divisible by 32, got {resolution}")
        self.layers = nn.Sequential(
            _conv(in_channels, 32, 5, 2),
            _conv(32, 64, 3, 2),
            _conv(64, 96, 3, 2),
            _conv(96, 128, 3, 2),
            _conv(128, 128, 3, 2),
        )
        self.out_dim = 128 * (resolution // 32) ** 2

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.layers(x).flatten(1)


class ClosenessCNN(nn.Module):
    """F_O: RGB-D -> (B, K + 2) closeness scores in [0, 1] (targets 0..K-1, container, goal)."""

    def __init__(self, k: int, resolution: int = 128) -> None:
        super().__init__()
        self.k, self.resolution = int(k), int(resolution)
        self.trunk = ConvTrunk(4, resolution)
        self.head = nn.Sequential(nn.Linear(self.trunk.out_dim, 256), nn.ReLU(inplace=True), nn.Linear(256, self.k + 2))

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return torch.sigmoid(self.head(self.trunk(x)))


class ExplorationCNN(nn.Module):
    """RGB-D -> (B, 3) exploration scores (>= 0) of the sectors -45..-15, -15..15, 15..45 degrees."""

    def __init__(self, resolution: int = 128) -> None:
        super().__init__()
        self.resolution = int(resolution)
        self.trunk = ConvTrunk(4, resolution)
        self.head = nn.Sequential(nn.Linear(self.trunk.out_dim, 256), nn.ReLU(inplace=True), nn.Linear(256, 3))

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return F.softplus(self.head(self.trunk(x)))


class BasicBlock(nn.Module):
    """ResNet's basic block: two 3x3 convolutions and a (projected where the shape changes) shortcut."""

    def __init__(self, cin: int, cout: int, stride: int) -> None:
        super().__init__()
        self.conv1 = nn.Conv2d(cin, cout, 3, stride, 1, bias=False)
        self.bn1 = nn.BatchNorm2d(cout)
        self.conv2 = nn.Conv2d(cout, cout, 3, 1, 1, bias=False)
        self.bn2 = nn.BatchNorm2d(cout)
        self.shortcut = (
            nn.Identity()
            if stride == 1 and cin == cout
            else nn.Sequential(nn.Conv2d(cin, cout, 1, stride, bias=False), nn.BatchNorm2d(cout))
        )

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        y = F.relu(self.bn1(self.conv1(x)), inplace=True)
        return F.relu(self.bn2(self.conv2(y)) + self.shortcut(x), inplace=True)


class AutoEncoder(nn.Module):
    """F_A: (B, 4, R, R) -> latent (B, 32) -> reconstruction (B, 4, 64, 64) in [0, 1]. Frames larger than
    64 x 64 are area-averaged to 64 first (the reconstruction target is that frame)."""

    WIDTHS = (16, 32, 64, 128)

    def __init__(self, latent: int = 32, size: int = 64) -> None:
        super().__init__()
        self.latent_dim, self.size = int(latent), int(size)
        w = self.WIDTHS
        self.stem = _conv(4, w[0], 3, 2)  # 64 -> 32
        stages, cin = [], w[0]
        for i, cout in enumerate(w):
            stages += [BasicBlock(cin, cout, 1 if i == 0 else 2), BasicBlock(cout, cout, 1)]
            cin = cout
        self.encoder = nn.Sequential(*stages)  # 32 -> 4
        self.to_latent = nn.Linear(w[-1], self.latent_dim)
        self.from_latent = nn.Linear(self.latent_dim, w[-1] * 4 * 4)
        ups, cin = [], w[-1]
        for cout in (*w[::-1][1:], 16):  # 4 -> 8 -> 16 -> 32 -> 64
            ups += [nn.Upsample(scale_factor=2, mode="nearest"), _conv(cin, cout, 3, 1)]
            cin = cout
        self.decoder = nn.Sequential(*ups, nn.Conv2d(cin, 4, 3, 1, 1))

    def target(self, x: torch.Tensor) -> torch.Tensor:
        """The frame the decoder reconstructs: ``x`` at 64 x 64."""
        return x if x.shape[-1] == self.size else F.adaptive_avg_pool2d(x, self.size)

    def encode(self, x: torch.Tensor) -> torch.Tensor:
        h = self.encoder(self.stem(self.target(x)))
        return self.to_latent(h.mean(dim=(2, 3)))

    def decode(self, z: torch.Tensor) -> torch.Tensor:
        h = self.from_latent(z).view(z.shape[0], self.WIDTHS[-1], 4, 4)
        return torch.sigmoid(self.decoder(h))

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.decode(self.encode(x))


PREVIOUS_ACTION = "prev_action"  # one-hot of the policy's last move in this approach (zeros at its start)


def previous_action(last: int | None, actions: int) -> np.ndarray:
    """The `PREVIOUS_ACTION` observation: the one-hot of ``last`` over ``actions`` moves, zeros for None."""
    out = np.zeros(actions, np.float32)
    if last is not None:
        out[last] = 1.0
    return out


class ObjectNavActor(nn.Module):
    """The object-navigation policy `mjhot train objectnav` trains, as shipped: SB3's
    `MultiInputActorCriticPolicy` (a NatureCNN per image, the vectors through a flatten, shared MLP heads), or
    with ``lstm_hidden`` > 0 sb3-contrib's recurrent one (the same features through an LSTM of that many units
    for the actor and another for the critic, as `RecurrentPPO`'s ``MultiInputLstmPolicy`` builds it), over
    the observation space of the training env (`mjhot.gym`: ``robot/rgb`` (3, R, R) uint8, ``robot/depth``
    (1, R, R) uint8 over 0..10 m, ``objectgoal`` one-hot over the K + 2 objects, and with ``previous_action``
    the one-hot of its last move, `PREVIOUS_ACTION`), rebuilt from these plain arguments so a checkpoint needs
    no pickled spaces. `step` is the one way to act for both kinds: it carries the recurrent state."""

    def __init__(
        self,
        resolution: int = 64,
        objects: int = 6,
        actions: int = 3,
        previous_action: bool = False,
        lstm_hidden: int = 0,
    ) -> None:
        super().__init__()
        from gymnasium import spaces

        self.resolution, self.objects, self.actions = int(resolution), int(objects), int(actions)
        self.previous_action, self.lstm_hidden = bool(previous_action), int(lstm_hidden)
        r = self.resolution
        keys = {
            "objectgoal": spaces.Box(0.0, 1.0, (self.objects,), np.float32),
            "robot/depth": spaces.Box(0, 255, (1, r, r), np.uint8),
            "robot/rgb": spaces.Box(0, 255, (3, r, r), np.uint8),
        }
        if self.previous_action:
            keys[PREVIOUS_ACTION] = spaces.Box(0.0, 1.0, (self.actions,), np.float32)
        self.observation_space = spaces.Dict(keys)
        if self.lstm_hidden:
            from sb3_contrib.common.recurrent.policies import RecurrentMultiInputActorCriticPolicy

            self.policy = RecurrentMultiInputActorCriticPolicy(
                self.observation_space,
                spaces.Discrete(self.actions),
                lr_schedule=lambda _: 0.0,
                **objectnav_lstm_kwargs(self.lstm_hidden),
            )
        else:
            from stable_baselines3.common.policies import MultiInputActorCriticPolicy

            self.policy = MultiInputActorCriticPolicy(
                self.observation_space, spaces.Discrete(self.actions), lr_schedule=lambda _: 0.0
            )

    @property
    def recurrent(self) -> bool:
        return self.lstm_hidden > 0

    def forward(self, obs: dict[str, torch.Tensor]) -> torch.Tensor:
        """Action logits, (B, actions), from a batch of observations as tensors (images still uint8), each the
        first of its episode for a recurrent policy."""
        if self.recurrent:
            n = next(iter(obs.values())).shape[0]
            dist, _ = self.policy.get_distribution(obs, zero_state(self.policy, n), torch.ones(n))
            return dist.distribution.logits
        return self.policy.get_distribution(obs).distribution.logits

    def step(self, obs: dict[str, np.ndarray], state=None) -> tuple[np.ndarray, object]:
        """The action probabilities for one observation as the env gives it and the state for the next one
        (`policy_step`)."""
        return policy_step(self.policy, obs, state)

    def probabilities(self, obs: dict[str, np.ndarray]) -> np.ndarray:
        """The action probabilities for one observation of a feed-forward policy (a recurrent one needs its
        state: `step`)."""
        if self.recurrent:
            raise TypeError("a recurrent object-nav policy carries a state between frames: call step(obs, state)")
        return self.step(obs)[0]


def is_recurrent(policy) -> bool:
    """Whether ``policy`` is sb3-contrib's recurrent actor-critic (an LSTM between features and heads)."""
    return hasattr(policy, "lstm_actor")


def zero_state(policy, n: int) -> tuple[torch.Tensor, torch.Tensor]:
    """The (hidden, cell) state an episode of a recurrent ``policy`` starts from, for ``n`` envs or stretches."""
    lstm = policy.lstm_actor
    zeros = torch.zeros(lstm.num_layers, n, lstm.hidden_size, device=policy.device)
    return zeros, zeros


def policy_step(policy, obs: dict[str, np.ndarray], state=None) -> tuple[np.ndarray, object]:
    """One step of an SB3 actor-critic ``policy`` (feed-forward, or sb3-contrib's recurrent one) on one
    observation (numpy arrays, no batch axis): the action probabilities and the state to pass with the next
    observation of the episode. ``state`` None starts an episode; a feed-forward policy's state stays None."""
    with torch.no_grad():
        tensors, _ = policy.obs_to_tensor(obs)
        if not is_recurrent(policy):
            return policy.get_distribution(tensors).distribution.probs[0].cpu().numpy(), None
        start = torch.ones(1, device=policy.device) if state is None else torch.zeros(1, device=policy.device)
        dist, state = policy.get_distribution(tensors, zero_state(policy, 1) if state is None else state, start)
        return dist.distribution.probs[0].cpu().numpy(), state


def objectnav_lstm_kwargs(lstm_hidden: int) -> dict:
    """The recurrent object-nav policy's LSTM settings, one home for the trainer's RecurrentPPO and the
    shipped `ObjectNavActor`: one layer of ``lstm_hidden`` units, a separate LSTM for the critic."""
    return {"lstm_hidden_size": int(lstm_hidden), "n_lstm_layers": 1, "shared_lstm": False, "enable_critic_lstm": True}


class FlatActor(nn.Module):
    """A flat baseline's policy as shipped (`policies.learned.baselines`): sb3-contrib's recurrent
    multi-input actor-critic over `FlatAgentExtractor`, rebuilt from plain arguments so a checkpoint needs no
    pickled spaces (as `ObjectNavActor` is)."""

    def __init__(
        self, baseline: str = "nomap", k: int = 4, resolution: int = 64, cells: int = 64, lstm_hidden: int = 256
    ) -> None:
        super().__init__()
        from gymnasium import spaces
        from sb3_contrib.common.recurrent.policies import RecurrentMultiInputActorCriticPolicy

        from policies.learned.baselines import baseline as spec
        from policies.learned.baselines import observation_space, policy_kwargs

        b = spec(baseline)
        self.baseline, self.k, self.resolution, self.cells = b.name, int(k), int(resolution), int(cells)
        self.observation_space = observation_space(self.k, self.resolution, b.maps, self.cells, b.images)
        self.action_space = spaces.Discrete(b.actions)
        self.policy = RecurrentMultiInputActorCriticPolicy(
            self.observation_space, self.action_space, lr_schedule=lambda _: 0.0, **policy_kwargs(lstm_hidden)
        )


def recurrent_step(policy, obs: dict[str, np.ndarray], state, episode_start: np.ndarray, rng=None):
    """One step of sb3-contrib's recurrent policy on one observation (numpy arrays, no batch axis) with its
    state as numpy arrays (`policy_step` with an explicit episode start): the action and the LSTM state after
    it. ``rng`` (a `np.random.Generator`) samples the action from the policy's distribution, as the paper's
    habitat-baselines evaluation does; None takes the most probable one. SB3's own ``predict`` samples with
    torch's global generator, which no seed of ours reaches."""
    policy.set_training_mode(False)
    start = state is None or bool(np.asarray(episode_start).any())  # a start zeroes the state it is given
    carried = None if start else tuple(torch.as_tensor(x, dtype=torch.float32) for x in state)
    p, lstm = policy_step(policy, obs, carried)
    p = p.astype(np.float64)
    action = int(np.argmax(p)) if rng is None else int(rng.choice(len(p), p=p / p.sum()))
    return action, (lstm[0].numpy(), lstm[1].numpy())
