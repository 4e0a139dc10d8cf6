"""`mjhot evaluate`: tables written, a killed run resumes without repeating or losing episodes (and says
so), every metric can be recomputed from the per-episode JSONL by an independent check, what the
environment fixes reaches the agent, and a user's own agent runs by module path."""

import json
import os
import signal
import subprocess
import sys
import time

import pytest

from mjhot.agents import AgentBase, load_agent_class, registered_agents
from mjhot.episodes.dataset import load_dataset
from mjhot.evaluate import evaluate
from mjhot.tasks.longhot import LongHOTConfig


class SpinAgent(AgentBase):
    """Turns forever: a user-defined agent loaded as tests.mjhot.test_evaluate:SpinAgent."""

    def __call__(self, time_step) -> int:
        return self.require_info().action("TURN_LEFT")


class NotAnAgent:
    """An action per step but no reset between episodes."""

    def __call__(self, time_step) -> int:
        return 1


class BarePolicy:
    """The least an agent is: __call__ and reset (the harness gives it the contract's defaults)."""

    def reset(self) -> None:
        self.calls = 0

    def __call__(self, time_step) -> int:
        return 2


def _recompute(out) -> subprocess.CompletedProcess:
    """The independent check (`mjhot.recompute`: no mjhot import) on a run's JSONL, against its summary."""
    return subprocess.run(
        [sys.executable, "-m", "mjhot.cli", "recompute", str(out), "--check"], capture_output=True, text=True
    )


def _run(out, *extra):
    cmd = [sys.executable, "-m", "mjhot.cli", "evaluate", "--dataset", "standard", "--out", str(out), *extra]
    return subprocess.Popen(
        cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env={**os.environ, "MUJOCO_GL": "egl"}
    )


def _rows(out):
    return [json.loads(line) for line in (out / "results.jsonl").read_text().splitlines()]


def test_killed_evaluation_resumes_exactly(tmp_path):
    out = tmp_path / "run"
    # Flat visuals and 120-step episodes (the oracle times out): the bookkeeping is under test, not the agent.
    short = ("--agent", "oracle", "--episodes", "3", "--max-steps", "120", "--visuals", "flat")
    proc = _run(out, *short, "--workers", "1")
    results = out / "results.jsonl"
    deadline = time.time() + 120
    while time.time() < deadline:
        if results.exists() and results.read_text().count("\n") >= 1:
            break
        time.sleep(0.2)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    done_before = len(_rows(out))
    assert 1 <= done_before < 3
    with open(results, "a") as f:
        f.write('{"episode_id": "torn')  # a kill mid-write leaves half a line
    resumed = _run(out, *short, "--workers", "1")
    _, stderr = resumed.communicate(timeout=300)
    assert resumed.returncode == 0, stderr
    rows = _rows(out)
    ids = [r["episode_id"] for r in rows]
    assert len(ids) == 3 and len(set(ids)) == 3
    clean = tmp_path / "clean"
    fresh = _run(clean, *short, "--workers", "2")
    fresh.communicate(timeout=300)
    by_id = {r["episode_id"]: r for r in _rows(clean)}
    for r in rows:  # same episodes, same results, whatever the interruption or the number of workers
        for key in ("success", "spl", "steps", "path_length"):
            assert r[key] == by_id[r["episode_id"]][key], (key, r["episode_id"])
    for name in ("summary.md", "summary.csv", "summary.json"):
        assert (out / name).exists()
    assert "%Success" in (out / "summary.md").read_text()
    summary, fresh_summary = (json.loads((d / "summary.json").read_text()) for d in (out, clean))
    assert summary["resumed"] is True and fresh_summary["resumed"] is False
    assert [r["finished_at"] for r in rows] == sorted(r["finished_at"] for r in rows)  # written as they finished
    assert (summary["first_episode_at"], summary["last_episode_at"]) == (
        rows[0]["finished_at"],
        rows[-1]["finished_at"],
    )
    assert summary["episode_ids"] == [f"{r}" for r in summary["episode_ids"]] and len(summary["episode_ids"]) == 3
    assert {"commit", "dirty"} <= set(summary)
    for run in (out, clean):
        done = _recompute(run)
        assert done.returncode == 0, done.stderr


