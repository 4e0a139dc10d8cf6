"""`mjhot compare RUN_A RUN_B [RUN ...]`: evaluation runs over the same episodes, side by side and pair by pair.

Each run is a folder ``mjhot evaluate`` wrote (``summary.json`` and ``results.jsonl``). The runs must have
played the same episodes. For every run: success, SPL and progress with 95% intervals by a stratified
bootstrap over houses (`mjhot.stats.house_interval`); for every pair: the episodes both, only one or
neither solved, the exact sign test on the discordant ones, the mean per-episode SPL difference with a
house-resampled 95% interval (`mjhot.stats.paired`), and how many episodes replayed identically (same
steps and path length). ``--out`` writes it all as JSON (with each run's agent setting and behaviour
fingerprint, which ``mjhot report`` renders and checks).
"""

from __future__ import annotations

import argparse
import itertools
import json
import shlex
import sys
from pathlib import Path

import numpy as np

from mjhot.bench.common import machine_info
from mjhot.stats import house_interval, paired

RESULTS = "results.jsonl"


def read_rows(run: Path) -> dict[str, dict]:
    """A run's episode rows by episode id (read only: a torn line is skipped and said)."""
    path = run / RESULTS
    if not path.exists():
        raise FileNotFoundError(f"{run} holds no {RESULTS}: give folders that mjhot evaluate wrote (its --out)")
    rows = {}
    for n, line in enumerate(path.read_text().splitlines(), 1):
        try:
            r = json.loads(line)
        except json.JSONDecodeError:
            print(f"mjhot compare: {path} line {n} is not a whole JSON row: skipped", file=sys.stderr)
            continue
        rows[r["episode_id"]] = r
    return rows


def load_run(run: Path) -> tuple[dict, list[dict]]:
    """``(summary, rows in the summary's episode order)`` of one run."""
    summary_path = run / "summary.json"
    if not summary_path.exists():
        raise FileNotFoundError(f"{run} holds no summary.json: let its mjhot evaluate finish (rerun it to resume)")
    summary = json.loads(summary_path.read_text())
    rows = read_rows(run)
    missing = [i for i in summary["episode_ids"] if i not in rows]
    if missing:
        raise ValueError(f"{run}: {len(missing)} episodes of its summary have no row (e.g. {missing[0]}): rerun it")
    return summary, [rows[i] for i in summary["episode_ids"]]


def _row_figures(rows: list[dict]) -> dict:
    return {
        "success": [bool(r["success"]) for r in rows],
        "spl": [round(float(r["spl"]), 4) for r in rows],
        "progress": [round(float(r["progress"]), 4) for r in rows],
        "steps": [int(r["steps"]) for r in rows],
    }


def _with_ci(values: list[float], houses: list[str]) -> dict:
    lo, hi = house_interval(values, houses)
    return {"mean": round(float(np.mean(values)), 2), "ci95": [round(lo, 2), round(hi, 2)]}


def _stride(run: Path) -> int | None:
    """The ``--stride`` a run was evaluated with (its run.json; None where it records none)."""
    manifest = run / "run.json"
    return json.loads(manifest.read_text()).get("stride") if manifest.exists() else None


