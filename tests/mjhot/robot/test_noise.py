"""Noise models (`mjhot.robot.noise`): the paper preset is exactly the noiseless code path, the noisy one's
moves vary around the nominal sizes by the amounts it names, depth noise drops pixels (more far away and on
edges) and its relative error grows with distance, a seed repeats everything, and bad names and parameters
are errors that name them."""

import math

import numpy as np
import pytest

from mjhot.env import make_environment, make_roam_env
from mjhot.house import generate_house
from mjhot.robot import CameraConfig, DiffDriveRobot, Move
from mjhot.robot.noise import (
    SENSOR_PRESETS,
    ActuationNoise,
    DepthNoise,
    OdometryNoise,
    SensorNoise,
    depth_edges,
    sensor_noise,
)
from mjhot.tasks.roam import Roam

# Recorded with the code before the noise models existed (commit 21cd93f): house small/3, Roam seed 3, these
# actions. The paper preset must reproduce the true pose and the odometry pose after every step.
ACTIONS = [0, 0, 1, 0, 2, 2, 0, 0, 1, 0, 0, 2, 0, 1, 1, 0]
RECORDED_START = (5.164458545484704, 2.417570416752503, -0.6841671823986584)
RECORDED_POSES = [
    (5.360124349986274, 2.2579898932190288, -0.6841671806948249),
    (5.55570682379012, 2.09847733312152, -0.6841671788563994),
    (5.555811988395399, 2.098605459394955, -0.16478344307710424),
    (5.804928626684949, 2.0574791192319912, -0.16491722669157216),
    (5.804888309605434, 2.0572360332059545, -0.6842236566512505),
    (5.804888270967094, 2.0572359859421696, -1.2028884432823417),
    (5.8953486969841125, 1.821504615445984, -1.2027156353388695),
    (5.9861641937252505, 1.5860289582930789, -1.202716784550347),
    (5.986318566693066, 1.5860887834026032, -0.68391546999479),
    (6.182236142056698, 1.426818991628709, -0.6840677389289356),
    (6.377833578782936, 1.2673239702815533, -0.6840668087901887),
    (6.37772453113244, 1.2671906280945895, -1.202691904519896),
    (6.468228793593479, 1.0314760504730405, -1.2025178858869978),
    (6.468460925025575, 1.031564852837837, -0.6838366804427691),
    (6.468461125575233, 1.031565099458823, -0.16447596431417955),
    (6.717590744413754, 0.9905169403730264, -0.16461047976774745),
]


def test_paper_preset_is_the_noiseless_code_path():
    paper = sensor_noise("paper")
    assert paper is SENSOR_PRESETS["paper"] and sensor_noise(None) is paper
    assert paper.noiseless and paper.depth.noiseless and paper.odometry.noiseless and paper.actuation.noiseless
    assert not SENSOR_PRESETS["noisy"].depth.noiseless
    assert not SENSOR_PRESETS["noisy"].odometry.noiseless and not SENSOR_PRESETS["noisy"].actuation.noiseless
    env = make_roam_env(seed=3, size="small", max_steps=1000)
    try:
        env.reset()
        robot, physics = env.task.robot, env.physics
        assert robot.sensors is paper and env.task.env_info().sensors == "paper"
        assert robot.true_pose(physics) == RECORDED_START  # exactly: the same floating-point path
        for action, expected in zip(ACTIONS, RECORDED_POSES, strict=True):
            ts = env.step(action)
            assert robot.true_pose(physics) == expected
            assert tuple(float(v) for v in ts.observation["robot/pose"]) == expected
            # The depth observation is the camera's own frame, untouched.
            assert np.array_equal(ts.observation["robot/depth"], robot.camera.render(physics).depth)
            assert (ts.observation["robot/depth"] > 0).all()
    finally:
        env.close()


def _open_spot(house, rng, clearance=1.2):
    clear = house.grid.clearance()
    cells = np.argwhere(house.reachable & (clear > clearance))
    return house.grid.cell_to_world(cells[rng.integers(len(cells))])


