"""PointNavAgent: episodes succeed on the ground-truth map and mapping as it goes."""

from __future__ import annotations

import numpy as np
import pytest

from mjhot.agents import Agent, bind
from mjhot.house import generate_house
from mjhot.robot import CameraConfig
from mjhot.tasks.pointnav import PointNavConfig, make_pointnav_env, sample_pointnav_episodes
from policies.pointnav import PointNavAgent


@pytest.fixture(scope="module")
def house():
    return generate_house(1, "medium")


def _run(env, agent, episodes):
    out = []
    policy = bind(agent, env)
    for ep in episodes:
        env.task.set_next_episode(ep)
        ts = env.reset()
        while not ts.last():
            ts = env.step(policy(ts))
        out.append(env.task.episode_metrics())
    return out


def test_ground_truth_mode_succeeds(house) -> None:
    eps = sample_pointnav_episodes(house, 4, seed=5)
    env = make_pointnav_env(house, eps, camera=CameraConfig(32, 32), config=PointNavConfig(privileged=True))
    agent = PointNavAgent("ground_truth")
    assert isinstance(agent, Agent) and agent.requires_privileged
    try:
        results = _run(env, agent, eps)
    finally:
        env.close()
    assert all(m.success for m in results), results
    assert np.mean([m.spl for m in results]) > 0.8


def test_ground_truth_mode_needs_the_privileged_house(house) -> None:
    eps = sample_pointnav_episodes(house, 1, seed=5)
    env = make_pointnav_env(house, eps, camera=CameraConfig(32, 32))
    try:
        with pytest.raises(ValueError, match=r"privileged house specification.*PointNavConfig\(privileged=True\)"):
            bind(PointNavAgent("ground_truth"), env)(env.reset())
        with pytest.raises(RuntimeError, match=r"not been told what the environment fixes.*bind"):
            PointNavAgent("mapping")(env.reset())
    finally:
        env.close()


@pytest.mark.slow  # HTP maps without privileged observations in tests/policies/htp/test_agent.py
def test_mapping_mode_succeeds_without_privileged_observations(house) -> None:
    eps = sample_pointnav_episodes(house, 4, seed=6)
    env = make_pointnav_env(house, eps)  # privileged observations off: the agent cannot see the house
    agent = PointNavAgent("mapping")
    assert not agent.requires_privileged
    try:
        results = _run(env, agent, eps)
    finally:
        env.close()
    assert all(m.success for m in results), results
    assert agent.map is not None and agent.map.explored_box is not None


def test_bad_arguments() -> None:
    with pytest.raises(ValueError, match="mode"):
        PointNavAgent("psychic")
    with pytest.raises(ValueError, match="planner"):
        PointNavAgent(planner="dijkstra")
    with pytest.raises(ValueError, match="margins"):
        PointNavAgent(margins=())
