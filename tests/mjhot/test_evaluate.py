"""`mjhot evaluate`: tables written, a killed run resumes without repeating or losing episodes (and says
so), every metric can be recomputed from the per-episode JSONL by an independent check, what the
environment fixes reaches the agent, and a user's own agent runs by module path."""

import hashlib
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from mjhot.agents import AgentBase, load_agent_class, registered_agents
from mjhot.episodes.dataset import load_dataset
from mjhot.evaluate import evaluate
from mjhot.tasks.longhot import LongHOTConfig


class SpinAgent(AgentBase):
    """Turns forever: a user-defined agent loaded as tests.mjhot.test_evaluate:SpinAgent."""

    def __call__(self, time_step) -> int:
        return self.require_info().action("TURN_LEFT")


class ConfiguredSpin(SpinAgent):
    """Turns; takes a configuration (what `mjhot evaluate --config FILE.json` passes: the file's content) and
    reads a weights file named by path when it is built, as a checkpointed agent does."""

    def __init__(self, config: dict | str | None = None, weights: str | None = None) -> None:
        self.config = json.loads(Path(config).read_text()) if isinstance(config, str) else dict(config or {})
        self.weights = Path(weights).read_bytes() if weights else b""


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
    # Flat visuals and 120-step episodes (the oracle times out), no fingerprint (the resume guard by behaviour
    # has its own test): the bookkeeping is under test, not the agent.
    short = ("--agent", "oracle", "--episodes", "3", "--max-steps", "120", "--visuals", "flat", "--no-fingerprint")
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
    args = [
        "evaluate",
        "--agent",
        "htp-nearest",
        "--episodes",
        "1",
        "--workers",
        "1",
        "--no-fingerprint",
        "--out",
        str(out),
    ]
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


SPIN = "tests.mjhot.test_evaluate:SpinAgent"
# Cheap episodes: the bookkeeping is under test, not the agent.
QUICK = dict(workers=1, progress=False, config=LongHOTConfig(max_steps=2, visuals="flat"))


def _evaluate(capsys, *args: str):
    """`mjhot evaluate ARGS` in this process: (exit status, stderr)."""
    from mjhot.cli import main

    code = main(["evaluate", *args])
    return code, capsys.readouterr().err


def test_a_resume_is_refused_when_the_config_file_or_a_file_the_agent_read_changed(tmp_path, capsys):
    """run.json keeps the config file's content (not its path) and the SHA-256 of every file the agent read
    when it was built; a rerun into the folder after either changed is refused with the difference named."""
    config, weights, out = tmp_path / "agent.json", tmp_path / "weights.bin", tmp_path / "run"
    config.write_text(json.dumps({"turn": "left"}))
    weights.write_bytes(b"one")
    args = (
        *("--agent", "tests.mjhot.test_evaluate:ConfiguredSpin", "--config", str(config)),
        *("--agent-kwargs", json.dumps({"weights": str(weights)}), "--episodes", "1", "--max-steps", "2"),
        *("--visuals", "flat", "--workers", "1", "--no-fingerprint", "--out", str(out)),
    )
    assert _evaluate(capsys, *args)[0] == 0
    run = json.loads((out / "run.json").read_text())
    assert run["agent_kwargs"]["config"] == {"turn": "left"}  # the content: the path is nowhere
    assert str(config) not in json.dumps(run)
    assert run["agent_files"] == {str(weights.resolve()): hashlib.sha256(b"one").hexdigest()}
    assert _evaluate(capsys, *args)[0] == 0  # the same settings and files: it resumes
    config.write_text(json.dumps({"turn": "right"}))
    code, err = _evaluate(capsys, *args)
    assert code == 2 and "holds a run with other settings" in err
    assert 'agent_kwargs.config.turn: "left" then, "right" now' in err and len(err.splitlines()) == 1
    config.write_text(json.dumps({"turn": "left"}))
    weights.write_bytes(b"two")
    code, err = _evaluate(capsys, *args)
    assert code == 2 and "holds a run whose agent read other files" in err
    assert f"agent_files.{weights.resolve()}: sha256 {hashlib.sha256(b'one').hexdigest()[:12]} then" in err
    weights.write_bytes(b"one")
    assert _evaluate(capsys, *args)[0] == 0