def _moves(sensors, n=40):
    """``n`` FORWARDs and ``n`` TURNs (alternating left and right) from open spots of house medium/2: the
    realised distance (m), the FORWARD's heading change and the TURN's size (degrees)."""
    env = make_environment(Roam(generate_house(2, "medium"), DiffDriveRobot(sensors=sensors), max_steps=10**6), 0)
    try:
        env.reset()
        robot, physics, house = env.task.robot, env.physics, env.task.house
        rng = np.random.default_rng(0)
        dist, fyaw, turn = [], [], []
        for i in range(n):
            for move in (Move.FORWARD, Move.TURN_LEFT if i % 2 else Move.TURN_RIGHT):
                x, y = _open_spot(house, rng)
                robot.place(physics, x, y, float(rng.uniform(-math.pi, math.pi)))
                p0 = robot.true_pose(physics)
                result = robot.execute(physics, move)
                p1 = robot.true_pose(physics)
                assert not result.blocked and not result.collided
                dyaw = math.degrees(math.atan2(math.sin(p1[2] - p0[2]), math.cos(p1[2] - p0[2])))
                if move == Move.FORWARD:
                    dist.append(math.hypot(p1[0] - p0[0], p1[1] - p0[1]))
                    fyaw.append(dyaw)
                else:
                    turn.append(dyaw if move == Move.TURN_LEFT else -dyaw)
        return np.array(dist), np.array(fyaw), np.array(turn)
    finally:
        env.close()


def test_noisy_moves_vary_around_the_nominal_sizes():
    a = SENSOR_PRESETS["noisy"].actuation
    dist, fyaw, turn = _moves("noisy")
    # 40 draws: the mean within ~3 standard errors, the std within a factor of about 1.5.
    assert abs(dist.mean() - (0.25 + a.forward_bias)) < 3 * a.forward_std / math.sqrt(40)
    assert 0.65 * a.forward_std < dist.std() < 1.5 * a.forward_std
    assert abs(fyaw.mean() - a.forward_yaw_bias) < 3 * a.forward_yaw_std / math.sqrt(40)
    assert 0.65 * a.forward_yaw_std < fyaw.std() < 1.5 * a.forward_yaw_std
    assert abs(turn.mean() - (30.0 + a.turn_bias)) < 3 * a.turn_std / math.sqrt(40)
    assert 0.65 * a.turn_std < turn.std() < 1.5 * a.turn_std
    assert dist.min() > 0.05 * 0.25 and turn.min() > 0.05 * 30
    # The paper's moves are what the controller settles to: no spread to speak of.
    dist0, fyaw0, turn0 = _moves("paper", n=8)
    assert dist0.std() < 0.003 and np.abs(fyaw0).max() < 0.5 and turn0.std() < 0.3


def test_depth_dropout_fraction_and_untouched_returns():
    rng = np.random.default_rng(0)
    depth = np.full((256, 256), 2.0, np.float32)
    out = DepthNoise(dropout=0.1).apply(depth, rng)
    assert out.dtype == np.float32 and out is not depth
    assert abs((out == 0).mean() - 0.1) < 0.01
    assert (out[out > 0] == 2.0).all()  # dropout alone leaves the other returns exact
    far = DepthNoise(dropout=0.01, dropout_per_m=0.02)
    at = {d: (far.apply(np.full((256, 256), d, np.float32), rng) == 0).mean() for d in (1.0, 8.0)}
    assert abs(at[1.0] - 0.03) < 0.006 and abs(at[8.0] - 0.17) < 0.015
    assert DepthNoise().apply(depth, rng) is depth  # noiseless: the very frame


def test_depth_relative_error_grows_with_distance():
    rng = np.random.default_rng(1)
    noise = SENSOR_PRESETS["noisy"].depth
    stds = []
    for d in (1.0, 3.0, 6.0, 9.0):
        noisy = DepthNoise(relative_std=noise.relative_std, relative_std_per_m=noise.relative_std_per_m).apply(
            np.full((128, 128), d, np.float32), rng
        )
        rel = noisy.astype(np.float64) / d - 1.0
        expected = noise.relative_std + noise.relative_std_per_m * d
        assert abs(rel.mean()) < 0.1 * expected
        assert abs(rel.std() - expected) < 0.1 * expected, (d, rel.std(), expected)
        assert np.abs(rel).max() <= 3 * expected + 1e-6  # truncated at 3 std
        stds.append(rel.std())
    assert stds == sorted(stds) and stds[-1] > 5 * stds[0]


