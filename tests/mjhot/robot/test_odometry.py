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


def test_systematic_errors_are_drawn_once_per_episode_and_accumulate():
    """Per-episode scale, rotation-scale and yaw-per-metre errors: drawn at begin_episode, the same for every
    move of the episode, so a 10 m straight run reads 10 (1 + scale) m and turns by drift_bias * 10 rad."""
    noise = OdometryNoise(scale=0.02, turn_scale=0.05, drift_bias=0.01)
    assert noise.systematic and not noise.noiseless
    rng = np.random.default_rng(3)
    biases = []
    for _ in range(300):
        odo = Odometry(noise)
        odo.begin_episode(rng)
        scale, turn_scale, drift_bias = odo.bias
        biases.append(odo.bias)
        odo.reset((0.0, 0.0, 0.0))
        for i in range(1, 41):  # forty 0.25 m moves straight ahead
            odo.update((0.25 * i, 0.0, 0.0), rng)
        assert abs(odo.pose[2] - drift_bias * 10.0) < 1e-9
        # Each move reads 0.25 (1 + scale) m along the heading the earlier moves' yaw errors left.
        headings = drift_bias * 0.25 * np.arange(40)
        expected = 0.25 * (1 + scale) * np.array([np.cos(headings).sum(), np.sin(headings).sum()])
        assert np.allclose(odo.pose[:2], expected, atol=1e-9)
        odo.reset((0.0, 0.0, 0.0))
        odo.update((0.0, 0.0, 0.5), rng)  # a pure turn: only the rotation scale applies
        assert odo.pose[2] == pytest.approx(0.5 * (1 + turn_scale), abs=1e-12)
    stds = np.std(np.array(biases), axis=0)
    assert stds == pytest.approx((0.02, 0.05, 0.01), rel=0.15)


def test_systematic_part_draws_nothing_when_absent():
    """Old per-move noise keeps its sequence: begin_episode draws only where there are systematic errors."""
    rng = np.random.default_rng(4)
    state = rng.bit_generator.state
    odo = Odometry(OdometryNoise(translation=0.05, rotation=0.1, drift=0.01))
    odo.begin_episode(rng)
    assert rng.bit_generator.state == state and odo.bias == (0.0, 0.0, 0.0)
    with pytest.raises(ValueError, match=r"OdometryNoise\.drift_bias"):
        OdometryNoise(drift_bias=float("nan"))