def test_a_resume_is_refused_when_the_agent_behaves_otherwise(tmp_path, monkeypatch):
    """With a fingerprint, made before the episodes, the manifest keeps it: an agent that acts otherwise on the
    probe (a library upgrade the code's identity does not see) cannot add episodes to the run."""
    from mjhot import evaluate as ev

    made = {"probe": "v1: test", "digest": "a" * 16, "actions": ["0000", "11"]}
    monkeypatch.setattr(ev, "behaviour", lambda setting: dict(made))
    summary = evaluate(SPIN, "standard", tmp_path / "r", episodes=1, fingerprint=True, **QUICK)
    assert summary["fingerprint"] == made == json.loads((tmp_path / "r" / "run.json").read_text())["fingerprint"]
    evaluate(SPIN, "standard", tmp_path / "r", episodes=1, fingerprint=True, **QUICK)  # the same: resumes
    made.update(digest="b" * 16, actions=["0010", "11"])
    with pytest.raises(
        ValueError, match=r"behaved otherwise \(fingerprint a{16} then, b{16} now: it acts differently "
    ):
        evaluate(SPIN, "standard", tmp_path / "r", episodes=1, fingerprint=True, **QUICK)


def test_a_damaged_line_keeps_every_valid_row_and_is_moved_aside(tmp_path, capsys):
    from mjhot.evaluate import ROW_KEYS

    out = tmp_path / "r"
    out.mkdir()
    ids = [e.episode_id for e in load_dataset("standard").episodes[:3]]
    first, second, third = (json.dumps({**dict.fromkeys(ROW_KEYS, 0), "episode_id": i, "house": "h"}) for i in ids)
    # A torn row glued to the next one, a second copy of a row, and a row that lacks its metrics, between
    # whole rows: every whole row is kept, in order, and none runs again.
    lines = [first, second[:40] + third, first, '{"episode_id": "x"}', second]
    (out / "results.jsonl").write_text("\n".join(lines) + "\n")
    summary = evaluate(SPIN, "standard", out, episodes=3, **QUICK)
    err = capsys.readouterr().err
    assert _rows(out) == [json.loads(x) for x in (first, third, second)]
    assert summary["episodes"] == 3 and summary["resumed"] is True
    aside = (out / "results.rejected.jsonl").read_text()
    assert aside == second[:40] + "\n" + first + "\n" + '{"episode_id": "x"}\n'
    assert "line 2 is not a whole result row" in err and "line 3 is a second row of episode" in err
    assert "line 4 is not a whole result row" in err and err.count("moved to") == 3


def test_a_second_evaluation_into_the_same_folder_is_refused(tmp_path):
    """One evaluation writes into a folder at a time (the lock is an open file's: another process's, or
    another in this one, as here; a killed holder's goes with it, as the killed-run test shows)."""
    from mjhot.evaluate import run_lock

    out = tmp_path / "r"
    out.mkdir()
    with run_lock(out):
        with pytest.raises(RuntimeError, match=rf"{out} is in use by another evaluation \(pid {os.getpid()} on "):
            evaluate(SPIN, "standard", out, episodes=1, **QUICK)
    assert not (out / "results.jsonl").exists() and not (out / "run.json").exists()
    with run_lock(out):  # free again
        pass


def test_video_counts_below_zero_are_refused(tmp_path):
    from mjhot.cli import build_parser

    with pytest.raises(ValueError, match="--video takes the number of episodes to film, 0 or more; got -1"):
        evaluate(SPIN, "standard", tmp_path / "r", episodes=2, video=-1, **QUICK)
    with pytest.raises(SystemExit):
        build_parser().parse_args(["evaluate", "--video", "-1"])


TIMING = ("wall_s", "steps_per_s", "finished_at")


