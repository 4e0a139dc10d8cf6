"""`mjhot evaluate`: tables written, a killed run resumes without repeating or losing episodes, and a
user's own agent runs by module path."""

import json
import os
import signal
import subprocess
import sys
import time

import pytest

from mjhot.agents import load_agent_class, registered_agents
from mjhot.evaluate import evaluate
from mjhot.tasks.longhot import LongHOTConfig


class SpinAgent:
    """Turns forever: a user-defined agent loaded as tests.mjhot.test_evaluate:SpinAgent."""

    requires_privileged = False

    def reset(self) -> None:
        pass

    def __call__(self, time_step) -> int:
        return 1


def _run(out, *extra):
    cmd = [sys.executable, "-m", "mjhot.cli", "evaluate", "--dataset", "standard", "--out", str(out), *extra]
    return subprocess.Popen(
        cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env={**os.environ, "MUJOCO_GL": "egl"}
    )


def _rows(out):
    return [json.loads(line) for line in (out / "results.jsonl").read_text().splitlines()]


def test_killed_evaluation_resumes_exactly(tmp_path):
    out = tmp_path / "run"
    proc = _run(out, "--agent", "oracle", "--episodes", "4", "--workers", "1")
    results = out / "results.jsonl"
    deadline = time.time() + 120
    while time.time() < deadline:
        if results.exists() and results.read_text().count("\n") >= 1:
            break
        time.sleep(0.2)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    done_before = len(_rows(out))
    assert 1 <= done_before < 4
    with open(results, "a") as f:
        f.write('{"episode_id": "torn')  # a kill mid-write leaves half a line
    resumed = _run(out, "--agent", "oracle", "--episodes", "4", "--workers", "1")
    _, stderr = resumed.communicate(timeout=300)
    assert resumed.returncode == 0, stderr
    rows = _rows(out)
    ids = [r["episode_id"] for r in rows]
    assert len(ids) == 4 and len(set(ids)) == 4
    clean = tmp_path / "clean"
    fresh = _run(clean, "--agent", "oracle", "--episodes", "4", "--workers", "2")
    fresh.communicate(timeout=300)
    by_id = {r["episode_id"]: r for r in _rows(clean)}
    for r in rows:  # same episodes, same results, whatever the interruption or the number of workers
        for key in ("success", "spl", "steps", "path_length"):
            assert r[key] == by_id[r["episode_id"]][key], (key, r["episode_id"])
    for name in ("summary.md", "summary.csv", "summary.json"):
        assert (out / name).exists()
    assert "%Success" in (out / "summary.md").read_text()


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


def test_unknown_agents_list_the_registered_ones():
    assert "oracle" in registered_agents()
    with pytest.raises(ValueError, match="unknown agent 'nope': registered agents are .*oracle"):
        load_agent_class("nope")
    with pytest.raises(ValueError, match="has no attribute 'Missing'"):
        load_agent_class("tests.mjhot.test_evaluate:Missing")
