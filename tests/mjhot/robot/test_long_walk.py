"""Random moves in a large house (1,000 by default, 10,000 in the slow run): real contacts keep the robot out
of every obstacle cell."""

import math

import numpy as np
import pytest

from mjhot.env import make_environment
from mjhot.house import generate_house
from mjhot.robot import RADIUS
from mjhot.tasks.roam import Roam

PENETRATION_TOLERANCE = 0.005  # contact softness: MuJoCo lets solids interpenetrate by ~1 mm


@pytest.mark.parametrize("moves", [1_000, pytest.param(10_000, marks=pytest.mark.slow)])
def test_random_moves_never_enter_an_obstacle(moves):
    house = generate_house(7, "large")
    task = Roam(house, max_steps=10**6)
    for name in ("rgb", "depth"):  # no rendering: this test is about physics
        getattr(task.robot.observables, name).enabled = False
    env = make_environment(task, seed=7)
    env.reset()
    grid = house.grid
    occ_xy = grid.cell_to_world(np.argwhere(grid.occupied))
    from scipy.spatial import cKDTree

    tree = cKDTree(occ_xy)
    rng = np.random.default_rng(7)
    worst = math.inf
    collisions = 0
    for step in range(moves):
        ts = env.step(int(rng.integers(3)))
        x, y, yaw = task.robot.true_pose(env.physics)
        assert np.isfinite(env.physics.data.qpos).all() and np.isfinite(env.physics.data.qvel).all(), step
        dist, _ = tree.query((x, y))
        worst = min(worst, dist)
        assert dist > RADIUS - PENETRATION_TOLERANCE, (step, (x, y), dist)
        odo = ts.observation["robot/pose"]
        assert abs(odo[0] - x) < 1e-6 and abs(odo[1] - y) < 1e-6
        assert abs(math.atan2(math.sin(odo[2] - yaw), math.cos(odo[2] - yaw))) < 1e-6
        collisions += int(task.robot.last_move.collided)
        z = env.physics.data.qpos[2]
        assert -0.01 < z < 0.02, (step, z)  # on the floor: no climbing, no flipping
    assert collisions > moves // 100  # the walk did press against walls and furniture
    env.close()
