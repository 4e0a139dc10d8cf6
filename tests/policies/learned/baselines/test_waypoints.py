"""OracleMap-Waypoints (appendix B.2): the bins' geometry, B.2's rule for t_k, one Gymnasium step per
waypoint (at most t_k environment steps, the high-level action on arrival), and RecurrentPPO training from
the command with a checkpoint that reloads as an agent acting as the trained model does."""

from dataclasses import replace

import numpy as np
import pytest
import torch

from policies.learned.baselines import waypoints as wp


def test_bins_lie_on_a_5_m_square_centred_on_the_robot_heading_up() -> None:
    pose = np.array([1.0, 2.0, 0.0])
    assert np.allclose(wp.waypoint_xy(pose, 0), [1.0 + 2.25, 2.0 + 2.25])  # row 0, col 0: far ahead, left
    assert np.allclose(wp.waypoint_xy(pose, 99), [1.0 - 2.25, 2.0 - 2.25])  # row 9, col 9: behind, right
    turned = np.array([1.0, 2.0, np.pi / 2])  # heading +y: ahead is +y, left is -x
    assert np.allclose(wp.waypoint_xy(turned, 4), [1.0 - 0.25, 2.0 + 2.25])
    assert wp.decode(100 + 37) == (3, 7, 1) and wp.decode(37) == (3, 7, 0)
    centres = np.array([wp.waypoint_xy(pose, a) for a in range(wp.BINS)])
    assert np.allclose(centres, [wp.waypoint_xy(pose, a + wp.BINS) for a in range(wp.BINS)])  # DROP: same bins
    assert len({tuple(np.round(c, 6)) for c in centres}) == 100
    with pytest.raises(ValueError, match="outside 0..199"):
        wp.decode(200)


def test_t_k_stays_below_the_prediction_range() -> None:
    wp.check_t_k(wp.T_K, 0.25)
    with pytest.raises(ValueError, match="half-width 2.5 m"):
        wp.check_t_k(10, 0.25)
    with pytest.raises(ValueError, match="positive"):
        wp.check_t_k(0, 0.25)


def test_a_step_drives_at_most_t_k_env_steps_and_acts_on_arrival() -> None:
    env = wp.WaypointEnv("val_mini", seed=0, order="sequential", max_steps=60, visuals="flat")
    try:
        obs, _ = env.reset()
        assert set(obs) == set(env.observation_space.spaces) and "robot/rgb" not in obs
        drop = env.action_space.n // 2
        # The four bins around the robot are within reach: a DROP there fires at once.
        _, _, _, _, info = env.step(drop + 4 * wp.SIDE + 4)
        assert info["env_steps"] == 1 and int(env._last.observation["prev_action"]) == env.driver._high[1]
        start = np.asarray(env._last.observation["privileged/pose"]).copy()
        target = wp.waypoint_xy(start, 2 * wp.SIDE + 4)  # 1.25 m ahead
        _, _, _, _, info = env.step(2 * wp.SIDE + 4)
        pose = np.asarray(env._last.observation["privileged/pose"])
        assert 1 <= info["env_steps"] <= wp.T_K
        assert np.hypot(*(pose[:2] - target)) < np.hypot(*(start[:2] - target))  # it drove toward the bin
        total, done = 1 + info["env_steps"], False
        while not done:
            _, _, term, trunc, info = env.step(int(np.random.default_rng(total).integers(200)))
            total += info["env_steps"]
            done = term or trunc
        assert env.dm_env.task.episode_metrics().steps == total == 60  # the task's limit counts env steps
    finally:
        env.close()


@pytest.mark.slow  # CI time: the flat trainers' command, resume and reload are checked by default in test_flat
def test_training_from_the_command_and_the_agent_reloads(tmp_path) -> None:
    from policies.learned.networks.actors import recurrent_step
    from policies.learned.training import flat as ft
    from policies.learned.training.sb3 import read_run, saved_model

    tiny = ft.FlatTrainSettings(
        baseline="oraclemap-waypoints",
        steps=32,
        workers=1,
        n_steps=16,
        batch=16,
        epochs=1,
        max_steps=40,
        val_episodes=1,
        lstm_hidden=32,
    )
    first = ft.OracleMapWaypointsTrainer(tiny, tmp_path).train(progress=False)
    assert first["finished"] and first["steps"] == 32 and first["val"]["mean_steps"] <= 40
    before = read_run(tmp_path / "checkpoint.pt")["policy"]
    assert ft.OracleMapWaypointsTrainer(replace(tiny, steps=48), tmp_path).train(progress=False)["steps_this_run"] == 16
    model = saved_model(tmp_path / "checkpoint.pt")
    assert any(not torch.equal(before[k], v) for k, v in model.policy.state_dict().items())
    assert model.action_space.n == 200

    agent = wp.OracleMapWaypointsAgent(checkpoint=str(tmp_path / "checkpoint.pt"), deterministic=True)
    assert agent.requires_privileged and agent.driver.t_k == tiny.t_k
    env = ft.make_env(tiny, "val_mini", seed=0)
    try:
        obs, _ = env.reset()
        agent.configure(env.driver.info)
        agent.reset()
        state, start = None, np.ones((1,), dtype=bool)
        for _ in range(4):  # each waypoint the model picks, the agent drives the same env steps
            want, state = recurrent_step(model.policy, obs, state, start)  # the most probable waypoint
            start[:] = False
            ts = env._last
            env.driver.begin(int(want), ts)
            first_action = env.driver.next(ts)
            env.driver.reset()
            assert agent(ts) == first_action
            obs, _, term, trunc, _ = env.step(int(want))
            agent.driver.reset()  # the env drove the rest of the waypoint; the agent's next call chooses anew
            if term or trunc:
                break
    finally:
        env.close()

    from mjhot.evaluate import evaluate
    from mjhot.tasks.longhot import LongHOTConfig

    summary = evaluate(
        "oraclemap-waypoints",
        "val_mini",
        tmp_path / "eval",
        episodes=1,
        agent_kwargs={"checkpoint": str(tmp_path / "checkpoint.pt")},
        config=LongHOTConfig(max_steps=20, visuals="flat"),
        progress=False,
    )
    assert summary["episodes"] == 1 and summary["mean_steps"] == 20
