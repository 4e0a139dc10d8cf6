"""`HouseSwitchingEnvironment`: houses kept open are reused, not rebuilt, and give the same episodes as
rebuilt ones; bad settings are named."""

import dataclasses
from types import SimpleNamespace

import numpy as np
import pytest

from mjhot.env import HouseSwitchingEnvironment
from mjhot.episodes.dataset import load_dataset
from mjhot.robot import CameraConfig
from mjhot.tasks.objectnav import make_objectnav_env, objectnav_episodes


def _episodes():
    """Two ObjectNav episodes in each of two small val houses (only those two houses are built)."""
    ds = load_dataset("val_mini")
    houses = list(dict.fromkeys((e.house_size, e.house_seed) for e in ds.episodes if e.house_size == "small"))[:2]
    ds = dataclasses.replace(ds, episodes=[e for e in ds.episodes if (e.house_size, e.house_seed) in houses])
    return objectnav_episodes(ds, per_house=2, seed=0)


def _run(keep: int, episodes: list, monkeypatch) -> tuple[list, int]:
    import mjhot.env

    built = []
    make = mjhot.env.make_environment

    def counted(*args, **kwargs):
        built.append(1)
        return make(*args, **kwargs)

    monkeypatch.setattr(mjhot.env, "make_environment", counted)
    env = make_objectnav_env(
        episodes, camera=CameraConfig(width=40, height=40), seed=3, order="sequential", keep_houses=keep
    )
    assert isinstance(env, HouseSwitchingEnvironment)
    frames = []
    try:
        for _ in range(2 * len(episodes)):  # every house twice
            ts = env.reset()
            for action in (0, 1, 0):
                ts = env.step(action)
            frames.append(np.asarray(ts.observation["robot/rgb"]).copy())
    finally:
        env.close()
    return frames, len(built)


def test_kept_houses_are_reused_and_replay_the_same(monkeypatch):
    episodes = _episodes()
    rebuilt, n_rebuilt = _run(1, episodes, monkeypatch)
    kept, n_kept = _run(2, episodes, monkeypatch)
    assert n_kept == 2 and n_rebuilt == 4  # two houses, each visited twice
    for a, b in zip(rebuilt, kept, strict=True):
        np.testing.assert_array_equal(a, b)


def test_bad_keep_houses_is_named():
    episode = SimpleNamespace(house_size="small", house_seed=0)
    with pytest.raises(ValueError, match="keep_houses"):
        HouseSwitchingEnvironment([episode], lambda house, eps: None, keep_houses=0)