def test_user_agent_by_module_path_and_settings_guard(tmp_path):
    summary = evaluate(
        "tests.mjhot.test_evaluate:SpinAgent",
        "standard",
        tmp_path / "spin",
        episodes=2,
        workers=1,
        progress=False,
        config=LongHOTConfig(max_steps=20),
    )
    assert summary["%Success"] == 0.0 and summary["episodes"] == 2 and summary["mean_steps"] == 20
    with pytest.raises(ValueError, match="holds a run with other settings"):
        evaluate("oracle", "standard", tmp_path / "spin", episodes=2, progress=False)
    run = json.loads((tmp_path / "spin" / "run.json").read_text())
    (tmp_path / "spin" / "run.json").write_text(json.dumps({**run, "code_id": "0" * 16}))
    with pytest.raises(ValueError, match="holds a run made by other code"):
        evaluate(
            "tests.mjhot.test_evaluate:SpinAgent",
            "standard",
            tmp_path / "spin",
            episodes=2,
            progress=False,
            config=LongHOTConfig(max_steps=20),
        )
    with pytest.raises(TypeError, match=r"NotAnAgent is not an agent .*lacks \['reset'\].*AgentBase"):
        evaluate("tests.mjhot.test_evaluate:NotAnAgent", "standard", tmp_path / "bad", episodes=1, progress=False)
    bare = evaluate(
        "tests.mjhot.test_evaluate:BarePolicy",
        "standard",
        tmp_path / "bare",
        episodes=1,
        workers=1,
        progress=False,
        config=LongHOTConfig(max_steps=5),
    )
    assert bare["episodes"] == 1 and bare["mean_steps"] == 5


@pytest.mark.slow  # the killed-run test recomputes its metrics in the default run
def test_metrics_recompute_from_the_jsonl_on_partial_episodes(tmp_path):
    """Short episodes leave targets picked but not delivered, carried part of the way: every metric varies."""
    out = tmp_path / "short"
    evaluate("oracle", "standard", out, episodes=6, workers=1, progress=False, config=LongHOTConfig(max_steps=150))
    rows = _rows(out)
    assert {len(r["target_picked"]) for r in rows} == {4}
    assert any(0 < r["energy"] < 1 for r in rows) and any(0 < r["picked"] < 1 for r in rows)
    done = _recompute(out)
    assert done.returncode == 0, done.stderr
    # The check can fail: a row edited after the fact no longer matches its summary.
    rows[0]["target_delivered"] = [not v for v in rows[0]["target_delivered"]]
    (out / "results.jsonl").write_text("".join(json.dumps(r) + "\n" for r in rows))
    assert _recompute(out).returncode == 1


def test_the_environment_settings_reach_the_agent(tmp_path):
    """--max-steps and the camera change the environment; HTP's own step budget and its map's camera follow."""
    from mjhot import evaluate as ev
    from mjhot.cli import main

    out = tmp_path / "htp"
    args = ["evaluate", "--agent", "htp-nearest", "--episodes", "1", "--workers", "1", "--out", str(out)]
    assert main([*args, "--max-steps", "150", "--width", "128", "--height", "128"]) == 0
    agent = ev._WORKER["worker"].agent
    env_info = ev._WORKER["worker"].env.task.env_info()
    assert env_info.max_steps == 150 and (env_info.camera.width, env_info.camera.height) == (128, 128)
    assert agent.info == env_info
    assert agent.knowledge(agent.ctx).steps_left == 150 - agent.ctx.t  # HTP plans its time with the env's T
    assert agent.map.camera == env_info.camera and agent.segmenter.camera == env_info.camera
    assert _rows(out)[0]["steps"] <= 150
    run = json.loads((out / "run.json").read_text())
    assert run["config"]["max_steps"] == 150 and run["camera"] == {"width": 128, "height": 128}


