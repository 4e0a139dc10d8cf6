"""`mjhot recompute RUN [--check]`: a run's metrics recomputed from its results.jsonl by code that shares
nothing with `mjhot.metrics`, agreeing with what `mjhot.evaluate` wrote, and disagreeing once a row is edited."""

import ast
import json
from pathlib import Path

from mjhot.cli import main
from mjhot.evaluate import write_report
from mjhot.metrics import episode_metrics

ROOT = Path(__file__).resolve().parents[2]


def _run(folder: Path) -> Path:
    """A run folder as mjhot evaluate writes it, with episodes where every metric varies."""
    folder.mkdir()
    cases = [  # delivered, picked, path length, reference, start distances, end distances
        ([True] * 4, [True] * 4, 50.0, 40.0, [5.0, 6.0, 7.0, 8.0], [0.0] * 4),
        ([True, True, False, False], [True, True, True, False], 30.0, 45.0, [4.0] * 4, [0.0, 0.0, 2.0, 4.0]),
        ([False] * 4, [False] * 4, 0.0, 20.0, [3.0] * 4, [3.0] * 4),
    ]
    rows = [
        {**episode_metrics(f"test-small-0-default-k4-{i:03d}", *case, steps=100 + i).as_dict(), "index": i}
        for i, case in enumerate(cases)
    ]
    (folder / "results.jsonl").write_text("".join(json.dumps(r) + "\n" for r in rows))
    write_report(rows, folder, title="t", meta={"episode_ids": [r["episode_id"] for r in rows]})
    return folder


def test_the_metrics_recompute_from_the_results_and_an_edit_is_found(tmp_path, capsys) -> None:
    run = _run(tmp_path / "run")
    assert main(["recompute", str(run), "--check"]) == 0
    out = capsys.readouterr().out.splitlines()
    assert out[0].startswith("%Success | %Progress") and out[1].startswith("33.3 | 50.0 |")
    assert main(["recompute", str(run / "results.jsonl")]) == 0  # the file itself names the run too
    rows = [json.loads(line) for line in (run / "results.jsonl").read_text().splitlines()]
    rows[1]["target_delivered"] = [True] * 4
    (run / "results.jsonl").write_text("".join(json.dumps(r) + "\n" for r in rows))
    assert main(["recompute", str(run), "--check"]) == 1
    assert "test-small-0-default-k4-001: success is False in the row, 1.0 recomputed" in capsys.readouterr().err


def test_a_folder_without_results_is_named(tmp_path, capsys) -> None:
    assert main(["recompute", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert "no results.jsonl there; give a folder mjhot evaluate wrote" in err and err.count("\n") == 1
    (tmp_path / "results.jsonl").write_text("")
    assert main(["recompute", str(tmp_path), "--check"]) == 2
    assert "holds no episodes" in capsys.readouterr().err


def test_the_check_imports_nothing_of_mjhot() -> None:
    """An independent check: the standard library only, never the metrics it checks."""
    tree = ast.parse((ROOT / "mjhot" / "recompute.py").read_text())
    imported = {a.name for n in ast.walk(tree) if isinstance(n, ast.Import) for a in n.names}
    imported |= {n.module or "" for n in ast.walk(tree) if isinstance(n, ast.ImportFrom)}
    assert imported == {"__future__", "argparse", "json", "sys", "pathlib"}