def compare(runs: list[Path], labels: list[str] | None = None) -> dict:
    """The comparison of ``runs`` (folders of ``mjhot evaluate``) as a JSON-able dict.

    :param runs: two or more run folders over the same episodes.
    :param labels: a label per run (default: each run's agent name, made unique with the folder's name).
    """
    if len(runs) < 2:
        raise ValueError("give two or more runs to compare")
    loaded = [load_run(Path(r)) for r in runs]
    if labels is None:
        agents = [s["agent"] for s, _ in loaded]
        labels = [a if agents.count(a) == 1 else f"{a} ({Path(r).name})" for a, r in zip(agents, runs, strict=True)]
    if len(labels) != len(runs) or len(set(labels)) != len(labels):
        raise ValueError(f"give one distinct label per run: {len(runs)} runs, labels {labels}")
    (first, _), *others = loaded
    for (s, _), run in zip(others, runs[1:], strict=True):
        if s["episode_ids"] != first["episode_ids"]:
            raise ValueError(
                f"{run} ran other episodes than {runs[0]}: compare runs of the same --dataset, --episodes and --stride"
            )
    ids = first["episode_ids"]
    houses = [r["house"] for r in loaded[0][1]]
    per_episode, rows = {}, []
    for label, (s, episode_rows) in zip(labels, loaded, strict=True):
        figures = per_episode[label] = _row_figures(episode_rows)
        rows.append(
            {
                "agent": label,
                "episodes": len(ids),
                "success": _with_ci([100.0 * v for v in figures["success"]], houses),
                "spl": _with_ci([100.0 * v for v in figures["spl"]], houses),
                "progress": _with_ci([100.0 * v for v in figures["progress"]], houses),
                "mean_steps": round(float(np.mean(figures["steps"])), 1),
                **{k: s.get(k) for k in ("command", "commit", "code_id", "resumed", "setting", "fingerprint")},
            }
        )
    pairs = []
    for (la, (_, ra)), (lb, (_, rb)) in itertools.combinations(zip(labels, loaded, strict=True), 2):
        same = sum(
            x["steps"] == y["steps"] and abs(x["path_length"] - y["path_length"]) < 1e-6
            for x, y in zip(ra, rb, strict=True)
        )
        pairs.append({"a": la, "b": lb, **paired(per_episode[la], per_episode[lb], houses), "identical": same})
    strides = {_stride(Path(r)) for r in runs}
    return {
        "dataset": first.get("dataset"),
        **({"stride": strides.pop()} if len(strides) == 1 and None not in strides else {}),
        "runs": [str(r) for r in runs],
        "rows": rows,
        "pairs": pairs,
        "episode_ids": ids,
        "houses": houses,
        "bootstrap": "10,000 resamples of the houses within each size class, each with all its episodes (seed 0)",
        "per_episode": per_episode,
    }


def markdown(result: dict) -> str:
    """The comparison as two Markdown tables."""

    def ci(d: dict) -> str:
        return f"{d['mean']:.1f} [{d['ci95'][0]:.1f}, {d['ci95'][1]:.1f}]"

    lines = [
        f"{len(result['episode_ids'])} episodes of `{result['dataset']}` in {len(set(result['houses']))} houses, "
        "95% intervals by a bootstrap over houses",
        "",
        "| run | %Success | SPL | %Progress | mean steps |",
        "|---|---|---|---|---|",
    ]
    for r in result["rows"]:
        lines.append(
            f"| {r['agent']} | {ci(r['success'])} | {ci(r['spl'])} | {ci(r['progress'])} | {r['mean_steps']:.0f} |"
        )
    lines += [
        "",
        "| A against B | both | A only | B only | neither | sign test p | SPL of A - B [95% CI] "
        "| replayed identically |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for q in result["pairs"]:
        lo, hi = q["spl_diff_ci95"]
        told = "" if q["sign_test_p"] < 0.05 else " (not told apart)"
        lines.append(
            f"| {q['a']} against {q['b']} | {q['both']} | {q['a_only']} | {q['b_only']} | {q['neither']} | "
            f"{q['sign_test_p']:.3f}{told} | {q['spl_diff']:+.1f} [{lo:+.1f}, {hi:+.1f}] | {q['identical']} |"
        )
    return "\n".join(lines)


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="mjhot compare", description=__doc__.split("\n\n")[0])
    p.add_argument("runs", nargs="+", type=Path, help="two or more folders mjhot evaluate wrote (its --out)")
    p.add_argument("--labels", nargs="+", default=None, help="a label per run (default: the agents' names)")
    p.add_argument(
        "--out", type=Path, default=None, help="write the comparison as JSON (e.g. docs/results/paired_*.json)"
    )
    return p


def main(argv: list[str]) -> int:
    args = build_parser().parse_args(argv)
    result = compare(args.runs, args.labels)
    print(markdown(result))
    if args.out:
        command = shlex.join(["mjhot", "compare", *argv])
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(json.dumps({"command": command, **machine_info(), **result}, indent=2) + "\n")
        print(f"written to {args.out}")
    return 0
