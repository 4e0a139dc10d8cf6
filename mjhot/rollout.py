"""The episode loop: one home for how an agent plays a dataset episode, used by ``mjhot evaluate`` (every
backend), its videos and the behaviour fingerprints of `mjhot.fingerprint`.

`play` runs the agent contract of `mjhot.agents` on one episode: seed the agent and the environment from the
episode id, configure the agent with the environment's `EnvInfo`, reset, then one call per step until the
episode ends (or ``step_limit`` steps, for a probe). An `Observer` sees every decision and every outcome.
`EpisodeWorker` holds what a worker keeps between episodes: the dataset, one environment per house (kept
while consecutive episodes share the house) and the agent.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field

import dm_env

from mjhot.agents import Agent, episode_seed, make_agent
from mjhot.env import make_longhot_env
from mjhot.episodes.dataset import EpisodeDataset, load_dataset
from mjhot.robot import CameraConfig
from mjhot.robot.noise import sensor_noise
from mjhot.tasks.longhot import LongHOTConfig, RewardWeights


class Observer:
    """Hooks on `play`'s loop; each does nothing unless overridden."""

    def start(self, time_step: dm_env.TimeStep) -> None:
        """After the reset (the agent configured and reset), before its first call."""

    def before_step(self, time_step: dm_env.TimeStep, action: int) -> None:
        """After the agent chose ``action`` on ``time_step``, before the environment steps."""

    def after_step(self, env, action: int, time_step: dm_env.TimeStep) -> None:
        """After the environment stepped with ``action`` (its task's ``last_info`` is this step's outcome)."""

    def end(self, time_step: dm_env.TimeStep) -> None:
        """After the last step (the episode ended or reached the step limit)."""


def play(env, agent: Agent, episode, step_limit: int | None = None, observer: Observer | None = None) -> int:
    """Play ``episode`` in ``env`` (an environment over its house) with ``agent``; returns the steps taken.

    :param env: an mjhot Long-HOT (or ObjectNav) environment whose task has ``set_next_episode``.
    :param agent: the whole `mjhot.agents.Agent` contract (`mjhot.agents.as_agent` makes one).
    :param episode: the dataset episode to play.
    :param step_limit: stop after this many steps even if the episode goes on (None: to its end).
    :param observer: sees each decision and outcome (videos, fingerprints).
    """
    agent.seed(episode_seed(episode.episode_id))
    env.task.set_next_episode(episode)
    # The environment's randomness (the sensor noise generators) is a function of the episode too, so an
    # episode repeats itself whatever ran before it in this worker.
    env.random_state.seed(episode_seed(episode.episode_id))
    agent.configure(env.task.env_info())
    ts = env.reset()
    agent.reset()
    if observer is not None:
        observer.start(ts)
    steps = 0
    while not ts.last() and (step_limit is None or steps < step_limit):
        action = agent(ts)
        if observer is not None:
            observer.before_step(ts, action)
        ts = env.step(action)
        steps += 1
        if observer is not None:
            observer.after_step(env, action, ts)
    if observer is not None:
        observer.end(ts)
    return steps


@dataclass(frozen=True)
class Setting:
    """Everything that decides how an agent behaves in an evaluation, apart from the episode: the agent
    (a registered name or ``module:Class``) with its keyword arguments, the task's `LongHOTConfig` fields,
    the camera's `CameraConfig` fields and the robot's noise preset (`SensorNoise.as_dict`)."""

    agent: str
    agent_kwargs: dict = field(default_factory=dict)
    config: dict = field(default_factory=dict)
    camera: dict = field(default_factory=dict)
    sensors: dict = field(default_factory=lambda: sensor_noise("paper").as_dict())

    def key(self) -> str:
        """A canonical text of the setting: equal settings, equal keys."""
        return json.dumps(
            [self.agent, self.agent_kwargs, self.config, self.camera, self.sensors], sort_keys=True, default=str
        )

    def _without_reward(self) -> dict:
        return {k: v for k, v in self.config.items() if k not in ("reward", "reward_shaping")}

    def behaviour_key(self) -> str:
        """`key` without the task's reward weights and shaping: no agent reads the reward while it is
        evaluated, so settings equal but for those act alike (one behaviour fingerprint serves them all)."""
        return json.dumps(
            [self.agent, self.agent_kwargs, self._without_reward(), self.camera, self.sensors],
            sort_keys=True,
            default=str,
        )

    def env_key(self) -> str:
        """The part of the setting that decides what an agent meets in the environment: the task config but
        its reward weights and shaping (they change the reward alone, which no agent reads while it is
        evaluated), the camera and the sensors. Settings with equal env keys can share one environment."""
        return json.dumps([self._without_reward(), self.camera, self.sensors], sort_keys=True, default=str)


def make_env(setting: Setting, episodes: list):
    """The Long-HOT environment of ``setting`` over ``episodes`` (all of one house)."""
    cfg = dict(setting.config)
    cfg["reward"] = RewardWeights(**cfg.get("reward", {}))
    camera = CameraConfig(**setting.camera) if setting.camera else None
    return make_longhot_env(
        episodes=episodes, config=LongHOTConfig(**cfg), camera=camera, sensors=sensor_noise(setting.sensors)
    )


class EpisodeWorker:
    """A dataset's episodes played by one agent: one environment per house, kept while consecutive
    episodes share the house, and the agent, built on first use.

    :param dataset: an `EpisodeDataset`, or a shipped name or file `mjhot.episodes.dataset.load_dataset` takes.
    :param setting: the agent and the environment's settings.
    """

    def __init__(self, dataset: EpisodeDataset | str, setting: Setting) -> None:
        self.dataset = dataset if isinstance(dataset, EpisodeDataset) else load_dataset(dataset)
        self.setting = setting
        self._env = None
        self._house = None
        self._agent: Agent | None = None

    @property
    def agent(self) -> Agent:
        if self._agent is None:
            self._agent = make_agent(self.setting.agent, self.setting.agent_kwargs)
        return self._agent

    @property
    def env(self):
        """The environment open now (None before the first episode)."""
        return self._env

    def env_for(self, episode):
        """The environment over ``episode``'s house (the one already open when the house is the same)."""
        key = (episode.house_size, episode.house_seed)
        if self._house != key:
            self.close()
            same_house = [e for e in self.dataset.episodes if (e.house_size, e.house_seed) == key]
            self._env = make_env(self.setting, same_house)
            self._house = key
        return self._env

    def play(self, index: int, step_limit: int | None = None, observer: Observer | None = None):
        """Play dataset episode ``index``; returns ``(episode, env, steps)``."""
        episode = self.dataset.episodes[index]
        env = self.env_for(episode)
        steps = play(env, self.agent, episode, step_limit=step_limit, observer=observer)
        return episode, env, steps

    def close(self) -> None:
        if self._env is not None:
            self._env.close()
        self._env, self._house = None, None
