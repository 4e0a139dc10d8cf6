"""The flat baselines (appendix B.1, B.2): the layer sizes the paper gives, the map's cell classes,
RecurrentPPO training from the command (it resumes, the weights move, a checkpoint reloads as an agent to the
same actions), and the agent seeing what the training env gives."""

import json
from dataclasses import replace

import numpy as np
import pytest
import torch
from gymnasium import spaces
from torch import nn

from policies.learned import baselines as bl
from policies.learned import store
from policies.learned.models import FlatActor


def _space(maps: tuple[str, ...] = (), k: int = 4, r: int = 64, cells: int = 64) -> spaces.Dict:
    d = {
        "robot/rgb": spaces.Box(0, 255, (3, r, r), np.uint8),
        "robot/depth": spaces.Box(0, 255, (1, r, r), np.uint8),
        "hand_state": spaces.Box(0.0, 1.0, (k + 1,), np.float32),
        "goal_state": spaces.Box(0.0, 1.0, (k,), np.float32),
        "prev_action": spaces.Box(-1, 4, (1,), np.int32),
    }
    d.update({m: spaces.Box(0, 255, (cells, cells), np.uint8) for m in maps})
    return spaces.Dict(d)


def _convs(net: nn.Module) -> list[tuple]:
    return [(m.kernel_size[0], m.stride[0], m.out_channels) for m in net.modules() if isinstance(m, nn.Conv2d)]


def test_the_encoders_have_the_papers_layers() -> None:
    nomap = bl.FlatAgentExtractor(_space())
    assert _convs(nomap.image) == [(8, 4, 32), (4, 2, 64), (3, 1, 32)]
    assert nomap.features_dim == 512 + 32 * 3 and not hasattr(nomap, "map")
    occobj = bl.FlatAgentExtractor(_space((bl.OCCUPANCY, bl.OBJECTS)))
    assert _convs(occobj.map) == [(4, 3, 32), (3, 1, 64), (2, 1, 32)]
    assert occobj.map_embedding.embedding_dim == 16 and occobj.classes == 2 + 6
    assert occobj.features_dim == 512 + 32 * 3 + 256
    assert bl.FlatAgentExtractor(_space((bl.OCCUPANCY,))).classes == 2
    with pytest.raises(ValueError, match="missing \\['prev_action'\\]"):
        bl.FlatAgentExtractor(spaces.Dict({k: v for k, v in _space().spaces.items() if k != "prev_action"}))
    with pytest.raises(ValueError, match="unknown flat baseline 'oraclemap'"):
        bl.baseline("oraclemap")


def test_cell_classes_and_the_map_branch() -> None:
    net = bl.FlatAgentExtractor(_space((bl.OCCUPANCY, bl.OBJECTS)))
    occ = torch.zeros(1, 64, 64, dtype=torch.uint8)
    occ[0, 0, :] = 1
    ids = torch.zeros_like(occ)
    ids[0, 10, 10], ids[0, 0, 5] = 2, 6  # a target, and the goal drawn over a wall
    obs = {bl.OCCUPANCY: occ, bl.OBJECTS: ids}
    cls = net.cell_classes(obs)
    assert cls[0, 10, 10] == 3 and cls[0, 0, 5] == 7 and cls[0, 0, 0] == 1 and cls[0, 5, 5] == 0
    batch = {k: torch.as_tensor(np.stack([v.sample() * 0] * 2)) for k, v in _space().spaces.items()}
    batch.update({bl.OCCUPANCY: occ.repeat(2, 1, 1), bl.OBJECTS: ids.repeat(2, 1, 1)})
    a = net(batch)
    batch[bl.OBJECTS] = torch.zeros_like(batch[bl.OBJECTS])
    assert a.shape == (2, net.features_dim) and not torch.allclose(a, net(batch))  # the objects matter


TINY = dict(
    steps=64, workers=1, n_steps=32, batch=32, epochs=1, max_steps=30, val_episodes=1, resolution=48, lstm_hidden=32
)


