"""`policies.learned.grouped_vec_env`: several envs a subprocess give what the same envs give in-process
(SB3's `DummyVecEnv`), step for step, with indices in the caller's order and errors raised in the parent; the
ObjectNav env's frames are the same whether its envs share a process or not."""

from functools import partial

import gymnasium
import numpy as np
import pytest
from stable_baselines3.common.vec_env import DummyVecEnv

from policies.learned.grouped_vec_env import GroupedSubprocVecEnv, group_sizes


class _Counter(gymnasium.Env):
    """Seeded random observations, episodes of a seeded random length, an info each step."""

    observation_space = gymnasium.spaces.Dict(
        {
            "x": gymnasium.spaces.Box(0.0, 1.0, (2,), np.float32),
            "t": gymnasium.spaces.Box(0.0, 100.0, (1,), np.float32),
        }
    )
    action_space = gymnasium.spaces.Discrete(3)

    def __init__(self, index: int) -> None:
        self.index, self.tag, self.t, self.length = index, f"env{index}", 0, 0

    def _obs(self) -> dict:
        return {"x": self.np_random.random(2).astype(np.float32), "t": np.array([self.t], np.float32)}

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        self.t, self.length = 0, int(self.np_random.integers(2, 7))
        return self._obs(), {"index": self.index, "options": options}

    def step(self, action):
        self.t += 1
        reward = float(action) + 0.1 * self.index
        return self._obs(), reward, self.t >= self.length, False, {"t": self.t, "index": self.index}

    def scaled(self, k: int) -> int:
        return self.index * k

    def refuse(self) -> None:
        raise ValueError(f"env {self.index} refuses")


def _broken() -> gymnasium.Env:
    raise RuntimeError("this env cannot be built")


def _fns(n: int) -> list:
    return [partial(_Counter, i) for i in range(n)]


def _same(a, b) -> None:
    if isinstance(a, dict):
        assert a.keys() == b.keys()
        for k in a:
            _same(a[k], b[k])
    elif isinstance(a, np.ndarray):
        assert a.dtype == b.dtype
        np.testing.assert_array_equal(a, b)
    else:
        assert a == b


def test_groups_are_as_even_as_lock_step_wants():
    assert group_sizes(4, 2) == [2, 2]
    assert group_sizes(5, 2) == [3, 2]
    assert group_sizes(2, 4) == [1, 1]
    assert group_sizes(7, 3) == [3, 3, 1]
    with pytest.raises(ValueError, match="at least one env"):
        group_sizes(0, 2)


def test_steps_as_the_same_envs_in_process():
    ref, grouped = DummyVecEnv(_fns(5)), GroupedSubprocVecEnv(_fns(5), processes=2)
    try:
        assert len(grouped.remotes) == 2
        for venv in (ref, grouped):
            venv.seed(7)
            venv.set_options([{"k": i} for i in range(5)])
        _same(ref.reset(), grouped.reset())
        assert list(ref.reset_infos) == list(grouped.reset_infos)
        actions = np.random.default_rng(0).integers(0, 3, size=(30, 5))
        ended = 0
        for a in actions:
            obs_r, rew_r, done_r, info_r = ref.step(a)
            obs_g, rew_g, done_g, info_g = grouped.step(a)
            _same(obs_r, obs_g)
            _same(rew_r, rew_g)
            _same(done_r, done_g)
            assert len(info_r) == len(info_g) == 5
            for ir, ig in zip(info_r, info_g, strict=True):
                _same(ir, ig)  # the terminal observation of an ended episode included
            assert list(ref.reset_infos) == list(grouped.reset_infos)
            ended += int(done_r.sum())
        assert ended >= 10  # auto-resets happened in both groups
    finally:
        ref.close()
        grouped.close()


def test_indices_answer_in_the_callers_order_and_errors_reach_the_parent():
    grouped = GroupedSubprocVecEnv(_fns(5), processes=2)
    try:
        assert grouped.env_method("scaled", 2, indices=[4, 0, 2]) == [8, 0, 4]
        assert grouped.get_attr("tag", indices=[3, 1]) == ["env3", "env1"]
        grouped.set_attr("tag", "x", indices=[1, 4])
        assert grouped.get_attr("tag") == ["env0", "x", "env2", "env3", "x"]
        assert grouped.env_is_wrapped(gymnasium.Wrapper) == [False] * 5
        assert grouped.has_attr("tag") and not grouped.has_attr("no_such_attribute")
        with pytest.raises(ValueError, match="env 3 refuses") as caught:
            grouped.env_method("refuse", indices=[3])
        assert any("envs 3..4" in note for note in caught.value.__notes__)  # the group it came from
        assert grouped.get_attr("tag", indices=3) == ["env3"]  # the process lives on
    finally:
        grouped.close()
    grouped.close()  # closing twice is harmless


def test_an_env_that_cannot_be_built_is_an_error_at_construction():
    with pytest.raises(RuntimeError, match="cannot be built") as caught:
        GroupedSubprocVecEnv([*_fns(2), _broken], processes=2)
    assert any("envs 2..2" in note for note in caught.value.__notes__)


def test_objectnav_frames_are_the_same_in_one_process_and_in_two():
    from policies.learned import objectnav as on
    from policies.learned.sb3_run import EnvFactory

    settings = on.ObjectNavTrainSettings(train="train_mini", houses=1, per_house=4, max_steps=8, resolution=40)
    episodes = on._episodes(settings.train, settings.per_house, settings.seed, houses=1)

    def factories() -> list:
        return [EnvFactory(on.make_env, episodes[i::2], settings, i) for i in range(2)]

    together, apart = GroupedSubprocVecEnv(factories(), processes=1), GroupedSubprocVecEnv(factories(), processes=2)
    try:
        _same(together.reset(), apart.reset())
        for a in np.random.default_rng(0).integers(0, 3, size=(12, 2)):
            (obs_t, rew_t, done_t, _), (obs_a, rew_a, done_a, _) = together.step(a), apart.step(a)
            _same(obs_t, obs_a)
            _same(rew_t, rew_a)
            _same(done_t, done_a)
        assert obs_t["robot/rgb"].std() > 5  # frames were drawn
    finally:
        together.close()
        apart.close()