@pytest.mark.slow
@pytest.mark.timeout(600)
def test_an_evaluation_killed_at_random_moments_ends_with_a_clean_runs_rows(tmp_path):
    """The process backend (2 workers) killed at random moments, 22 times -- while it starts, or just after
    it wrote a row; the driver alone or with its workers -- and now and then a second invocation started
    beside a running one: the rows it ends with are a clean run's, none lost, none doubled, and each second
    invocation was refused. One house of 100 short episodes: a round's kill leaves most of them to the next."""
    import random

    from mjhot.episodes.dataset import generate_dataset

    data = generate_dataset("soak", "test", "default", ["small"], houses=1, per_house=100, k=1, progress=False)
    data.save(tmp_path / "soak.json.gz")
    args = (
        *("--dataset", str(tmp_path / "soak.json.gz"), "--agent", SPIN, "--max-steps", "40", "--visuals", "flat"),
        *("--width", "64", "--height", "64", "--workers", "2", "--no-fingerprint"),
    )

    def start(out: Path) -> subprocess.Popen:
        return subprocess.Popen(
            [sys.executable, "-m", "mjhot.cli", "evaluate", "--out", str(out), *args],
            stdout=subprocess.DEVNULL,
            stderr=subprocess.PIPE,
            text=True,
            start_new_session=True,  # its own process group: the workers can be killed with it
            env={**os.environ, "MUJOCO_GL": "egl"},
        )

    clean = start(tmp_path / "clean")
    _, err = clean.communicate(timeout=300)
    assert clean.returncode == 0, err
    expected = {r["episode_id"]: {k: v for k, v in r.items() if k not in TIMING} for r in _rows(tmp_path / "clean")}
    out, rng, kills = tmp_path / "killed", random.Random(0), 0
    for round_ in range(22):
        before = len(_whole_rows(out))
        proc = start(out)
        if round_ % 7 == 6:  # a second invocation while this one holds the folder (frozen, so it cannot end)
            _wait_for(lambda p=proc: f"pid {p.pid} " in _text(out / "run.lock"), proc, 30)
            if proc.poll() is None:
                os.kill(proc.pid, signal.SIGSTOP)
            second = start(out)
            _, err = second.communicate(timeout=120)
            assert second.returncode == 2 and "is in use by another evaluation" in err, err
        elif round_ % 2:
            time.sleep(rng.uniform(0.2, 5.0))  # while it starts: imports, manifest, workers, the house
        else:
            _wait_for(lambda n=before: len(_whole_rows(out)) > n, proc, 60)  # while it writes rows
            time.sleep(rng.uniform(0.0, 0.2))
        if proc.poll() is None:
            kills += 1
            # The driver alone (its workers see it gone and exit), or its whole process group.
            os.kill(proc.pid, signal.SIGKILL) if rng.random() < 0.5 else os.killpg(proc.pid, signal.SIGKILL)
        proc.communicate()
        ids = [r["episode_id"] for r in _whole_rows(out)]
        assert len(ids) == len(set(ids)), round_
    assert kills >= 20
    last = start(out)
    _, err = last.communicate(timeout=300)
    assert last.returncode == 0, err
    rows = _rows(out)
    assert len(rows) == len(expected) and {r["episode_id"] for r in rows} == set(expected)
    for r in rows:
        assert {k: v for k, v in r.items() if k not in TIMING} == expected[r["episode_id"]]
    assert not [line for line in _text(out / "results.rejected.jsonl").splitlines() if _whole(line)]
    summary = json.loads((out / "summary.json").read_text())
    assert summary["episodes"] == len(expected) and summary["resumed"] is True


def _wait_for(condition, proc: subprocess.Popen, timeout_s: float) -> None:
    deadline = time.time() + timeout_s
    while time.time() < deadline and proc.poll() is None and not condition():
        time.sleep(0.02)


def _text(path: Path) -> str:
    try:
        return path.read_text()
    except FileNotFoundError:
        return ""


def _whole(line: str) -> bool:
    try:
        return "success" in json.loads(line)
    except json.JSONDecodeError:
        return False


def _whole_rows(out: Path) -> list[dict]:
    """The whole rows of a run folder's results so far (a killed writer may have torn the last line)."""
    return [json.loads(line) for line in _text(out / "results.jsonl").splitlines() if _whole(line)]
