"""`policies.learned.training.grouped_vec_env`: several envs a subprocess give what the same envs give in-process
(SB3's `DummyVecEnv`) and one a process (`SubprocVecEnv`), step for step, with indices in the caller's order
and errors raised in the parent; the ObjectNav env's frames are the same whether its envs share a process or
not."""

import multiprocessing
import os
from functools import partial

import gymnasium
import numpy as np
import pytest
from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv

from policies.learned.training.grouped_vec_env import GroupedSubprocVecEnv, group_sizes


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
        self.fail_on_step = False

    def _obs(self) -> dict:
        return {"x": self.np_random.random(2).astype(np.float32), "t": np.array([self.t], np.float32)}

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        self.t, self.length = 0, int(self.np_random.integers(2, 7))
        return self._obs(), {"index": self.index, "options": options}

    def step(self, action):
        if self.fail_on_step:
            raise ValueError(f"env {self.index} cannot step")
        self.t += 1
        reward = float(action) + 0.1 * self.index
        return self._obs(), reward, self.t >= self.length, False, {"t": self.t, "index": self.index}

    def scaled(self, k: int) -> int:
        return self.index * k

    def refuse(self) -> None:
        raise ValueError(f"env {self.index} refuses")

    def refuse_oddly(self) -> None:
        raise _OddError("two", "arguments")

    def die(self) -> None:
        os._exit(3)

    def echo(self, method=None, args=None) -> tuple:
        return method, args


class _OddError(Exception):
    """An exception that does not unpickle: its ``__init__`` takes two arguments and passes one on."""

    def __init__(self, a: str, b: str) -> None:
        super().__init__(f"{a} {b}")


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


@pytest.mark.slow  # CI time: test_sb3.py::test_several_envs_share_one_process_a_core runs the layout by default
def test_steps_as_the_same_envs_in_process_and_one_a_process():
    ref, apart = DummyVecEnv(_fns(3)), SubprocVecEnv(_fns(3), start_method="spawn")
    grouped = GroupedSubprocVecEnv(_fns(3), processes=2)  # groups of 2 and 1
    try:
        assert len(grouped.remotes) == 2
        for venv in (ref, apart, grouped):
            venv.seed(7)
            venv.set_options([{"k": i} for i in range(3)])
        first = ref.reset()
        for venv in (apart, grouped):
            _same(first, venv.reset())
            assert list(venv.reset_infos) == list(ref.reset_infos)
        actions = np.random.default_rng(0).integers(0, 3, size=(30, 3))
        ended = 0
        for a in actions:
            obs_r, rew_r, done_r, info_r = ref.step(a)
            obs_s, rew_s, done_s, info_s = apart.step(a)
            obs_g, rew_g, done_g, info_g = grouped.step(a)
            for obs in (obs_s, obs_g):
                _same(obs_r, obs)
            _same(rew_r, rew_g)  # float32, as DummyVecEnv's
            _same(rew_r, rew_s.astype(np.float32))  # SubprocVecEnv stacks Python floats into float64
            _same(done_r, done_g)
            _same(done_r, done_s)
            assert len(info_r) == len(info_s) == len(info_g) == 3
            for ir, i_s, ig in zip(info_r, info_s, info_g, strict=True):
                _same(ir, ig)  # the terminal observation of an ended episode included
                _same(ir, i_s)
            assert list(ref.reset_infos) == list(grouped.reset_infos) == list(apart.reset_infos)
            ended += int(done_r.sum())
        assert ended >= 10  # auto-resets happened in both groups
    finally:
        for venv in (ref, apart, grouped):
            venv.close()