def test_depth_edges_drop_and_range_limit():
    depth = np.full((64, 64), 1.0, np.float32)
    depth[:, 32:] = 3.0  # a step: columns 31 and 32 are the edge
    edges = depth_edges(depth, 0.1)
    assert edges[:, 31:33].all() and edges.sum() == 2 * 64
    out = DepthNoise(edge_dropout=1.0).apply(depth, np.random.default_rng(2))
    assert (out[:, 31:33] == 0).all() and (np.delete(out, [31, 32], axis=1) > 0).all()
    big = np.full((256, 256), 1.0, np.float32)
    big[:, 128:] = 3.0
    half = DepthNoise(edge_dropout=0.5).apply(big, np.random.default_rng(3))
    assert abs((half[:, 127:129] == 0).mean() - 0.5) < 0.1 and (np.delete(half, [127, 128], axis=1) > 0).all()
    # Beyond max_range: missing. The far plane without a range limit: left as it is (it saw nothing).
    ramp = np.tile(np.linspace(0.5, 15.0, 64, dtype=np.float32), (8, 1))
    ranged = DepthNoise(max_range=10.0).apply(ramp, np.random.default_rng(4))
    assert (ranged[ramp >= 10.0] == 0).all() and np.array_equal(ranged[ramp < 10.0], ramp[ramp < 10.0])
    at_far = DepthNoise(relative_std=0.01).apply(np.full((4, 4), 30.0, np.float32), np.random.default_rng(5), far=30.0)
    assert (at_far == 30.0).all()


def _noisy_walk(seed, sensors="noisy", steps=5):
    env = make_roam_env(seed=3, size="small", camera=CameraConfig(64, 64), sensors=sensors, max_steps=1000)
    env.random_state.seed(seed)
    try:
        obs = [env.reset().observation]
        for a in [0, 1, 0, 2, 0][:steps]:
            obs.append(env.step(a).observation)
        return obs, env.task.robot.true_pose(env.physics), env.task.env_info()
    finally:
        env.close()


@pytest.mark.slow  # replayed episodes in test_evaluate check noisy determinism in the default run
def test_a_seed_repeats_the_noise_and_another_seed_changes_it():
    first, pose1, info = _noisy_walk(7)
    again, pose2, _ = _noisy_walk(7)
    other, pose3, _ = _noisy_walk(8)
    assert info.sensors == "noisy"
    assert pose1 == pose2
    for a, b in zip(first, again, strict=True):
        assert np.array_equal(a["robot/depth"], b["robot/depth"]) and np.array_equal(a["robot/pose"], b["robot/pose"])
    assert any((o["robot/depth"] == 0).any() for o in first)  # dropout happened
    assert not np.array_equal(first[-1]["robot/depth"], other[-1]["robot/depth"]) and pose1 != pose3
    # Odometry drifts from the true pose under the noisy preset.
    assert not np.allclose(first[-1]["robot/pose"], pose1, atol=1e-6)


def test_bad_presets_and_parameters_are_named_errors():
    with pytest.raises(ValueError, match=r"unknown sensor preset 'bogus': known presets are noisy, paper"):
        sensor_noise("bogus")
    with pytest.raises(ValueError, match="unknown sensor preset"):
        make_roam_env(seed=0, size="small", sensors="bogus")
    with pytest.raises(ValueError, match=r"DepthNoise\.dropout is a probability"):
        DepthNoise(dropout=1.5)
    with pytest.raises(ValueError, match=r"DepthNoise\.relative_std must be >= 0"):
        DepthNoise(relative_std=-0.1)
    with pytest.raises(ValueError, match=r"DepthNoise\.relative_std_per_m must be a finite number"):
        DepthNoise(relative_std_per_m=float("nan"))
    with pytest.raises(ValueError, match=r"DepthNoise\.max_range must be > 0"):
        DepthNoise(max_range=0.0)
    with pytest.raises(ValueError, match=r"DepthNoise\.edge_threshold must be > 0"):
        DepthNoise(edge_threshold=0.0)
    with pytest.raises(ValueError, match=r"ActuationNoise\.turn_std must be >= 0"):
        ActuationNoise(turn_std=-1.0)
    with pytest.raises(ValueError, match=r"ActuationNoise\.forward_std must be a finite number"):
        ActuationNoise(forward_std=float("inf"))
    assert ActuationNoise(turn_bias=-1.0).turn_bias == -1.0  # biases may undershoot
    with pytest.raises(ValueError, match=r"OdometryNoise\.scale must be a finite number >= 0"):
        OdometryNoise(scale=-0.01)
    with pytest.raises(ValueError, match="differs from the preset of that name"):
        sensor_noise(SensorNoise("paper", depth=DepthNoise(dropout=0.1)))
    with pytest.raises(ValueError, match=r"unknown keys \['colour'\]"):
        SensorNoise.from_dict({"name": "x", "colour": {}})
    with pytest.raises(ValueError, match="sensor noise depth: .*'bogus'"):
        SensorNoise.from_dict({"name": "x", "depth": {"bogus": 1}})
    noisy = SENSOR_PRESETS["noisy"]
    assert sensor_noise(noisy.as_dict()) == noisy  # the dict form (manifests, workers) round-trips
    custom = SensorNoise("mine", actuation=ActuationNoise(turn_std=1.0))
    assert sensor_noise(custom) is custom
