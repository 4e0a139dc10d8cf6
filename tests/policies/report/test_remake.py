"""mjhot report --remake: a block's JSONs made again from what they record."""

from __future__ import annotations

import json
from dataclasses import asdict

import pytest

from mjhot.episodes.dataset import load_dataset
from mjhot.tasks.longhot import LongHOTConfig
from policies.report import remake


def test_a_summary_is_remade_from_its_setting(tmp_path, monkeypatch) -> None:
    """An evaluation summary is run again with the setting it records (here a 4-step episode of a spinning
    agent) and replaced by the new summary, which names the remake as its command."""
    # What an evaluation summary records, as `mjhot evaluate` writes it (the remake reads nothing else).
    made = {
        "agent": "tests.policies.report.test_check:Spin",
        "dataset": "standard",
        "command": "mjhot evaluate --agent tests.policies.report.test_check:Spin --episodes 1 --stride 1",
        "episode_ids": [load_dataset("standard").episodes[0].episode_id],
    }
    made["setting"] = {"agent": made["agent"], "agent_kwargs": {}, "config": asdict(LongHOTConfig(max_steps=4))}
    path = tmp_path / "result.json"
    path.write_text(json.dumps(made))
    monkeypatch.setattr(remake, "ROOT", tmp_path)
    step = remake._summary_step(path, made, workers=1, command="mjhot report --remake demo --run")
    assert "one in 1" in step.what and "runs/remake/result" in step.what
    step.run()
    again = json.loads(path.read_text())
    assert again["command"] == "mjhot report --remake demo --run"
    assert again["fingerprint"]["actions"] == ["1" * 4]  # the probe cut at the task's 4 steps
    assert again["setting"]["config"] == made["setting"]["config"] and again["setting"]["agent"] == made["agent"]
    assert again["episode_ids"] == made["episode_ids"] and again["per_episode"]["steps"] == [4]


def test_the_plan_names_each_json_and_what_needs_a_hand() -> None:
    steps, by_hand = remake.plan("world")
    assert [s.what for s in steps] == ["world.json: mjhot bench world --out docs/bench/world.json"]
    steps, by_hand = remake.plan("htp")
    assert steps and not by_hand and all("htp" in s.what for s in steps)
    with pytest.raises(ValueError, match="no block 'nope'"):
        remake.plan("nope")
    with pytest.raises(ValueError, match="are not JSONs of block htp"):
        remake.plan("htp", only=["oracle_standard.json"])