def test_the_sensor_preset_is_recorded_reaches_the_agent_and_guards_a_resume(tmp_path):
    from mjhot import evaluate as ev
    from mjhot.cli import build_parser
    from mjhot.robot.noise import SENSOR_PRESETS

    out = tmp_path / "noisy"
    spin = dict(episodes=1, workers=1, progress=False, config=LongHOTConfig(max_steps=8))
    summary = evaluate("tests.mjhot.test_evaluate:SpinAgent", "standard", out, sensors="noisy", **spin)
    noisy = SENSOR_PRESETS["noisy"].as_dict()
    assert summary["sensors"] == noisy and json.loads((out / "summary.json").read_text())["sensors"] == noisy
    assert json.loads((out / "run.json").read_text())["sensors"] == noisy
    assert _rows(out)[0]["sensors"] == "noisy" and "sensors noisy" in summary["title"]
    assert ev._WORKER["worker"].agent.info.sensors == "noisy" == ev._WORKER["worker"].env.task.robot.sensors.name
    with pytest.raises(ValueError, match="holds a run with other settings"):
        evaluate("tests.mjhot.test_evaluate:SpinAgent", "standard", out, **spin)  # paper now
    with pytest.raises(ValueError, match="unknown sensor preset 'bogus': known presets are noisy, paper"):
        evaluate("tests.mjhot.test_evaluate:SpinAgent", "standard", tmp_path / "bogus", sensors="bogus", **spin)
    paper = evaluate("tests.mjhot.test_evaluate:SpinAgent", "standard", tmp_path / "paper", **spin)
    assert paper["sensors"] == SENSOR_PRESETS["paper"].as_dict() and "sensors" not in paper["title"]
    parser = build_parser()
    assert parser.parse_args(["evaluate"]).sensors == "paper"
    assert parser.parse_args(["evaluate", "--sensors", "noisy"]).sensors == "noisy"
    with pytest.raises(SystemExit):
        parser.parse_args(["evaluate", "--sensors", "bogus"])


def test_unknown_agents_list_the_registered_ones():
    assert "oracle" in registered_agents()
    with pytest.raises(ValueError, match="unknown agent 'nope': registered agents are .*oracle"):
        load_agent_class("nope")
    with pytest.raises(ValueError, match="has no attribute 'Missing'"):
        load_agent_class("tests.mjhot.test_evaluate:Missing")


def test_a_noisy_episode_repeats_itself_whatever_ran_before_it():
    """The environment's randomness (sensor noise) is seeded from the episode id, like the agent's: an
    episode run after another in the same worker is the same episode as run first."""
    import dataclasses

    from mjhot import evaluate as ev
    from mjhot.robot.noise import SENSOR_PRESETS

    cfg = dataclasses.asdict(LongHOTConfig(max_steps=40, privileged=True))
    ev._init_worker("standard", "oracle", {}, cfg, None, SENSOR_PRESETS["noisy"].as_dict())
    timing = {"seconds", "finished_at", "wall_s", "steps_per_s"}

    def row(i):
        r = ev.run_episode(i)
        return {k: v for k, v in r.items() if k not in timing}, ev._WORKER["worker"].env.task.robot.odometry.pose

    first, pose_first = row(1)
    row(0)
    again, pose_again = row(1)
    assert first == again and pose_first == pose_again
    assert first["path_length"] > 0


def test_the_visuals_reach_the_env_the_agent_and_the_title(tmp_path):
    from mjhot import evaluate as ev
    from mjhot.cli import build_parser

    spin = dict(episodes=1, workers=1, progress=False, config=LongHOTConfig(max_steps=4, visuals="realistic"))
    summary = evaluate("tests.mjhot.test_evaluate:SpinAgent", "standard", tmp_path / "r", **spin)
    assert summary["config"]["visuals"] == "realistic" and "realistic visuals" in summary["title"]
    worker = ev._WORKER["worker"]
    assert worker.env.task.visuals == "realistic" and worker.agent.info.visuals == "realistic"
    parser = build_parser()
    assert parser.parse_args(["evaluate", "--visuals", "realistic"]).visuals == "realistic"
    assert parser.parse_args(["evaluate"]).visuals is None  # LongHOTConfig holds the default


@pytest.mark.slow  # for time: the killed-run test checks resuming in the default run
def test_a_stride_samples_every_house_and_resumes_only_with_the_same_stride(tmp_path):
    spin = dict(workers=1, progress=False, config=LongHOTConfig(max_steps=2, visuals="flat"))
    summary = evaluate(
        "tests.mjhot.test_evaluate:SpinAgent", "standard", tmp_path / "r", episodes=30, stride=10, **spin
    )
    ds = load_dataset("standard")
    assert summary["episode_ids"] == [ds.episodes[i].episode_id for i in (0, 10, 20)]
    assert "3 episodes, one in 10" in summary["title"]
    with pytest.raises(ValueError, match="other settings"):
        evaluate("tests.mjhot.test_evaluate:SpinAgent", "standard", tmp_path / "r", episodes=30, stride=5, **spin)
    with pytest.raises(ValueError, match="--stride must be a positive integer"):
        evaluate("tests.mjhot.test_evaluate:SpinAgent", "standard", tmp_path / "s", stride=0, **spin)