def test_the_training_command_resumes_and_a_checkpoint_reloads(tmp_path) -> None:
    """OracleMap (Occ+Obj), the largest encoder: RecurrentPPO trains from the command, resumes, the weights
    move, and the checkpoint as an agent acts as the trained model does on the training env's observations."""
    from sb3_contrib import RecurrentPPO

    from policies.learned import flat_train as ft
    from policies.learned.train import FLAT_BASELINES

    assert set(FLAT_BASELINES) == set(bl.BASELINES)
    tiny = ft.FlatTrainSettings(baseline="oraclemap-occobj", **TINY)
    first = ft.train(tiny, tmp_path, progress=False)
    assert first["finished"] and first["steps"] == 64 and first["val"]["episodes"] == 1
    assert 0.0 <= first["val"]["progress"] <= 1.0 and first["val"]["mean_steps"] <= 30
    at_64 = {k: v.clone() for k, v in RecurrentPPO.load(tmp_path / "checkpoint.zip").policy.state_dict().items()}
    more = ft.train(replace(tiny, steps=96), tmp_path, progress=False)
    assert more["steps"] == 96 and more["steps_this_run"] == 32  # resumed, not restarted
    assert [r["steps"] for r in ft.jsonl(tmp_path / "val.jsonl")] == [64, 96]
    model = RecurrentPPO.load(tmp_path / "checkpoint.zip", device="cpu")
    assert any(not torch.equal(at_64[k], v) for k, v in model.policy.state_dict().items())
    with pytest.raises(ValueError, match="other settings"):
        ft.train(replace(tiny, lr=1e-3), tmp_path, progress=False)
    with pytest.raises(ValueError, match="unknown flat baseline"):
        ft.FlatTrainSettings(baseline="oraclemap")
    with pytest.raises(ValueError, match="standard is a test-split dataset"):
        ft.train(replace(tiny, train="standard"), tmp_path / "bad", progress=False)

    # --export: the policy alone in the store's format, with its card; it reloads as the agent's default form.
    shipped = ft.export(tmp_path, "mjhot train oraclemap-occobj (test)", tmp_path / "card.md", tmp_path / "occobj.pt")
    record = json.loads((tmp_path / "card.json").read_text())
    assert record["steps"] == 96 and record["val_shipped"]["episodes"] == 1 and record["module"] == "oraclemap-occobj"
    assert (tmp_path / "oraclemap-occobj_curve.png").exists() and "RecurrentPPO" in (tmp_path / "card.md").read_text()
    assert "actions sampled" in (tmp_path / "card.md").read_text()  # val measured as the agent acts
    from_store = bl.OracleMapOccObjAgent(checkpoint=str(shipped))
    assert from_store.card["steps"] == 96

    # --remeasure: a card exported before the baselines sampled (no val_actions) gets its shipped row measured
    # again as the agent acts, the same figures the export measured; the weights are written back unchanged.
    packed = torch.load(shipped, weights_only=True)
    old = {k: v for k, v in packed["card"].items() if k != "val_actions"}
    old["val_shipped"] = {**old["val_shipped"], "success": -1.0}  # a stale figure, to be replaced
    store.save(shipped, {**packed, "card": old})
    ft.remeasure("oraclemap-occobj", "mjhot train oraclemap-occobj --remeasure (test)", tmp_path / "again.md", shipped)
    again = torch.load(shipped, weights_only=True)
    assert again["state_dict"].keys() == packed["state_dict"].keys()
    assert all(torch.equal(v, packed["state_dict"][k]) for k, v in again["state_dict"].items())
    assert again["card"]["val_shipped"] == record["val_shipped"]
    assert again["card"]["val_actions"] == ft.ARGMAX and again["card"]["val_shipped_actions"] == ft.SAMPLED
    text = (tmp_path / "again.md").read_text()
    assert "the run's rows with the most probable action" in text and "--remeasure (test)" in text
    store.save(shipped, {**again, "card": {**again["card"], "val_houses": ["small 1"]}})
    with pytest.raises(ValueError, match="the val set changed since"):
        ft.remeasure("oraclemap-occobj", "x", None, shipped)

    # The agent's most probable action is SB3's deterministic one, step after step (the LSTM state carried
    # alike); sampled, two agents seeded alike act alike, and a different seed acts otherwise somewhere.
    agent = bl.OracleMapOccObjAgent(checkpoint=str(tmp_path / "checkpoint.zip"), deterministic=True)
    sampled = [bl.OracleMapOccObjAgent(checkpoint=str(tmp_path / "checkpoint.zip"), seed=s) for s in (3, 3, 4)]
    wanted, (argmax, *acted) = _replay(model, tiny, [agent, *sampled], 12)
    assert argmax == wanted
    assert acted[0] == acted[1] and acted[0] != acted[2]
    assert all(0 <= a < 5 for a in acted[2])


def _replay(model, settings, agents: list, steps: int) -> tuple[list[int], list[list[int]]]:
    """The trained ``model``'s most probable actions on the val env for ``steps`` steps (its LSTM state
    carried), and what each of ``agents`` chose from the same time steps."""
    from policies.learned import flat_train as ft

    wanted: list[int] = []
    acted: list[list[int]] = [[] for _ in agents]
    env = ft.make_env(settings, "val_mini", seed=0)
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
        env.close()
    return wanted, acted


