"""The flat baselines as agents (`policies.learned.baselines.flat`): an agent sees what the training env gives and
runs through mjhot evaluate from a shipped-format checkpoint; the learning-curve figure of the results."""

import numpy as np
import pytest
import torch

from policies.learned import store
from policies.learned.baselines import flat as bl
from policies.learned.networks.actors import FlatActor


def test_the_agent_sees_what_the_training_env_gives(tmp_path) -> None:
    """OracleMap (Occ+Obj) as an agent: its observation built from the dm_env time step equals the training
    env's, and it runs through mjhot evaluate from a shipped-format checkpoint."""
    from mjhot.evaluate import evaluate
    from mjhot.tasks.longhot import LongHOTConfig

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
        "policies.learned.baselines.flat:OracleMapOccObjAgent",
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