def test_indices_answer_in_the_callers_order_and_errors_reach_the_parent():
    grouped = GroupedSubprocVecEnv(_fns(5), processes=2)
    try:
        assert grouped.env_method("scaled", 2, indices=[4, 0, 2]) == [8, 0, 4]
        assert grouped.env_method("scaled", 1, indices=[3, 3, 1]) == [3, 3, 1]  # a repeated index answers twice
        assert grouped.env_method("echo", method="m", args="a", indices=[0]) == [("m", "a")]
        assert grouped.get_attr("tag", indices=[3, 1]) == ["env3", "env1"]
        grouped.set_attr("tag", "x", indices=[1, 4])
        assert grouped.get_attr("tag") == ["env0", "x", "env2", "env3", "x"]
        assert grouped.env_is_wrapped(gymnasium.Wrapper) == [False] * 5
        assert grouped.has_attr("tag") and not grouped.has_attr("no_such_attribute")
        with pytest.raises(ValueError, match="env 3 refuses") as caught:
            grouped.env_method("refuse", indices=[3])
        assert any("envs 3..4" in note for note in caught.value.__notes__)  # the group it came from
        assert grouped.get_attr("tag", indices=3) == ["env3"]  # the process lives on
        with pytest.raises(RuntimeError, match="_OddError: two arguments"):  # sent as what it says
            grouped.env_method("refuse_oddly", indices=[0, 4])
        grouped.set_attr("fail_on_step", True, indices=[3])
        grouped.reset()
        with pytest.raises(ValueError, match="env 3 cannot step"):
            grouped.step(np.zeros(5, dtype=np.int64))
        grouped.set_attr("fail_on_step", False)  # every pipe is still in step with its questions
        assert grouped.get_attr("index") == [0, 1, 2, 3, 4]
        grouped.step(np.zeros(5, dtype=np.int64))
        grouped.step_async(np.zeros(5, dtype=np.int64))  # closed with a step in flight
    finally:
        grouped.close()
    grouped.close()  # closing twice is harmless
    assert not any(p.is_alive() for p in grouped.processes)


def test_a_process_that_dies_is_an_error_naming_its_envs_and_close_still_ends():
    grouped = GroupedSubprocVecEnv(_fns(4), processes=2)
    try:
        with pytest.raises(EOFError) as caught:
            grouped.env_method("die", indices=[1])
        assert any("envs 0..1" in note for note in caught.value.__notes__)
    finally:
        grouped.close()
    assert not any(p.is_alive() for p in grouped.processes)


@pytest.mark.slow  # CI time: a dying process's error is checked by default (the test above)
def test_an_env_that_cannot_be_built_is_an_error_at_construction():
    before = set(multiprocessing.active_children())
    with pytest.raises(RuntimeError, match="cannot be built") as caught:
        GroupedSubprocVecEnv([*_fns(2), _broken], processes=2)
    assert any("envs 2..2" in note for note in caught.value.__notes__)
    assert not set(multiprocessing.active_children()) - before  # no process left behind


@pytest.mark.slow  # CI time: test_sb3.py::test_several_envs_share_one_process_a_core trains on this layout by default
def test_objectnav_frames_are_the_same_for_envs_sharing_a_process_and_for_each_alone():
    from policies.learned.training import objectnav as on
    from policies.learned.training.sb3 import EnvFactory

    settings = on.ObjectNavTrainSettings(train="train_mini", houses=1, per_house=4, max_steps=8, resolution=40)
    episodes = on._episodes(settings.train, settings.per_house, settings.seed, houses=1)
    factories = [EnvFactory(on.make_env, episodes[i::2], settings, i) for i in range(2)]
    actions = np.random.default_rng(0).integers(0, 3, size=(12, 2))
    together = GroupedSubprocVecEnv(factories, processes=1)  # both envs in one subprocess
    try:
        shared = [together.reset()] + [together.step(a)[0] for a in actions]
    finally:
        together.close()
    for i, factory in enumerate(factories):  # each env alone, here
        alone = DummyVecEnv([factory])
        try:
            frames = [alone.reset()] + [alone.step(a[i : i + 1])[0] for a in actions]
        finally:
            alone.close()
        for mine, theirs in zip(frames, shared, strict=True):
            _same(mine, {k: v[i : i + 1] for k, v in theirs.items()})
    assert shared[-1]["robot/rgb"].std() > 5  # frames were drawn
