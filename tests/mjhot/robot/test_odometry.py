import math

import numpy as np
import pytest

from mjhot.robot import Odometry, OdometryNoise
from mjhot.robot.odometry import compose, relative


def test_relative_and_compose_are_inverse():
    rng = np.random.default_rng(0)
    for _ in range(200):
        p0 = (rng.uniform(-20, 20), rng.uniform(-20, 20), rng.uniform(-math.pi, math.pi))
        p1 = (rng.uniform(-20, 20), rng.uniform(-20, 20), rng.uniform(-math.pi, math.pi))
        back = compose(p0, relative(p0, p1))
        assert np.allclose(back[:2], p1[:2], atol=1e-9)
        assert abs(math.atan2(math.sin(back[2] - p1[2]), math.cos(back[2] - p1[2]))) < 1e-9


def test_noiseless_odometry_tracks_the_true_pose_over_many_steps():
    odo = Odometry()
    rng = np.random.default_rng(1)
    pose = (1.0, 2.0, 0.3)
    odo.reset(pose)
    for _ in range(10_000):
        pose = compose(pose, (rng.uniform(0, 0.25), rng.normal(0, 0.002), rng.choice([-1, 0, 1]) * math.radians(30)))
        odo.update(pose)
    assert np.allclose(odo.pose[:2], pose[:2], atol=1e-6)
    assert abs(math.atan2(math.sin(odo.pose[2] - pose[2]), math.cos(odo.pose[2] - pose[2]))) < 1e-6


def test_noisy_odometry_drifts_with_the_stated_spread():
    rng = np.random.default_rng(2)
    errors = []
    for _ in range(200):
        odo = Odometry(OdometryNoise(translation=0.05))
        odo.reset((0.0, 0.0, 0.0))
        odo.update((1.0, 0.0, 0.0), rng)  # one metre forward
        errors.append(odo.pose[0] - 1.0)
    assert 0.035 < np.std(errors) < 0.065  # 5 cm per metre
    assert abs(np.mean(errors)) < 0.015


def test_noisy_odometry_needs_a_generator_and_sane_parameters():
    odo = Odometry(OdometryNoise(rotation=0.1))
    odo.reset((0.0, 0.0, 0.0))
    with pytest.raises(ValueError, match="random generator"):
        odo.update((0.0, 0.0, 0.5))
    with pytest.raises(ValueError, match="translation"):
        OdometryNoise(translation=-1.0)
