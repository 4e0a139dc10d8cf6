"""`mjhot diagnose RUN`: the ledger of an HTP episode accounts for every step and orders what happened to each
object; a failure gets the first cause the task met; the command reruns a run's episodes as recorded."""

from __future__ import annotations

import json
from collections import Counter

import pytest

from mjhot.cli import main
from mjhot.evaluate import evaluate
from mjhot.rollout import EpisodeWorker, Setting, play
from mjhot.tasks.longhot import LongHOTConfig
from policies.htp.diagnose import CAUSES, PHASES, StepLedger, summarise


@pytest.mark.slow  # CI time: the command's test below plays an episode through the ledger by default
def test_a_solved_episode_is_accounted_for_step_by_step() -> None:
    worker = EpisodeWorker("standard", Setting("htp", config={"visuals": "flat"}))
    try:
        episode = worker.dataset.episodes[0]
        env = worker.env_for(episode)
        ledger = StepLedger(worker.agent, env)
        steps = play(env, worker.agent, episode, observer=ledger)
        metrics = env.task.episode_metrics().as_dict()
    finally:
        worker.close()
    row = ledger.row(metrics)
    assert metrics["success"] and row["cause"] is None and row["steps"] == steps
    assert sum(row["phases"].values()) == steps and set(row["phases"]) == set(PHASES)
    assert row["phases"]["scan"] == worker.agent.full_turn - 1  # the initial look around
    assert row["phases"]["explore"] > 0 and row["phases"]["approach"] > 0
    assert row["phases"]["act"] == sum(row["acts"].values()) >= episode.k + 1  # K pickups and a drop at least
    assert row["acts_done"]["PICKUP"] >= episode.k and row["acts_done"]["DROP"] >= 1
    assert 0 < row["travelled_m"] and row["frontier_goals"] >= 1
    first = row["first"]
    for obj in range(episode.k):  # every target seen, registered, picked and delivered, in that order
        assert None not in (first["seen"][obj], first["registered"][obj], first["picked"][obj])
        assert first["registered"][obj] <= first["picked"][obj] < first["delivered"][obj] <= steps
        assert first["seen"][obj] <= first["picked"][obj]
        if first["registered"][obj] >= first["seen"][obj]:  # registered once in view: where it is
            assert row["misplaced_m"][obj] is not None and row["misplaced_m"][obj] < 1.5
    # Registered before any close view (this episode's target 2, taken for a distractor of its hue 8.6 m away):
    assert any(first["registered"][o] < first["seen"][o] and row["misplaced_m"][o] > 2.0 for o in range(episode.k))


def _ledger(seen, registered, delivered, off=(0.5, 0.5, 0.5, 0.5)) -> StepLedger:
    ledger = StepLedger(agent=None, env=None)
    ledger.first = {"seen": seen, "registered": registered, "picked": [None] * 4, "delivered": delivered}
    ledger.misplaced_m = [o if r is not None else None for o, r in zip(off, registered, strict=True)]
    return ledger


@pytest.mark.parametrize(
    ("seen", "registered", "off", "cause"),
    [
        ([1, None, 3, 4], [2, None, 4, 5], 0.5, CAUSES[0]),  # target 1 never in view nor discovered
        ([1, None, 3, 4], [2, 3, 4, 5], 3.0, CAUSES[1]),  # discovered from afar, 3 m from where it is
        ([1, 2, 3, 4], [2, None, 4, 5], 0.5, CAUSES[2]),  # in view, never discovered
        ([1, 2, 3, 4], [2, 3, 4, 5], 0.5, CAUSES[3]),  # discovered, not delivered
        ([1, None, 3, 4], [2, 3, 4, 5], 0.5, CAUSES[3]),  # discovered from afar at the right place
        ([1, 2, 3, 4], [2, 3, 4, 5], 3.0, CAUSES[3]),  # misplaced at first, but seen up close
    ],
)
def test_a_failure_gets_the_first_cause_the_task_met(seen, registered, off, cause) -> None:
    # K = 2: targets 0 and 1, the container (2) and the goal (3); target 0 delivered, target 1 not.
    row = _ledger(seen, registered, [9, None, None, None], (0.5, off, 0.5, 0.5)).row({"success": False, "steps": 10})
    assert row["cause"] == cause
    # What an object delivered already did not need does not count: target 1 delivered too, only the
    # episode's end is missing (the time ran out on the way back, say).
    late = _ledger([1, 2, 3, 4], [2, 3, 4, 5], [9, 9, None, None]).row({"success": False, "steps": 10})
    assert late["cause"] == CAUSES[3]
    assert _ledger(seen, registered, [9, None, None, None]).row({"success": True, "steps": 10})["cause"] is None


def test_the_command_reruns_a_runs_episodes_as_recorded(tmp_path) -> None:
    run = tmp_path / "run"
    # 40 steps: HTP fails (flat visuals: faster).
    evaluate("htp", "standard", run, episodes=1, progress=False, config=LongHOTConfig(max_steps=40, visuals="flat"))
    assert main(["diagnose", str(run)]) == 0
    report = json.loads((run / "diagnosis.json").read_text())
    assert report["command"] == f"mjhot diagnose {run}" and report["episodes"] == report["diagnosed"] == 1
    assert all(r["repeated"] and r["steps"] == 40 and r["cause"] in CAUSES for r in report["rows"])
    failed = report["summary"]["failed"]
    assert failed["episodes"] == 1 and sum(failed["phase_share"].values()) == pytest.approx(1.0, abs=0.01)
    assert sum(report["summary"]["causes"].values()) == 1
    assert Counter(r["cause"] for r in report["rows"]) == Counter(
        {c: n for c, n in report["summary"]["causes"].items() if n}
    )
    assert summarise(report["rows"])["causes"] == report["summary"]["causes"]


def test_a_run_of_another_agent_is_refused(tmp_path, capsys) -> None:
    (tmp_path / "run.json").write_text(json.dumps({"agent": "oracle"}))
    (tmp_path / "results.jsonl").write_text("")
    assert main(["diagnose", str(tmp_path)]) == 2
    assert "reads HTP's phases" in capsys.readouterr().err
