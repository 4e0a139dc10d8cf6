"""PointNavAgent: episodes succeed on the ground-truth map and mapping as it goes; the map converges."""

from __future__ import annotations

import numpy as np
import pytest

from mjhot.house import generate_house
from mjhot.robot import CameraConfig
from mjhot.tasks.pointnav import PointNavConfig, make_pointnav_env, sample_pointnav_episodes
from policies.base import Agent
from policies.pointnav import EgoMap, PointNavAgent


@pytest.fixture(scope="module")
def house():
    return generate_house(1, "medium")


def _run(env, agent, episodes):
    out = []
    for ep in episodes:
        env.task.set_next_episode(ep)
        ts = env.reset()
        while not ts.last():
            ts = env.step(agent(ts))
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
        with pytest.raises(ValueError, match=r"privileged/house.*PointNavConfig\(privileged=True\)"):
            PointNavAgent("ground_truth")(env.reset())
    finally:
        env.close()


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


def test_mapping_converges_to_the_ground_truth_grid(house) -> None:
    """Scripted 360-degree scans (12 TURN_LEFTs) at several poses: >= 95% of the cells the map calls FREE or
    OCCUPIED agree with the house's grid. A cell within one cell of a ground-truth free/occupied boundary
    agrees if either value there matches (see EgoMap.observed_agreement): wall faces fall on cell edges,
    and the two rasterisations may round them to either side."""
    eps = sample_pointnav_episodes(house, 5, seed=7)
    env = make_pointnav_env(house, eps)
    emap = EgoMap(CameraConfig())
    try:
        for i, ep in enumerate(eps):
            env.task.set_next_episode(ep)
            ts = env.reset()
            if i == 0:
                emap.reset(tuple(ts.observation["robot/pose"][:2]))
            emap.integrate(ts.observation["robot/depth"], ts.observation["robot/pose"])
            for _ in range(12):
                ts = env.step(1)
                emap.integrate(ts.observation["robot/depth"], ts.observation["robot/pose"])
    finally:
        env.close()
    # The map's cells line up with the house grid's (both origins on the 5 cm lattice).
    offset = (np.asarray(emap.grid.origin) - np.asarray(house.grid.origin)) / house.grid.resolution
    np.testing.assert_allclose(offset, np.round(offset), atol=1e-6)
    agreement = emap.observed_agreement(house.grid)
    assert agreement["observed_cells"] > 20000  # a good part of the house was seen
    assert agreement["agreement"] >= 0.95, agreement
    assert agreement["occupied_agreement"] >= 0.95, agreement
    assert agreement["off_truth_cells"] == 0
    strict = emap.observed_agreement(house.grid, lenient_boundary=False)
    assert strict["free_agreement"] >= 0.98, strict


def test_bump_marks_cells_ahead() -> None:
    emap = EgoMap(CameraConfig(32, 32), size_m=10.0)
    emap.reset((0.0, 0.0))
    n = emap.mark_bump(np.array([0.0, 0.0, 0.0]))
    assert n > 0
    assert emap.grid.value_at((0.25, 0.0)) == 1  # OCCUPIED just ahead
    assert emap.grid.value_at((-0.25, 0.0)) == -1  # nothing behind
