"""`mjhot recompute RUN [--check]`: a run's six Long-HOT metrics recomputed from its per-episode results alone.

    mjhot recompute runs/x              # print the table (RUN: the folder, or its results.jsonl)
    mjhot recompute runs/x --check      # and compare with runs/x/summary.json

Each row of ``results.jsonl`` (written by ``mjhot evaluate``) holds, per target, whether it was picked and
delivered and its geodesic distance to the goal at the start and at the end, with the path length G_pl and
the reference path length G_ref. From these alone, by the paper's definitions (section 5.1):

* Success: every target delivered; Progress: the fraction delivered; %Picked: the fraction picked;
* SPL = Success x min(G_ref / G_pl, 1), PPL = Progress x min(G_ref / G_pl, 1) (a path no longer than G_ref
  weighs 1; a robot that never moved weighs 1 only if G_ref is 0);
* Episode energy: the sum of the end distances over the sum of the start distances (0 if that is 0);
* the table: plain means over episodes, in percent except the energy.

``--check`` exits 1 when a recomputed figure differs from the summary's (or a row's own per-episode
figures differ from what its per-target record gives): an independent check of `mjhot.metrics`, which is
why this module imports nothing of mjhot (the standard library only; a test keeps it so). With a
summary, only the episodes it lists (``episode_ids``) count; a torn last line (a run killed mid-write,
which ``mjhot evaluate`` cuts off when it resumes) is left out with a warning.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

COLUMNS = ("%Success", "%Progress", "SPL", "PPL", "Episode energy", "%Picked")


def episode(row: dict) -> dict[str, float]:
    delivered = [bool(v) for v in row["target_delivered"]]
    picked = [bool(v) for v in row["target_picked"]]
    k = len(delivered)
    if k == 0 or len(picked) != k or len(row["start_distances"]) != k or len(row["end_distances"]) != k:
        raise ValueError(f"episode {row.get('episode_id')}: per-target records of unequal or zero length")
    g_ref, g_pl = float(row["reference_path_length"]), float(row["path_length"])
    weight = (1.0 if g_ref <= 0 else 0.0) if g_pl <= 0 else min(g_ref / g_pl, 1.0)
    success = float(all(delivered))
    progress = sum(delivered) / k
    start = sum(float(d) for d in row["start_distances"])
    end = sum(float(d) for d in row["end_distances"])
    return {
        "success": success,
        "progress": progress,
        "spl": success * weight,
        "ppl": progress * weight,
        "energy": end / start if start > 0 else 0.0,
        "picked": sum(picked) / k,
    }


def table(rows: list[dict]) -> dict[str, float]:
    eps = [episode(r) for r in rows]
    mean = lambda key: sum(e[key] for e in eps) / len(eps)  # noqa: E731
    return {
        "%Success": 100 * mean("success"),
        "%Progress": 100 * mean("progress"),
        "SPL": 100 * mean("spl"),
        "PPL": 100 * mean("ppl"),
        "Episode energy": mean("energy"),
        "%Picked": 100 * mean("picked"),
    }


def check(rows: list[dict], summary: dict, tol: float = 1e-9) -> list[str]:
    """Every disagreement between the recomputation and what the run wrote."""
    problems = []
    for r in rows:
        for key, value in episode(r).items():
            if abs(float(r[key]) - value) > tol:
                problems.append(f"episode {r['episode_id']}: {key} is {r[key]} in the row, {value} recomputed")
    for key, value in table(rows).items():
        if abs(float(summary[key]) - value) > tol:
            problems.append(f"{key}: {summary[key]} in the summary, {value} recomputed")
    if int(summary.get("episodes", len(rows))) != len(rows):
        problems.append(f"episodes: {summary['episodes']} in the summary, {len(rows)} rows")
    return problems


def read_rows(path: Path) -> list[dict]:
    """The rows of a results file; a last line that does not parse (torn by a kill) is left out."""
    lines = [line for line in path.read_text().splitlines() if line.strip()]
    rows = []
    for i, line in enumerate(lines):
        try:
            rows.append(json.loads(line))
        except json.JSONDecodeError:
            if i != len(lines) - 1:
                raise ValueError(f"{path}: line {i + 1} is not JSON") from None
            print(f"{path}: the last line is torn (a killed run); left out", file=sys.stderr)
    return rows


RESULTS = "results.jsonl"


def results_path(run: Path) -> Path:
    """The results file of ``run``: a folder ``mjhot evaluate`` wrote, or its results file itself."""
    path = run / RESULTS if run.is_dir() else run
    if not path.is_file():
        raise FileNotFoundError(f"{run}: no {RESULTS} there; give a folder mjhot evaluate wrote (its --out)")
    return path


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="mjhot recompute", description=__doc__.split("\n\n")[0])
    ap.add_argument("run", type=Path, help="a run folder mjhot evaluate wrote (or its results.jsonl)")
    ap.add_argument("--summary", type=Path, default=None, help="default: summary.json beside the results")
    ap.add_argument("--check", action="store_true", help="compare with the summary; exit 1 on a difference")
    return ap


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(sys.argv[1:] if argv is None else argv)
    results = results_path(args.run)
    rows = read_rows(results)
    summary_path = args.summary or results.with_name("summary.json")
    summary = json.loads(summary_path.read_text()) if summary_path.exists() else None
    if summary is not None and "episode_ids" in summary:  # the episodes the summary covers
        by_id = {r["episode_id"]: r for r in rows}
        missing = [i for i in summary["episode_ids"] if i not in by_id]
        if missing:
            print(f"{results}: {len(missing)} episodes of the summary have no row (e.g. {missing[0]})", file=sys.stderr)
            return 1
        rows = [by_id[i] for i in summary["episode_ids"]]
    if not rows:
        raise ValueError(f"{results} holds no episodes: let its mjhot evaluate run (rerun it to resume)")
    if args.check:
        if summary is None:
            raise FileNotFoundError(f"--check needs the run's summary: {summary_path} is missing (or pass --summary)")
        problems = check(rows, summary)
        for p in problems:
            print(p, file=sys.stderr)
        if problems:
            return 1
    t = table(rows)
    print(" | ".join(COLUMNS))
    print(" | ".join(f"{t[c]:.2f}" if c == "Episode energy" else f"{t[c]:.1f}" for c in COLUMNS))
    return 0


if __name__ == "__main__":
    sys.exit(main())
