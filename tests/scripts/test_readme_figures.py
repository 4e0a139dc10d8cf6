"""The README's tables are current: each was made by the code that ships (``readme_figures.py --check``)."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from tests.scripts.load import load_script

ROOT = Path(__file__).resolve().parents[2]
SCRIPT = ROOT / "scripts" / "readme_figures.py"
pytestmark = pytest.mark.skipif(
    shutil.which("git") is None or not (ROOT / ".git").exists(), reason="needs the git checkout the tables came from"
)


def _git(*args: str) -> str:
    return subprocess.run(["git", "-C", str(ROOT), *args], capture_output=True, text=True, check=True).stdout


@pytest.fixture
def rf():
    return load_script("readme_figures")


def test_every_readme_table_is_current_and_made_by_this_code() -> None:
    done = subprocess.run([sys.executable, str(SCRIPT), "--check"], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr + done.stdout


def test_the_check_names_tables_from_other_code(tmp_path, rf, monkeypatch) -> None:
    """A result made by other code, one made with uncommitted changes, and one with no code version all
    fail the check, unless the block is marked as kept on purpose (with its reason); a result of the code in
    the tree passes, compared by digest (so a shallow clone checks too)."""
    from mjhot.bench.common import code_digest

    head = _git("rev-parse", "HEAD").strip()
    files = {
        "other": {"commit": head, "dirty": False, "code_id": "0123456789abcdef"},
        "dirty": {"commit": head, "dirty": True, "dirty_paths": ["mjhot/x.py"], "code_id": code_digest(ROOT)},
        "none": {"when": "yesterday"},
        "this": {"commit": head, "dirty": False, "code_id": code_digest(ROOT)},
    }
    paths = []
    for name, d in files.items():
        paths.append(tmp_path / f"{name}.json")
        paths[-1].write_text(json.dumps(d))
    problems = rf.stale_sources(paths)
    assert len(problems) == 3
    assert "made by other code" in problems[0] and "uncommitted changes" in problems[1]
    assert "records no code version" in problems[2]
    assert rf.stale_sources(paths[3:]) == []

    monkeypatch.setattr(rf, "BLOCKS", {"demo": (lambda: [paths[0]], lambda: "| table |")})
    plain = "<!-- figures:demo -->\n| table |\n<!-- /figures:demo -->\n"
    kept = "<!-- figures:demo kept: world code untouched -->\n| table |\n<!-- /figures:demo -->\n"
    assert rf.check(plain) and not rf.check(kept)
    assert any("differs from its JSON" in p for p in rf.check(plain.replace("| table |", "| typed by hand |")))
    empty = "<!-- figures:demo -->\n<!-- /figures:demo -->\n"  # a block not rendered yet is found
    assert any("differs from its JSON" in p for p in rf.check(empty))


def test_a_sweep_grown_by_invocations_is_checked_invocation_by_invocation(tmp_path, rf) -> None:
    """A JSON that several invocations made (scripts/k_sweep.py) is current only when every one of them ran
    the tree's code: a later invocation with uncommitted changes is named though the top level is current."""
    from mjhot.bench.common import code_digest

    head = _git("rev-parse", "HEAD").strip()
    this = {"commit": head, "dirty": False, "code_id": code_digest(ROOT)}
    dirty = {**this, "dirty": True, "dirty_paths": ["policies/x.py"]}
    sweep = {**this, "rows": [], "invocations": [{**this, "cells": []}, {**dirty, "cells": []}]}
    path = tmp_path / "sweep.json"
    path.write_text(json.dumps(sweep))
    (problem,) = rf.stale_sources([path])
    assert "uncommitted changes (policies/x.py)" in problem
    path.write_text(json.dumps({**sweep, "invocations": [{**this, "cells": []}] * 2}))
    assert rf.stale_sources([path]) == []


def test_a_checkpoint_shipped_later_leaves_earlier_results_current(tmp_path, rf, monkeypatch) -> None:
    """A learned agent's result names each checkpoint it could have read: one shipped after it changes
    nothing, a change to one it names makes it stale."""
    from mjhot.bench.common import code_digest

    folder = tmp_path / "checkpoints"
    folder.mkdir()
    (folder / "nomap.pt").write_bytes(b"weights")
    monkeypatch.setattr(rf, "ROOT", tmp_path)
    monkeypatch.setattr(rf, "MODELS_PATH", "checkpoints")
    monkeypatch.setattr(rf, "code_digest", lambda root: code_digest(ROOT))
    head = _git("rev-parse", "HEAD").strip()
    record = {"commit": head, "dirty": False, "code_id": code_digest(ROOT), "agent": "nomap"}
    result = tmp_path / "nomap.json"
    result.write_text(json.dumps({**record, "models": rf.model_digests(folder)}))
    assert rf.stale_sources([result]) == []
    (folder / "oraclemap-occ.pt").write_bytes(b"a new baseline")
    assert rf.stale_sources([result]) == []
    (folder / "nomap.pt").write_bytes(b"retrained")
    assert "another nomap.pt" in rf.stale_sources([result])[0]


def test_a_commit_this_history_lacks_is_printed_with_the_commit_of_the_same_code(rf) -> None:
    """A result whose commit is not in this history (a session's commits that landed squashed) names its
    code digest and the commit here that holds that code; an unknown digest says no commit holds it."""
    from mjhot.bench.common import CODE_PATHS, code_digest

    head = _git("rev-parse", "HEAD").strip()
    assert rf._commit({"commit": head}) == f"commit `{head[:10]}`"
    lost = "f" * 40
    assert rf._commit({"commit": lost, "code_id": "0" * 16}).endswith("in no commit of this history)")
    if _git("status", "--porcelain", "--", *CODE_PATHS).strip():
        pytest.skip("the code has uncommitted changes: HEAD's digest is not the working tree's")
    digest = code_digest(ROOT)
    same = rf._commit_with_code(digest)
    assert same is not None and _git("diff", "--name-only", same, "HEAD", "--", *CODE_PATHS).strip() == ""
    named = rf._commit({"commit": lost, "code_id": digest})
    assert named == f"commit `ffffffffff` (not in this history; code digest `{digest}`, the code of `{same[:7]}`)"
