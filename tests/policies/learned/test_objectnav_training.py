"""`mjhot train objectnav`: a few PPO updates run, val figures are written, a rerun with a larger budget
resumes from the checkpoint, other settings are refused, and the checkpoint reloads to the same actions."""

import json

import numpy as np
import pytest

from policies.learned import objectnav as on

TINY = dict(
    steps=64,
    train="train_mini",
    val="val_mini",
    houses=1,
    per_house=3,
    val_per_house=2,
    max_steps=16,
    resolution=40,
    workers=1,
    n_steps=32,
    batch=16,
    checkpoint_every=32,
    eval_every=10_000,
)


def test_train_resume_and_reload(tmp_path):
    from stable_baselines3 import PPO

    first = on.train(on.ObjectNavTrainSettings(**TINY), tmp_path, progress=False)
    assert first["finished"] and first["steps"] == 64 and first["val"]["episodes"] == first["val_episodes"]
    assert 0.0 <= first["val"]["success"] <= 1.0
    more = on.train(on.ObjectNavTrainSettings(**{**TINY, "steps": 96}), tmp_path, progress=False)
    assert more["steps"] == 96 and more["steps_this_run"] == 32  # resumed, not restarted
    rows = [json.loads(line) for line in (tmp_path / "val.jsonl").read_text().splitlines()]
    assert [r["steps"] for r in rows] == [64, 96]
    assert any((tmp_path / "tb").rglob("events.out.tfevents.*"))
    with pytest.raises(ValueError, match="other settings"):
        on.train(on.ObjectNavTrainSettings(**{**TINY, "lr": 1e-3}), tmp_path, progress=False)

    model = PPO.load(tmp_path / on.CHECKPOINT, device="cpu")
    assert model.num_timesteps == 96
    again = PPO.load(tmp_path / on.CHECKPOINT, device="cpu")
    episodes = on._episodes("val_mini", 1, 0, houses=1)
    env = on.make_env(episodes, on.ObjectNavTrainSettings(**TINY), seed=0)
    try:
        obs, _ = env.reset()
        assert np.array_equal(model.predict(obs, deterministic=True)[0], again.predict(obs, deterministic=True)[0])
    finally:
        env.close()


def test_bad_settings_are_named():
    with pytest.raises(ValueError, match="smallest image SB3's NatureCNN"):
        on.ObjectNavTrainSettings(resolution=32)
    with pytest.raises(ValueError, match="test-split dataset"):
        on._episodes("standard", 1, 0, houses=1)
