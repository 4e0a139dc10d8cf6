"""`mjhot train objectnav`: a few PPO updates run, val figures are written, a rerun with a larger budget
resumes from the checkpoint, other settings are refused, the weights move, and the exported policy reloads to
the same actions."""

import json

import numpy as np
import pytest
import torch

from policies.learned import store
from policies.learned.training import objectnav as on
from policies.learned.training.sb3 import read_run, saved_model

CHECKPOINT = on.ObjectNavTrainer.CHECKPOINT


def train(settings: on.ObjectNavTrainSettings, out) -> dict:
    return on.ObjectNavTrainer(settings, out).train(progress=False)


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
    first = train(on.ObjectNavTrainSettings(**TINY), tmp_path)
    at_64 = read_run(tmp_path / CHECKPOINT)["policy"]
    assert first["finished"] and first["steps"] == 64 and first["val"]["episodes"] == first["val_episodes"]
    assert 0.0 <= first["val"]["success"] <= 1.0
    more = train(on.ObjectNavTrainSettings(**{**TINY, "steps": 96}), tmp_path)
    assert more["steps"] == 96 and more["steps_this_run"] == 32  # resumed, not restarted
    rows = [json.loads(line) for line in (tmp_path / "val.jsonl").read_text().splitlines()]
    assert [r["steps"] for r in rows] == [64, 96]
    assert any((tmp_path / "tb").rglob("events.out.tfevents.*"))
    with pytest.raises(ValueError, match="other settings"):
        train(on.ObjectNavTrainSettings(**{**TINY, "lr": 1e-3}), tmp_path)

    model = saved_model(tmp_path / CHECKPOINT)  # the run's float32 policy
    assert model.num_timesteps == 96
    # The updates moved the weights: the checkpoint at 96 steps is not the one at 64.
    assert any(not torch.equal(a, b) for a, b in zip(at_64.values(), model.policy.state_dict().values(), strict=True))
    assert (tmp_path / "train.jsonl").read_text().strip()  # the training curve, once per rollout

    # Exported, the policy alone reloads to the trained model's action probabilities (float16 weights).
    run = on.ObjectNavTrainer.of_run(tmp_path)
    dest = run.export("mjhot train objectnav (test)", tmp_path / "card" / "objectnav.md", tmp_path / "o.pt")
    net, card = store.load("objectnav", dest)
    assert card["steps"] == 96 and card["val"]["steps"] == 96
    packed = torch.load(dest, weights_only=True)  # the shared feature extractor is stored once
    assert any(k.startswith("policy.pi_features_extractor") for k in packed["aliases"])
    assert not set(packed["aliases"]) & set(packed["state_dict"])
    assert card["val_sampled"]["episodes"] == card["val_argmax"]["episodes"] == 2
    # The card also says how the policy does from the other kind of starts (the object in view).
    assert set(card["val_sampled_by_starts"]) == {"any", "in_view"}
    assert card["val_sampled_by_starts"]["any"] == card["val_sampled"]
    assert card["val_sampled_by_starts"]["in_view"]["episodes"] == 2
    assert (tmp_path / "card" / "objectnav_curve.png").stat().st_size > 1000
    episodes = on._episodes("val_mini", 1, 0, houses=1)
    env = on.make_env(episodes, on.ObjectNavTrainSettings(**TINY), seed=0)
    try:
        obs, _ = env.reset()
        for _ in range(5):
            with torch.no_grad():
                tensors, _ = model.policy.obs_to_tensor(obs)
                ref = model.policy.get_distribution(tensors).distribution.probs[0].numpy()
            got = net.probabilities(obs)
            assert np.allclose(got, ref, atol=5e-3) and np.argmax(got) == np.argmax(ref)
            obs, *_ = env.step(int(np.argmax(got)))
    finally:
        env.close()

    # A new run can start from the exported weights (--init): policy and value heads as shipped.
    other = saved_model(tmp_path / CHECKPOINT)
    with torch.no_grad():
        for p in other.policy.parameters():
            p.zero_()
    (tmp_path / "warm").mkdir()
    record = on.warm_start(other, str(dest), tmp_path / "warm")
    shipped = net.policy.state_dict()
    assert all(torch.equal(v, shipped[k]) for k, v in other.policy.state_dict().items())
    assert record["steps"] == 96 and (tmp_path / "warm" / "init.pt").read_bytes() == dest.read_bytes()


def test_export_refuses_an_unfinished_run(tmp_path):
    with pytest.raises(FileNotFoundError, match="no objectnav run"):
        on.ObjectNavTrainer.of_run(tmp_path).export("x")


def test_bad_settings_are_named():
    with pytest.raises(ValueError, match="smallest image SB3's NatureCNN"):
        on.ObjectNavTrainSettings(resolution=32)
    with pytest.raises(ValueError, match="test-split dataset"):
        on._episodes("standard", 1, 0, houses=1)
    with pytest.raises(ValueError, match="starts must be one of"):
        on.ObjectNavTrainSettings(starts="behind")


def test_val_figures_average_their_sampling_seeds(monkeypatch):
    # evaluate_policy itself runs episodes (the tests above); here only what evaluate_sampled makes of its rows.
    calls = []

    def by_seed(model, episodes, settings, seed):
        calls.append(seed)
        return {"episodes": 2, "success": seed / 10, "spl": seed / 20, "mean_steps": 10.0 * seed}

    monkeypatch.setattr(on, "evaluate_policy", by_seed)
    row = on.evaluate_sampled(None, [], on.ObjectNavTrainSettings(**{**TINY, "seed": 3, "val_seeds": 2}))
    assert calls == [3, 4] and row["seeds"] == 2 and row["success_by_seed"] == [0.3, 0.4]
    assert row["success"] == pytest.approx(0.35) and row["mean_steps"] == pytest.approx(35.0)
    one = on.evaluate_sampled(None, [], on.ObjectNavTrainSettings(**TINY))
    assert "seeds" not in one and one["success"] == 0.0
    with pytest.raises(ValueError, match="val_seeds"):
        on.ObjectNavTrainSettings(val_seeds=0)