# OracleMap (Occ) is slow for CI time: NoMap covers the path by default, OracleMap (Occ+Obj) the privileged maps.
@pytest.mark.parametrize("name", ["nomap", pytest.param("oraclemap-occ", marks=pytest.mark.slow)])
def test_the_other_image_baselines_train_and_reload(tmp_path, name: str) -> None:
    """NoMap and OracleMap (Occ), each trained a rollout from its command: the weights move, and the saved
    checkpoint as its agent takes the trained model's most probable actions."""
    from sb3_contrib import RecurrentPPO

    from policies.learned import flat_train as ft

    tiny = ft.FlatTrainSettings(baseline=name, **{**TINY, "steps": 32})
    assert ft.train(tiny, tmp_path, progress=False)["steps"] == 32
    before = {k: v.clone() for k, v in RecurrentPPO.load(tmp_path / "checkpoint.zip").policy.state_dict().items()}
    assert ft.train(replace(tiny, steps=64), tmp_path, progress=False)["steps_this_run"] == 32
    model = RecurrentPPO.load(tmp_path / "checkpoint.zip", device="cpu")
    assert any(not torch.equal(before[k], v) for k, v in model.policy.state_dict().items())
    cls = {"nomap": bl.NoMapAgent, "oraclemap-occ": bl.OracleMapOccAgent}[name]
    agent = cls(checkpoint=str(tmp_path / "checkpoint.zip"), deterministic=True)
    assert agent.requires_privileged == (name != "nomap")
    wanted, (acted,) = _replay(model, tiny, [agent], 4)
    assert acted == wanted


def test_the_agent_sees_what_the_training_env_gives(tmp_path) -> None:
    """OracleMap (Occ+Obj) as an agent: its observation built from the dm_env time step equals the training
    env's, and it runs through mjhot evaluate from a shipped-format checkpoint."""
    from mjhot.evaluate import evaluate
    from mjhot.tasks.longhot import LongHOTConfig
    from policies.learned import store

    torch.manual_seed(0)
    actor = FlatActor("oraclemap-occobj", k=4, resolution=48, cells=64, lstm_hidden=32)
    kwargs = {"baseline": "oraclemap-occobj", "k": 4, "resolution": 48, "cells": 64, "lstm_hidden": 32}
    path = tmp_path / "occobj.pt"
    store.save(path, store.pack("oraclemap-occobj", actor, kwargs, {"command": "test", "steps": 0}))
    agent = bl.OracleMapOccObjAgent(checkpoint=str(path))
    assert agent.requires_privileged and agent.space["robot/rgb"].shape[-1] == 48
    env = bl.make_baseline_env("oraclemap-occobj", "val_mini", resolution=48, order="sequential", visuals="flat")
    try:
        obs, _ = env.reset()
        for _ in range(3):
            mine = agent.observation(env.unwrapped._last.observation)
            assert set(mine) == set(obs) and all(np.array_equal(mine[k], obs[k]) for k in obs), "observations differ"
            obs, *_ = env.step(agent(env.unwrapped._last))
    finally:
        env.close()
    summary = evaluate(
        "policies.learned.baselines:OracleMapOccObjAgent",
        "val_mini",
        tmp_path / "eval",
        episodes=1,
        agent_kwargs={"checkpoint": str(path)},
        config=LongHOTConfig(max_steps=15, visuals="flat"),
        progress=False,
    )
    assert summary["episodes"] == 1 and summary["mean_steps"] == 15
    with pytest.raises(ValueError, match="trained for K = 4 targets"):
        agent.observation({**env.unwrapped._last.observation, "goal_state": np.zeros(2)})


def test_the_learning_curve_figure_puts_both_baselines_on_one_axis(tmp_path) -> None:
    import cv2

    from policies.learned.cards import write_baselines_curve

    def card(values: list[float]) -> dict:
        return {"val_curve": [{"steps": 1000 * (i + 1), "success": v, "progress": v} for i, v in enumerate(values)]}

    path = tmp_path / "curve.png"
    write_baselines_curve({"nomap": card([0.0, 0.1]), "oraclemap-occobj": card([0.2, 0.6])}, path)
    image = cv2.imread(str(path))
    assert image is not None and image.shape == (360, 640, 3) and image.std() > 1.0
    with pytest.raises(ValueError, match="unknown flat baseline"):
        write_baselines_curve({"oraclemap": card([0.0])}, tmp_path / "bad.png")
