"""`mjhot train nomap | oraclemap-occ | oraclemap-occobj`: RecurrentPPO training from the command resumes, the
weights move, an export reloads as the agent (and ``--remeasure`` measures it again), and a checkpoint as an
agent takes the trained model's actions."""

import json
from dataclasses import replace

import numpy as np
import pytest
import torch

from policies.learned import store
from policies.learned.baselines.flat import NoMapAgent, OracleMapOccAgent, OracleMapOccObjAgent
from policies.learned.baselines.specs import BASELINES
from policies.learned.training import flat as ft
from policies.learned.training.sb3 import read_run


def train(settings: ft.FlatTrainSettings, out) -> dict:
    return ft.FlatTrainer.BY_NAME[settings.baseline](settings, out).train(progress=False)


TINY = dict(
    steps=64, workers=1, n_steps=32, batch=32, epochs=1, max_steps=30, val_episodes=1, resolution=48, lstm_hidden=32
)


def test_the_training_command_resumes_and_a_checkpoint_reloads(tmp_path) -> None:
    """OracleMap (Occ+Obj), the largest encoder: RecurrentPPO trains from the command, resumes, the weights
    move, and the checkpoint as an agent acts as the trained model does on the training env's observations."""
    assert set(ft.FlatTrainer.BY_NAME) == set(BASELINES)  # a trainer each
    tiny = ft.FlatTrainSettings(baseline="oraclemap-occobj", **TINY)
    first = train(tiny, tmp_path)
    assert first["finished"] and first["steps"] == 64 and first["val"]["episodes"] == 1
    assert 0.0 <= first["val"]["progress"] <= 1.0 and first["val"]["mean_steps"] <= 30
    at_64 = read_run(tmp_path / "checkpoint.pt")["policy"]
    more = train(replace(tiny, steps=96), tmp_path)
    assert more["steps"] == 96 and more["steps_this_run"] == 32  # resumed, not restarted
    assert [r["steps"] for r in ft.jsonl(tmp_path / "val.jsonl")] == [64, 96]
    model, env = _model(replace(tiny, steps=96), tmp_path)
    assert model.num_timesteps == 96
    assert any(not torch.equal(at_64[k], v) for k, v in model.policy.state_dict().items())
    with pytest.raises(ValueError, match="other settings"):
        train(replace(tiny, lr=1e-3), tmp_path)
    with pytest.raises(ValueError, match="unknown flat baseline"):
        ft.FlatTrainSettings(baseline="oraclemap")
    with pytest.raises(ValueError, match="standard is a test-split dataset"):
        train(replace(tiny, train="standard"), tmp_path / "bad")

    # --export: the policy alone in the store's format, with its card; it reloads as the agent's default form.
    run = ft.FlatTrainer.of_run(tmp_path)
    assert type(run) is ft.OracleMapOccObjTrainer
    shipped = run.export("mjhot train oraclemap-occobj (test)", tmp_path / "card.md", tmp_path / "occobj.pt")
    record = json.loads((tmp_path / "card.json").read_text())
    assert record["steps"] == 96 and record["val_shipped"]["episodes"] == 1 and record["module"] == "oraclemap-occobj"
    assert (tmp_path / "card_curve.png").exists() and "RecurrentPPO" in (tmp_path / "card.md").read_text()
    assert "actions sampled" in (tmp_path / "card.md").read_text()  # val measured as the agent acts
    from_store = OracleMapOccObjAgent(checkpoint=str(shipped))
    assert from_store.card["steps"] == 96

    # --remeasure: a card exported before the baselines sampled (no val_actions) gets its shipped row measured
    # again as the agent acts, the same figures the export measured; the weights are written back unchanged.
    packed = torch.load(shipped, weights_only=True)
    old = {k: v for k, v in packed["card"].items() if k != "val_actions"}
    old["val_shipped"] = {**old["val_shipped"], "success": -1.0}  # a stale figure, to be replaced
    store.save(shipped, {**packed, "card": old})
    ft.OracleMapOccObjTrainer.remeasure(
        "mjhot train oraclemap-occobj --remeasure (test)", tmp_path / "again.md", shipped
    )
    again = torch.load(shipped, weights_only=True)
    assert again["state_dict"].keys() == packed["state_dict"].keys()
    assert all(torch.equal(v, packed["state_dict"][k]) for k, v in again["state_dict"].items())
    assert again["card"]["val_shipped"] == record["val_shipped"]
    assert again["card"]["val_actions"] == ft.ARGMAX and again["card"]["val_shipped_actions"] == ft.SAMPLED
    text = (tmp_path / "again.md").read_text()
    assert "the run's rows with the most probable action" in text and "--remeasure (test)" in text
    store.save(shipped, {**again, "card": {**again["card"], "val_houses": ["small 1"]}})
    with pytest.raises(ValueError, match="the val set changed since"):
        ft.OracleMapOccObjTrainer.remeasure("x", None, shipped)

    # The agent's most probable action is SB3's deterministic one, step after step (the LSTM state carried
    # alike); sampled, two agents seeded alike act alike, and a different seed acts otherwise somewhere.
    agent = OracleMapOccObjAgent(checkpoint=str(tmp_path / "checkpoint.pt"), deterministic=True)
    sampled = [OracleMapOccObjAgent(checkpoint=str(tmp_path / "checkpoint.pt"), seed=s) for s in (3, 3, 4)]
    wanted, (argmax, *acted) = _replay(model, env, [agent, *sampled], 12)
    assert argmax == wanted
    assert acted[0] == acted[1] and acted[0] != acted[2]
    assert all(0 <= a < 5 for a in acted[2])


