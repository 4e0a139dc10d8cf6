"""The LongHOT task bound to physics: observations, termination, rewards, props, no recompile on reset."""

import math

import numpy as np
import pytest

from mjhot.env import make_longhot_env
from mjhot.episodes.dataset import load_dataset
from mjhot.tasks.longhot import DROP, PICKUP, LongHOTConfig
from mjhot.tasks.rules import Where


@pytest.fixture(scope="module")
def episodes():
    ds = load_dataset("standard")
    first = ds.episodes[0]
    return [e for e in ds.episodes if (e.house_size, e.house_seed) == (first.house_size, first.house_seed)]


def _env(episodes, **config):
    return make_longhot_env(episodes=episodes, config=LongHOTConfig(**config))


def test_observations_and_specs(episodes):
    env = _env(episodes)
    ts = env.reset()
    obs = ts.observation
    k = episodes[0].k
    assert obs["hand_state"].shape == (k + 1,) and not obs["hand_state"].any()
    assert obs["goal_state"].shape == (k,) and obs["prev_action"] == -1
    assert obs["robot/rgb"].shape == (256, 256, 3) and obs["robot/depth"].shape == (256, 256)
    assert not any(key.startswith("privileged/") for key in obs)  # off by default
    assert env.action_spec().num_values == 5
    env.close()


def test_privileged_maps_agree_with_the_ground_truth(episodes):
    env = _env(episodes, privileged=True)
    ts = env.reset()
    task = env.task
    occ = ts.observation["privileged/occupancy_map"]
    objs = ts.observation["privileged/objects"]
    assert occ.shape == (64, 64) and objs.shape == (episodes[0].k + 2, 3)
    assert occ[31:33, 31:33].sum() == 0  # the robot stands on free floor
    pose = task.robot.true_pose(env.physics)
    assert np.allclose(ts.observation["privileged/pose"], pose)
    expected = task.house.grid.crop_egocentric(pose, 10.0, 64, outside=1) == 1
    assert (occ.astype(bool) == expected).all()
    env.close()


def test_reset_in_the_same_house_does_not_recompile(episodes):
    env = _env(episodes)
    env.reset()
    model = env.physics.model.ptr
    for _ in range(3):
        env.reset()
        assert env.physics.model.ptr is model
    env.close()


def test_time_limit_truncates(episodes):
    env = _env(episodes, max_steps=5)
    ts = env.reset()
    steps = 0
    while not ts.last():
        ts = env.step(1)
        steps += 1
    assert steps == 5 and ts.discount == 1.0  # truncation, not termination
    env.close()


def test_wrong_pickup_terminates_only_when_enabled(episodes):
    env = _env(episodes)
    env.reset()
    ts = env.step(PICKUP)  # the start lies more than R from every object and the container
    assert not ts.last() and env.task.last_info["wrong_pickup"]
    env.close()
    env = _env(episodes, wrong_pickup_terminates=True)
    env.reset()
    ts = env.step(PICKUP)
    assert ts.last() and ts.discount == 0.0
    env.close()


def test_pickup_and_delivery_through_the_environment(episodes):
    env = _env(episodes, privileged=True)
    env.reset()
    task, physics = env.task, env.physics
    ep = task.episode
    # Stand next to object 0 (its spot is reachable), pick it, then stand at the goal and drop.
    ox, oy = ep.objects[0]
    task.robot.place(physics, ox, oy, 0.0)
    ts = env.step(PICKUP)
    assert ts.observation["hand_state"][0] == 1.0 and task.last_info["picked"] == 0
    assert task.last_info["reward_terms"]["pick"] == 1.0
    hidden_z = physics.bind(task.scene.targets[0]._frame).mocap_pos[2]
    assert hidden_z < -1.0  # the carried object left the floor
    task.robot.place(physics, *ep.goal, 0.0)
    ts = env.step(DROP)
    assert ts.observation["goal_state"][0] == 1.0 and task.state.items[0].where is Where.DELIVERED
    assert task.last_info["reward_terms"]["goal"] == 3.0
    m = task.episode_metrics()
    assert m.progress == 0.25 and m.picked == 0.25
    env.close()


def test_shaping_rewards_follow_geodesic_progress(episodes):
    env = _env(episodes)
    env.reset()
    terms = []
    for action in (0, 0, 1, 0, 0, 2, 0):
        env.step(action)
        terms.append(env.task.last_info["reward_terms"])
    assert all("slack" in t for t in terms)
    assert any("d2o" in t for t in terms) and any("d2g" in t for t in terms)
    for t in terms[1:]:
        assert abs(t.get("d2o", 0.0)) <= 0.26 + 1e-6  # a 0.25 m move changes a geodesic by at most that
    env.close()


