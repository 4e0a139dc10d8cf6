"""The oracle solves episodes through the discrete actions: a check of the world and of the planners."""

import dataclasses

import numpy as np
import pytest

from mjhot.agents import bind
from mjhot.env import make_environment, make_longhot_env
from mjhot.episodes.dataset import load_dataset
from mjhot.episodes.levels import LEVELS
from mjhot.episodes.sampling import sample_episode
from mjhot.house import generate_house
from mjhot.tasks.longhot import LongHOT, LongHOTConfig
from policies.oracle import OracleAgent


def test_oracle_solves_standard_episodes():
    ds = load_dataset("standard")
    episodes = ds.episodes[:1]
    env = make_longhot_env(episodes=episodes, config=LongHOTConfig(privileged=True, reward_shaping=False))
    policy = bind(OracleAgent(), env)
    for ep in episodes:
        env.set_next_episode(ep) if hasattr(env, "set_next_episode") else env.task.set_next_episode(ep)
        ts = env.reset()
        while not ts.last():
            ts = env.step(policy(ts))
        m = env.task.episode_metrics()
        assert m.success, m
        assert m.spl > 0.8, m
    env.close()


def test_oracle_solves_an_episode_in_a_house_built_with_overrides():
    """The oracle plans on the house the environment holds (its full HouseSpec arrives through EnvInfo), not
    on the house its seed and size class would give by default."""
    house = generate_house(11, "small", rooms=5, footprint=(12.0, 10.0))
    default = generate_house(11, "small")
    assert house.grid.shape != default.grid.shape
    episode = sample_episode(house, LEVELS["default"], 2, np.random.default_rng(0), "override-0")
    env = make_environment(LongHOT(house, [episode], config=LongHOTConfig(privileged=True, reward_shaping=False)))
    agent = OracleAgent()
    policy = bind(agent, env)
    try:
        ts = env.reset()
        while not ts.last():
            ts = env.step(policy(ts))
        assert env.task.episode_metrics().success
        assert agent.info is not None and agent.info.house == house.spec
        # Configured for another house than the one it stands in: a named error, not a plan on the wrong map.
        agent.configure(dataclasses.replace(agent.info, house=default.spec))
        with pytest.raises(ValueError, match="configured for house small/11 but stands in another"):
            agent(env.reset())
    finally:
        env.close()
