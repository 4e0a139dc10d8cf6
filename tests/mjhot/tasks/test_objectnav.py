"""ObjectNav: episodes sampled as documented, the scene's props in place, eq. (2)'s reward, success where the
act would succeed (within R, in sight under the default rule), and bad input named."""

import dataclasses
import math

import numpy as np
import pytest

from mjhot.episodes.dataset import load_dataset
from mjhot.house import generate_house
from mjhot.tasks.objectnav import (
    VIEW_HALF_ANGLE,
    ObjectNavConfig,
    ObjectNavEpisode,
    make_objectnav_env,
    object_xy,
    sample_objectnav_episodes,
)
from mjhot.tasks.rules import PICK_RADIUS

from .test_longhot import _across_a_wall


@pytest.fixture(scope="module")
def scenes():
    ds = load_dataset("standard")
    first = ds.episodes[0]
    return [e for e in ds.episodes if (e.house_size, e.house_seed) == (first.house_size, first.house_seed)]


@pytest.fixture(scope="module")
def house(scenes):
    return generate_house(scenes[0].house_seed, scenes[0].house_size)


def test_sampling_is_deterministic_in_range_and_round_trips(house, scenes):
    a = sample_objectnav_episodes(house, scenes, 6, seed=3)
    assert a == sample_objectnav_episodes(house, scenes, 6, seed=3)
    assert a != sample_objectnav_episodes(house, scenes, 6, seed=4)
    for ep in a:
        assert 1.0 <= ep.geodesic_distance <= 5.0
        assert math.dist(ep.start[:2], ep.target_xy) > PICK_RADIUS  # no episode starts solved
        assert house.is_reachable(np.asarray(ep.start[:2]))
        assert ObjectNavEpisode.from_json(ep.to_json()).to_json() == ep.to_json()
    assert {ep.target for ep in sample_objectnav_episodes(house, scenes, 40, seed=0)} == set(range(scenes[0].k + 2))


def test_in_view_starts_see_their_object(house, scenes):
    in_view = sample_objectnav_episodes(house, scenes, 8, seed=2, starts="in_view")
    assert in_view == sample_objectnav_episodes(house, scenes, 8, seed=2, starts="in_view")
    anywhere = sample_objectnav_episodes(house, scenes, 8, seed=2)
    env = make_objectnav_env(in_view + anywhere, config=ObjectNavConfig(max_steps=5), order="sequential")
    try:
        seen = []
        for ep in in_view + anywhere:
            env.task.set_next_episode(ep)
            env.reset()
            seen.append(env.task.start_view(env.physics))  # in the built world: props and robot in it
    finally:
        env.close()
    for ep, (sees, bearing) in zip(in_view, seen[:8], strict=True):
        assert 1.0 <= ep.geodesic_distance <= 5.0 and math.dist(ep.start[:2], ep.target_xy) > PICK_RADIUS
        assert sees and abs(bearing) <= VIEW_HALF_ANGLE + 1e-6, (ep.episode_id, sees, bearing)
    # Uniform headings put most objects out of the picture: the option is what puts them in it.
    assert sum(s and abs(b) <= VIEW_HALF_ANGLE for s, b in seen[8:]) < 8


def test_bad_input_is_named(house, scenes):
    with pytest.raises(ValueError, match="object index 6 is out of range for K = 4"):
        object_xy(scenes[0], 6)
    with pytest.raises(ValueError, match="malformed ObjectNav episode record"):
        ObjectNavEpisode.from_json({"episode_id": "x"})
    ep = sample_objectnav_episodes(house, scenes, 1)[0]
    with pytest.raises(ValueError, match="not in the reachable free space"):
        make_objectnav_env([dataclasses.replace(ep, start=(-50.0, -50.0, 0.0))])
    with pytest.raises(ValueError, match="starts must be one of"):
        sample_objectnav_episodes(house, scenes, 1, starts="behind")
    with pytest.raises(ValueError, match="reach must be one of|unknown reach"):
        ObjectNavConfig(reach="telepathy")


def test_observations_and_progress_reward(house, scenes):
    eps = sample_objectnav_episodes(house, scenes, 2, seed=1)
    env = make_objectnav_env(eps, config=ObjectNavConfig(max_steps=12))
    try:
        ts = env.reset()
        task = env.task
        goal = ts.observation["objectgoal"]
        assert goal.shape == (scenes[0].k + 2,) and goal.sum() == 1 and goal[task.episode.target] == 1
        # The scene's props stand where the scene puts them.
        drawn = task.scene.positions(env.physics)[task.episode.target, :2]
        assert np.allclose(drawn, task.episode.target_xy, atol=1e-6)
        before = task.geodesic_to_goal(task.trajectory[-1])
        steps = 0
        while not ts.last():
            ts = env.step(0 if steps % 4 else 1)
            steps += 1
            now = task.last_info["distance_to_object"]
            terms = task.last_info["reward_terms"]
            assert terms["progress"] == pytest.approx(before - now) and terms["slack"] == -0.01
            assert ts.reward == pytest.approx(sum(terms.values()))
            before = now
        if not task.success:
            assert steps == 12 and ts.discount == 1.0  # the step limit truncates
    finally:
        env.close()


@pytest.mark.parametrize("reach", ["line_of_sight", "distance"])
def test_success_is_where_the_act_would_succeed(house, scenes, reach):
    """An object 1 m away behind a wall is reached under the distance rule only; in sight it is reached."""
    robot_xy, target_xy = _across_a_wall(house)
    scene = scenes[0]
    far = [c for c in (scene.container, scene.goal, *scene.objects) if math.dist(c, robot_xy) > 3.0]
    scene = dataclasses.replace(scene, objects=(target_xy, *scene.objects[1:]), start=(*far[0], 0.0))
    ep = ObjectNavEpisode("wall", scene, 0, (*robot_xy, 0.0), 5.0)
    env = make_objectnav_env([ep], config=ObjectNavConfig(reach=reach))
    try:
        env.reset()
        ts = env.step(1)
        if reach == "distance":
            assert env.task.success and ts.last() and ts.discount == 0.0
            assert env.task.last_info["reward_terms"]["success"] == 3.0
            assert env.task.episode_metrics().success
        else:
            assert not env.task.success and not ts.last()
            env.task.robot.place(env.physics, *target_xy, 0.0)  # at the object: in sight
            ts = env.step(1)
            assert env.task.success and ts.last() and ts.discount == 0.0
    finally:
        env.close()
