"""The `mjhot` command line: one real process (a clean environment, files written), and the error messages
of bad arguments, checked in-process (a process start is seconds of imports)."""

import json
import subprocess
import sys
from types import SimpleNamespace

import pytest

from mjhot.cli import main


def _mjhot(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "mjhot.cli", *args],
        capture_output=True,
        text=True,
        env={"MUJOCO_GL": "egl", "PATH": "/usr/bin:/bin"},
    )


def _main(capsys, *args: str) -> SimpleNamespace:
    """`mjhot ARGS` in this process: the exit status and what it printed."""
    try:
        code = main(list(args))
    except SystemExit as e:  # argparse's usage errors
        code = e.code
    printed = capsys.readouterr()
    return SimpleNamespace(returncode=code, stdout=printed.out, stderr=printed.err)


def test_house_command_prints_a_summary_and_saves_files(tmp_path):
    out = _mjhot("house", "--seed", "3", "--size", "small", "--out", str(tmp_path))
    assert out.returncode == 0, out.stderr
    summary = json.loads(out.stdout)
    assert summary["seed"] == 3 and summary["size"] == "small"
    assert (tmp_path / "house_small_3.xml").stat().st_size > 1000
    assert (tmp_path / "house_small_3_map.png").stat().st_size > 1000


def test_bad_arguments_name_the_accepted_values(capsys):
    out = _main(capsys, "house", "--size", "huge")
    assert out.returncode == 2 and "invalid choice: 'huge'" in out.stderr and "large" in out.stderr
    out = _main(capsys, "render", "--seed", "x")
    assert out.returncode == 2 and "seed must be a non-negative integer" in out.stderr
    out = _main(capsys, "render", "--width", "0")
    assert out.returncode == 2 and "positive integer" in out.stderr


def test_evaluate_agent_configuration_errors_are_named(tmp_path, capsys):
    out = _main(
        capsys, "evaluate", "--agent", "htp", "--config", str(tmp_path / "missing.json"), "--out", str(tmp_path)
    )
    assert out.returncode != 0 and "missing.json: no such file" in out.stderr
    out = _main(capsys, "evaluate", "--agent", "htp", "--config", "gcn_frontier", "--out", str(tmp_path))
    assert out.returncode != 0 and "unknown HTP preset 'gcn_frontier'" in out.stderr and "no_graph" in out.stderr
    out = _main(capsys, "evaluate", "--agent", "oracle", "--agent-kwargs", '{"speed": 2}', "--out", str(tmp_path))
    assert out.returncode != 0 and "unknown navigation options ['speed']" in out.stderr


def test_bench_agent_choices_are_checked(capsys):
    out = _main(capsys, "bench", "planners", "--agent", "htp-cnn")
    assert out.returncode != 0 and "benchmark 'planners' takes no --agent" in out.stderr
    out = _main(capsys, "bench", "world", "--agent", "htp-cnn")
    assert out.returncode != 0 and "benchmark 'world' takes no --agent" in out.stderr
    out = _main(capsys, "bench", "htp", "--agent", "oracle")
    assert out.returncode != 0 and "'oracle' is not one: choose from" in out.stderr and "htp-gcn" in out.stderr


def test_user_errors_are_one_line_naming_them(tmp_path, capsys, monkeypatch):
    """OSError, KeyError and RuntimeError (besides ValueError and TypeError) end in one line and exit 2;
    MJHOT_DEBUG=1 shows the traceback, for an error that is mjhot's own bug."""
    monkeypatch.delenv("MJHOT_DEBUG", raising=False)
    blocker = tmp_path / "a_file"
    blocker.write_text("")
    out = _main(capsys, "evaluate", "--agent", "oracle", "--episodes", "1", "--out", str(blocker / "run"))
    assert out.returncode == 2 and out.stderr.startswith("mjhot evaluate: error: ") and str(blocker) in out.stderr
    assert len(out.stderr.splitlines()) == 1
    out = _main(capsys, "evaluate", "--agent", "htp", "--agent-kwargs", '{"t_p": "30"}', "--out", str(tmp_path))
    assert out.returncode == 2 and "HTP config 't_p' must be an integer, got '30' (str)" in out.stderr
    out = _main(capsys, "evaluate", "--agent", "htp", "--agent-kwargs", "{t_p: 30}", "--out", str(tmp_path))
    assert out.returncode == 2 and "--agent-kwargs is not JSON (Expecting property name" in out.stderr
    bad = tmp_path / "bad.json"
    bad.write_text("[1, 2]")
    out = _main(capsys, "evaluate", "--agent", "htp", "--config", str(bad), "--out", str(tmp_path))
    assert out.returncode == 2 and "expected a JSON object of the agent's settings, got list" in out.stderr
    import mjhot.evaluate

    for error, shown in [
        (KeyError("success"), "error: missing key 'success' (set MJHOT_DEBUG=1"),
        (
            RuntimeError("the renderer cannot start:\nno EGL display"),
            "error: the renderer cannot start: no EGL display",
        ),
        (PermissionError(13, "Permission denied", "/x/run.json"), "error: /x/run.json: Permission denied"),
    ]:

        def fail(*args, error=error, **kwargs):
            raise error

        monkeypatch.setattr(mjhot.evaluate, "evaluate", fail)
        out = _main(capsys, "evaluate", "--out", str(tmp_path))
        assert out.returncode == 2 and shown in out.stderr and len(out.stderr.splitlines()) == 1, out.stderr
        monkeypatch.setenv("MJHOT_DEBUG", "1")
        with pytest.raises(type(error)):
            main(["evaluate", "--out", str(tmp_path)])
        monkeypatch.delenv("MJHOT_DEBUG")
