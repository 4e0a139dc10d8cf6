"""mjhot compare: runs over the same episodes, compared on a pair with a known answer."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from mjhot.cli import main
from mjhot.compare import compare, markdown


def _run(folder: Path, agent: str, outcomes: list[tuple[bool, float]], ids: list[str] | None = None) -> Path:
    """A run folder as mjhot evaluate writes it: summary.json and results.jsonl."""
    folder.mkdir(parents=True)
    ids = ids or [f"test-small-{i // 2}-default-k4-{i:03d}" for i in range(len(outcomes))]
    rows = [
        {
            "episode_id": i,
            "house": f"small/{n // 2}",
            "success": s,
            "spl": spl,
            "progress": 1.0 if s else 0.25,
            "steps": 100 + int(100 * spl),
            "path_length": 10.0 + spl,
        }
        for n, (i, (s, spl)) in enumerate(zip(ids, outcomes, strict=True))
    ]
    (folder / "results.jsonl").write_text("".join(json.dumps(r) + "\n" for r in rows))
    summary = {"agent": agent, "dataset": "standard", "episode_ids": ids, "commit": "abc", "code_id": "x"}
    (folder / "summary.json").write_text(json.dumps(summary))
    return folder


def test_a_pair_with_a_known_answer(tmp_path) -> None:
    """A solves 6 episodes B fails, B none that A fails: the sign test's p is 2 / 2^6; B's SPL is A's less
    0.1 everywhere, so the difference and its interval are exactly 10 points."""
    a = [(True, 0.5)] * 6 + [(True, 0.3)] * 4
    b = [(False, 0.4)] * 6 + [(True, 0.2)] * 4
    result = compare([_run(tmp_path / "a", "htp-gcn", a), _run(tmp_path / "b", "htp-cnn", b)])
    (q,) = result["pairs"]
    assert (q["both"], q["a_only"], q["b_only"], q["neither"]) == (4, 6, 0, 0)
    assert q["sign_test_p"] == pytest.approx(2 / 2**6, abs=1e-4)
    assert q["spl_diff"] == pytest.approx(10.0) and q["spl_diff_ci95"] == [10.0, 10.0]
    assert q["identical"] == 0
    first = result["rows"][0]
    assert first["agent"] == "htp-gcn" and first["success"]["mean"] == 100.0 and first["success"]["ci95"] == [100, 100]
    assert result["rows"][1]["success"]["mean"] == 40.0
    text = markdown(result)
    assert "| htp-gcn against htp-cnn | 4 | 6 | 0 | 0 | 0.031 |" in text
    assert "not told apart" not in text


def test_runs_of_other_episodes_are_refused_and_a_torn_row_is_skipped(tmp_path, capsys) -> None:
    a = _run(tmp_path / "a", "oracle", [(True, 0.5)] * 4)
    b = _run(tmp_path / "b", "oracle", [(True, 0.5)] * 4, ids=[f"other-{i}" for i in range(4)])
    with pytest.raises(ValueError, match="ran other episodes"):
        compare([a, b])
    with pytest.raises(ValueError, match="two or more runs"):
        compare([a])
    c = _run(tmp_path / "c", "oracle", [(True, 0.5)] * 4)
    with (c / "results.jsonl").open("a") as f:
        f.write('{"episode_id": "torn')
    result = compare([a, c])  # the same agent twice: labelled by folder
    assert [r["agent"] for r in result["rows"]] == ["oracle (a)", "oracle (c)"]
    assert result["pairs"][0]["identical"] == 4 and result["pairs"][0]["sign_test_p"] == 1.0
    assert "line 5 is not a whole JSON row" in capsys.readouterr().err
    assert main(["compare", str(a), str(tmp_path / "missing")]) == 2


def test_the_command_writes_the_json_the_report_reads(tmp_path) -> None:
    a = _run(tmp_path / "a", "htp-gcn", [(True, 0.5), (False, 0.0)] * 3)
    b = _run(tmp_path / "b", "htp-cnn", [(True, 0.4), (True, 0.3)] * 3)
    out = tmp_path / "paired.json"
    assert main(["compare", str(a), str(b), "--labels", "A", "B", "--out", str(out)]) == 0
    d = json.loads(out.read_text())
    assert d["command"].startswith("mjhot compare") and d["commit"] and d["machine"]
    assert [r["agent"] for r in d["rows"]] == ["A", "B"] and d["pairs"][0]["b_only"] == 3
    assert d["per_episode"]["A"]["success"] == [True, False] * 3 and len(d["houses"]) == 6
