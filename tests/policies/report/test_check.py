"""mjhot report --check: the pages' blocks are what their JSONs render to, and every agent result is still
what its agent does (behaviour fingerprints); cards name the shipped checkpoints; benchmarks never go stale."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from policies.report import check as ck
from policies.report.pages import BLOCKS, PAGES, Block
from policies.report.provenance import ROOT

ORACLE = ROOT / "policies" / "oracle.py"
# A one-line change of what the oracle does: its first action of every episode becomes a turn.
ORACLE_LINE = "        return int(action)\n"
ORACLE_CHANGED = "        return int(action) if self._t > 1 else 1\n"


def _texts(root: Path = ROOT) -> dict[str, str]:
    return {page: (root / page).read_text() for page in PAGES}


def test_every_block_is_current() -> None:
    """What CI checks: every block of the README and docs/results.md renders from its JSONs and every agent
    it shows acts on the probe as it did when its result was made (about a minute of CPU)."""
    problems = ck.check(_texts())
    assert not problems, "\n".join(problems)


def _block(tmp_path: Path, kind: str, payload: dict, text: str = "| table |") -> tuple[Block, dict[str, str]]:
    src = tmp_path / "result.json"
    src.write_text(json.dumps(payload))
    block = Block("demo", "README.md", kind, lambda: [src], lambda: text)
    return block, {"README.md": "<!-- figures:demo -->\n| table |\n<!-- /figures:demo -->\n"}


def test_a_block_typed_by_hand_a_result_without_fingerprint_and_a_stale_card_are_named(tmp_path) -> None:
    block, pages = _block(tmp_path, "benchmark", {"commit": "0" * 40, "when": "long ago"})
    assert ck.check(pages, [block]) == []  # a benchmark of any commit is never stale
    typed = {"README.md": pages["README.md"].replace("| table |", "| typed by hand |")}
    assert "differs from what its JSONs render to" in ck.check(typed, [block])[0]
    empty = {"README.md": "<!-- figures:demo -->\n<!-- /figures:demo -->\n"}  # a block not rendered yet
    assert "differs" in ck.check(empty, [block])[0]
    assert "has no <!-- figures:demo --> block" in ck.check({"README.md": ""}, [block])[0]
    block, pages = _block(tmp_path, "results", {"agent": "oracle", "command": "mjhot evaluate --agent oracle"})
    (problem,) = ck.check(pages, [block])
    assert "records no agent setting and behaviour fingerprint (it was made by `mjhot evaluate --agent" in problem
    assert problem.endswith("remake it: mjhot report --remake demo --json result.json --run")
    card = {"module": "closeness", "checkpoint": "closeness.pt", "checkpoint_sha": "0123456789abcdef"}
    block, pages = _block(tmp_path, "cards", card)
    assert "describes another closeness.pt than the one shipped" in ck.check(pages, [block])[0]


def test_a_result_is_current_while_its_agent_acts_alike(tmp_path) -> None:
    """A recorded fingerprint equal to the agent's now passes; one whose actions differ is named with
    where the actions part; a dirty result is named; an agent that no longer runs is named."""
    setting = {"agent": "tests.policies.report.test_check:Spin", "agent_kwargs": {}, "config": {"max_steps": 50}}
    checker = ck.Checker()  # one setting, fingerprinted once for every check below
    try:
        now = checker.fingerprint(setting)
        payload = {"setting": setting, "fingerprint": now, "command": "cmd"}

        def problems(payload: dict) -> list[str]:
            block, pages = _block(tmp_path, "results", payload)
            return checker.problems(block, pages["README.md"])

        assert problems(payload) == []
        first = now["actions"][0]
        moved = dict(now, digest="0" * 16, actions=[first[:5] + "2" + first[6:]])
        (problem,) = problems({**payload, "fingerprint": moved})
        assert "now behaves differently (acts differently from step 5 of test-large" in problem
        assert "remake it: mjhot report --remake demo --json result.json --run" in problem
        assert "made with uncommitted changes" in problems({**payload, "dirty": True, "dirty_paths": ["x.py"]})[0]
        gone = {**payload, "setting": {**setting, "agent": "tests.policies.report.test_check:Gone"}}
        assert "its agent no longer runs" in problems(gone)[0]
    finally:
        checker.runner.close()


class Spin:
    """Turns left forever: a cheap agent with a known fingerprint."""

    def reset(self) -> None:
        pass

    def __call__(self, time_step) -> int:
        return 1


def _copy_with(tmp_path: Path, path: Path, old: str, new: str) -> Path:
    """A copy of the checkout's tree (no git history, no venv) with one line of ``path`` changed."""
    copy = tmp_path / "copy"
    ignore = shutil.ignore_patterns(".git", ".venv", "runs", "__pycache__", "*.mp4", ".ruff_cache")
    shutil.copytree(ROOT, copy, ignore=ignore)
    # pyproject maps the package mjhot.xml to xml/: the same layout for an import from the copy's path
    (copy / "mjhot" / "xml").symlink_to("../xml")
    target = copy / path.relative_to(ROOT)
    text = target.read_text()
    assert text.count(old) == 1, f"the line to change is not once in {path}"
    target.write_text(text.replace(old, new))
    return copy


def _stale_blocks(copy: Path, agents: list[str], blocks: list[str] | None = None) -> set[str]:
    env = {**os.environ, "PYTHONPATH": str(copy), "MUJOCO_GL": "egl"}
    args = [sys.executable, "-m", "policies.report", "--check", "--agents", *agents]
    args += ["--only", *blocks] if blocks else []
    done = subprocess.run(args, cwd=copy, env=env, capture_output=True, text=True, timeout=600)
    behaviour = [line for line in done.stderr.splitlines() if "now behaves differently" in line]
    return {line.split()[0].removeprefix("figures:") for line in behaviour}


def _blocks_with(agent: str) -> set[str]:
    return {
        b.name
        for b in BLOCKS
        if b.kind == "results"
        for p in b.sources()
        for r in ck.results_in(p)
        if r.setting and r.setting["agent"] == agent
    }


def test_a_one_line_change_of_the_oracle_fails_exactly_its_blocks(tmp_path) -> None:
    """On a copy of the tree whose oracle turns first, the oracle's table fails the check and the failure
    videos' block, made by HTP-NearestFrontier, passes: checking those two blocks with those two agents
    keeps this test short (the slow test below checks every block with every agent)."""
    copy = _copy_with(tmp_path, ORACLE, ORACLE_LINE, ORACLE_CHANGED)
    assert "results" in _blocks_with("oracle") and "failures" not in _blocks_with("oracle")
    assert "failures" in _blocks_with("htp-nearest")
    assert _stale_blocks(copy, ["oracle", "htp-nearest"], ["results", "failures"]) == {"results"}


@pytest.mark.slow
def test_a_one_line_change_of_the_oracle_fails_exactly_its_blocks_of_all(tmp_path) -> None:
    copy = _copy_with(tmp_path, ORACLE, ORACLE_LINE, ORACLE_CHANGED)
    every = sorted({r.setting["agent"] for b in BLOCKS for p in b.sources() for r in ck.results_in(p) if r.setting})
    assert _stale_blocks(copy, every) == _blocks_with("oracle")