def _model(settings, out):
    """The run's model restored from its checkpoint onto one val env (`SB3Trainer.load_model`), and the env."""
    from stable_baselines3.common.vec_env import DummyVecEnv

    env = DummyVecEnv([lambda: ft.make_env(settings, "val_mini", seed=0)])
    return ft.FlatTrainer.BY_NAME[settings.baseline](settings, out).load_model(env), env


def _replay(model, vec_env, agents: list, steps: int) -> tuple[list[int], list[list[int]]]:
    """The trained ``model``'s most probable actions on its val env for ``steps`` steps (its LSTM state
    carried), and what each of ``agents`` chose from the same time steps."""
    wanted: list[int] = []
    acted: list[list[int]] = [[] for _ in agents]
    env = vec_env.envs[0]
    try:
        obs, _ = env.reset()
        state, start = None, np.ones((1,), dtype=bool)
        for _ in range(steps):
            want, state = model.predict(obs, state=state, episode_start=start, deterministic=True)
            start[:] = False
            wanted.append(int(want))
            for row, a in zip(acted, agents, strict=True):
                row.append(a(env.unwrapped._last))
            obs, *_ = env.step(int(want))
    finally:
        vec_env.close()
    return wanted, acted


# Slow for CI time: the command test above trains OracleMap (Occ+Obj), whose encoder holds NoMap's image branch,
# by default, and the report's check plays every shipped baseline as an agent.
@pytest.mark.slow
@pytest.mark.parametrize("name", ["nomap", "oraclemap-occ"])
def test_the_other_image_baselines_train_and_reload(tmp_path, name: str) -> None:
    """NoMap and OracleMap (Occ), each trained a rollout from its command: the weights move, and the saved
    checkpoint as its agent takes the trained model's most probable actions."""
    tiny = ft.FlatTrainSettings(baseline=name, **{**TINY, "steps": 32})
    assert train(tiny, tmp_path)["steps"] == 32
    before = read_run(tmp_path / "checkpoint.pt")["policy"]
    assert train(replace(tiny, steps=64), tmp_path)["steps_this_run"] == 32
    model, env = _model(replace(tiny, steps=64), tmp_path)
    assert any(not torch.equal(before[k], v) for k, v in model.policy.state_dict().items())
    cls = {"nomap": NoMapAgent, "oraclemap-occ": OracleMapOccAgent}[name]
    agent = cls(checkpoint=str(tmp_path / "checkpoint.pt"), deterministic=True)
    assert agent.requires_privileged == (name != "nomap")
    wanted, (acted,) = _replay(model, env, [agent], 4)
    assert acted == wanted