def test_bad_actions_and_episodes_are_rejected(episodes):
    env = _env(episodes)
    env.reset()
    with pytest.raises(ValueError, match="action must be an integer 0..4"):
        env.step(7)
    with pytest.raises(ValueError, match="no episode 'nope'"):
        env.task.set_next_episode("nope")
    env.close()
    other = load_dataset("large_default").episodes[0]
    with pytest.raises(ValueError, match="is for house"):
        from mjhot.house import generate_house
        from mjhot.tasks.longhot import LongHOT

        LongHOT(generate_house(episodes[0].house_seed, episodes[0].house_size), [episodes[0], other])


def test_dropped_objects_land_on_reachable_floor_next_to_the_robot(episodes):
    env = _env(episodes)
    env.reset()
    task, physics = env.task, env.physics
    ep = task.episode
    ox, oy = ep.objects[1]
    task.robot.place(physics, ox, oy, 0.0)
    env.step(PICKUP)
    x, y, _ = task.robot.true_pose(physics)
    env.step(DROP)
    dropped = task.state.targets[1]
    assert dropped.where is Where.FLOOR
    assert 0.3 <= math.hypot(dropped.xy[0] - x, dropped.xy[1] - y) <= 1.05
    assert task.house.is_reachable(np.asarray(dropped.xy))
    env.close()


def _across_a_wall(house, rng_seed: int = 0, gap: float = 1.0):
    """Two reachable points ``gap`` apart with a wall between them: the straight segment crosses occupied
    cells and the way round is long (not a piece of furniture to look past)."""
    from mjhot.geodesic import GeodesicCache

    rng = np.random.default_rng(rng_seed)
    rows, cols = np.nonzero(house.reachable)
    geodesics = GeodesicCache(house.grid, house.reachable)
    for i in rng.permutation(len(rows))[:4000]:
        p = house.grid.cell_to_world((rows[i], cols[i]))
        for a in np.linspace(0, 2 * np.pi, 8, endpoint=False):
            q = p + gap * np.array([np.cos(a), np.sin(a)])
            if not bool(house.is_reachable(q)):
                continue
            ts = np.linspace(0, 1, 41)[:, None]
            crossed = house.grid.value_at(p + ts * (q - p)) == 1
            if crossed.sum() >= 2 and geodesics.field(tuple(q)).at_nearest(tuple(p)) > 3.0:
                return tuple(p), tuple(q)
    raise AssertionError("no pair of points across a wall found")


@pytest.mark.parametrize("reach", ["line_of_sight", "distance"])
def test_no_pickup_or_delivery_through_a_wall(episodes, reach):
    """An object 1 m away behind a wall: the line-of-sight rule refuses it (a wrong pickup naming the object
    out of sight), the paper's distance rule takes it; the same for a drop at a goal behind a wall."""
    import dataclasses

    env = _env(episodes, reach=reach)
    env.reset()
    task, physics = env.task, env.physics
    robot_xy, object_xy = _across_a_wall(task.house)
    old = task.episode
    far = [
        c
        for c in (old.container, old.goal, old.start[:2], *old.objects)
        if min(math.dist(c, robot_xy), math.dist(c, object_xy)) > 2.0
    ]
    # Everything else more than R away from both points, so object 0 is the only candidate.
    spot = tuple(far[0])
    ep = dataclasses.replace(old, objects=(object_xy, *[spot] * (old.k - 1)), container=spot)
    task.set_next_episode(ep)
    env.reset()
    task.robot.place(physics, *robot_xy, 0.0)
    env.step(PICKUP)
    info = task.last_info
    if reach == "line_of_sight":
        assert info["picked"] is None and info["wrong_pickup"] and 0 in info["out_of_sight"]
        assert "in sight" in info["outcome"]
        # Standing at it, the same object is taken.
        task.robot.place(physics, *object_xy, 0.0)
        env.step(PICKUP)
        assert task.last_info["picked"] == 0
    else:
        assert info["picked"] == 0 and not info["wrong_pickup"]
    # Holding it, drop at a goal 1 m away behind a wall.
    goal_ep = dataclasses.replace(task.episode, goal=robot_xy)
    task.state.goal = goal_ep.goal
    task.robot.place(physics, *object_xy, 0.0)
    env.step(DROP)
    info = task.last_info
    if reach == "line_of_sight":
        assert info["delivered"] == [] and info["out_of_sight"] == [-1] and "out of its sight" in info["outcome"]
    else:
        assert info["delivered"] == [0]
    env.close()


def test_an_unknown_reach_rule_is_named():
    with pytest.raises(ValueError, match="unknown reach rule 'xray'.*'line_of_sight', 'distance'"):
        LongHOTConfig(reach="xray")
