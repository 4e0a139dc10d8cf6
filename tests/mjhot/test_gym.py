import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from stable_baselines3.common.env_checker import check_env as sb3_check_env

import mjhot  # noqa: F401 - registers mjhot/LongHOT-v0


@pytest.fixture(scope="module")
def env():
    e = gym.make("mjhot/LongHOT-v0", dataset="train_mini", max_steps=30)
    yield e
    e.close()


def test_gymnasium_and_sb3_checkers_pass(env):
    with pytest.warns(UserWarning):  # both checkers warn about float depth images; neither fails
        check_env(env.unwrapped, skip_render_check=True)
        sb3_check_env(env.unwrapped, warn=True)


def test_spaces_steps_and_truncation(env):
    assert env.action_space == gym.spaces.Discrete(5)
    assert set(env.observation_space) == {"robot/rgb", "robot/depth", "hand_state", "goal_state", "prev_action"}
    obs, info = env.reset(seed=3)
    assert env.observation_space.contains(obs)
    for i in range(40):
        obs, reward, terminated, truncated, info = env.step(i % 3)
        assert np.isfinite(reward) and "reward_terms" in info
        if terminated or truncated:
            break
    assert truncated and not terminated and i == 29


def test_seeded_resets_repeat(env):
    a, _ = env.reset(seed=11)
    b, _ = env.reset(seed=11)
    assert all(np.array_equal(a[k], b[k]) for k in a)
