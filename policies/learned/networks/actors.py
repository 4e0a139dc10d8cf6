"""The shipped policies of the learned modules that act (object navigation, the flat baselines) and the one
way to step them: SB3's actor-critic policies, rebuilt from plain arguments so a checkpoint
(`policies.learned.store`) needs no pickled spaces.

* `ObjectNavActor` -- HTP's object-navigation policy (`mjhot train objectnav`), feed-forward or recurrent;
* `FlatActor` -- a flat baseline's recurrent policy over `policies.learned.networks.flat.FlatAgentExtractor`;
* `policy_step`, `recurrent_step` -- one step of either kind on one observation, the recurrent state carried.
"""

from __future__ import annotations

import numpy as np
import torch
from gymnasium import spaces
from torch import nn

from policies.learned.baselines.specs import baseline as spec_of
from policies.learned.baselines.specs import observation_space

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
    """A flat baseline's policy as shipped (`policies.learned.baselines.flat`): sb3-contrib's recurrent
    multi-input actor-critic over `FlatAgentExtractor`, rebuilt from plain arguments so a checkpoint needs no
    pickled spaces (as `ObjectNavActor` is)."""

    def __init__(
        self, baseline: str = "nomap", k: int = 4, resolution: int = 64, cells: int = 64, lstm_hidden: int = 256
    ) -> None:
        super().__init__()
        from sb3_contrib.common.recurrent.policies import RecurrentMultiInputActorCriticPolicy

        from policies.learned.networks.flat import policy_kwargs

        b = spec_of(baseline)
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
