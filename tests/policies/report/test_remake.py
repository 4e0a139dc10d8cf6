"""mjhot report --remake: a block's JSONs made again from what they record."""

from __future__ import annotations

import json

import pytest

from mjhot.evaluate import evaluate
from mjhot.tasks.longhot import LongHOTConfig
from policies.report import remake


def test_a_summary_is_remade_from_its_setting(tmp_path, monkeypatch) -> None:
    """An evaluation summary is run again with the setting it records (here a 4-step episode of a spinning
    agent) and replaced by the new summary, which names the remake as its command."""
    made = evaluate(
        "tests.policies.report.test_check:Spin",
        "standard",
        tmp_path / "first",
        episodes=1,
        progress=False,
        config=LongHOTConfig(max_steps=4),
        command="mjhot evaluate --agent tests.policies.report.test_check:Spin --episodes 1 --stride 1",
    )
    made["setting"] = {"agent": made["agent"], "agent_kwargs": {}, "config": made["config"], "sensors": made["sensors"]}
    path = tmp_path / "result.json"
    path.write_text(json.dumps(made))
    monkeypatch.setattr(remake, "ROOT", tmp_path)
    step = remake._summary_step(path, made, workers=1, command="mjhot report --remake demo --run")
    assert "one in 1" in step.what and "runs/remake/result" in step.what
    step.run()
    again = json.loads(path.read_text())
    assert again["command"] == "mjhot report --remake demo --run"
    assert again["fingerprint"]["actions"] == ["1" * 4]  # the probe cut at the task's 4 steps
    assert again["setting"] == {**made["setting"], "camera": {}}
    assert again["episode_ids"] == made["episode_ids"] and again["per_episode"] == made["per_episode"]


def test_the_plan_names_each_json_and_what_needs_a_hand() -> None:
    steps, by_hand = remake.plan("world")
    assert [s.what for s in steps] == ["world.json: mjhot bench world --out docs/bench/world.json"]
    steps, by_hand = remake.plan("htp")
    assert steps and not by_hand and all("htp" in s.what for s in steps)
    with pytest.raises(ValueError, match="no block 'nope'"):
        remake.plan("nope")
    with pytest.raises(ValueError, match="are not JSONs of block htp"):
        remake.plan("htp", only=["oracle_standard.json"])
