"""The paper's three HTP variants on the same test episodes, compared episode by episode.

The results tables run every agent on one episode in 8 of the standard set (25 episodes), where one
episode is 4 points of success: HTP-GCN and HTP-NearestFrontier (paper) tie there. This script runs the
agents on a larger sample of the same set (default one in 2: 100 episodes, the tables' 25 among them) and
compares each pair on the episodes they share: how many each solved that the other did not, the exact
two-sided sign test on those discordant episodes (the chance of a split at least this uneven if the two
agents were equally good), and the mean per-episode SPL difference with a paired bootstrap 95% interval.
The sign test takes the episodes as independent; a set has several episodes per house (standard: 5 of the
100 in each of 20 houses), so the bootstrap resamples houses, each with all its episodes (10,000 resamples,
seeded): its interval widens where a house favours one agent throughout.

    python scripts/paired_variants.py [--agents htp-nearest-paper htp-gcn htp-cnn] [--dataset standard]
        [--stride 2] [--workers 2] [--runs runs/standard_stride2] [--out docs/results/paired_standard.json]
        [--variant LABEL AGENT KWARGS_JSON ...]

``--variant`` adds an agent configured by keyword arguments (what ``mjhot evaluate --agent-kwargs`` takes)
under its own label, e.g. HTP with the privileged oracle scorer, an upper bound for the scorer slot:
``--variant htp-oracle-scorer htp '{"config": {"preset": "nearest_paper", "scorer": "oracle"}}'``.

A rerun resumes the evaluations in ``--runs`` (``<runs>/<agent>``; a resumed evaluation refuses other code).
The test split is for reporting: nothing here is tuned.
"""

from __future__ import annotations

import argparse
import itertools
import json
import math
import os
import sys
import time
from pathlib import Path

import numpy as np

os.environ.setdefault("MUJOCO_GL", "egl")
ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

DEFAULT_AGENTS = ["htp-nearest-paper", "htp-gcn", "htp-cnn"]


def sign_test(a_only: int, b_only: int) -> float:
    """Exact two-sided sign test on the discordant episodes: P(a split at least this uneven | p = 1/2)."""
    n = a_only + b_only
    if n == 0:
        return 1.0
    tail = sum(math.comb(n, i) for i in range(min(a_only, b_only) + 1)) / 2**n
    return min(1.0, 2 * tail)


def paired(a: dict, b: dict, houses: list[str] | None = None, resamples: int = 10_000, seed: int = 0) -> dict:
    """``a`` against ``b`` (per-episode ``success`` and ``spl`` lists over the same episodes, SPL in 0..1);
    ``houses``: each episode's house, resampled as clusters (None: every episode its own)."""
    sa, sb = np.asarray(a["success"], bool), np.asarray(b["success"], bool)
    if sa.shape != sb.shape:
        raise ValueError(f"the two agents ran {sa.size} and {sb.size} episodes: pair them on the same episodes")
    diff = 100.0 * (np.asarray(a["spl"], float) - np.asarray(b["spl"], float))
    _, cluster = np.unique(np.asarray(houses if houses is not None else np.arange(diff.size)), return_inverse=True)
    if cluster.size != diff.size:
        raise ValueError(f"{cluster.size} houses for {diff.size} episodes: give one house per episode")
    sums, counts = np.bincount(cluster, diff), np.bincount(cluster)
    rng = np.random.default_rng(seed)
    drawn = rng.integers(0, counts.size, size=(resamples, counts.size))
    means = sums[drawn].sum(axis=1) / counts[drawn].sum(axis=1)
    a_only, b_only = int((sa & ~sb).sum()), int((~sa & sb).sum())
    return {
        "both": int((sa & sb).sum()),
        "a_only": a_only,
        "b_only": b_only,
        "neither": int((~sa & ~sb).sum()),
        "sign_test_p": round(sign_test(a_only, b_only), 4),
        "spl_diff": round(float(diff.mean()), 2),
        "spl_diff_ci95": [round(float(q), 2) for q in np.percentile(means, [2.5, 97.5])],
    }


def same_episodes(order: dict[str, list[str]]) -> list[str]:
    """The episode ids every agent ran, in order; refused unless all ran the same ones."""
    (first, ids), *others = order.items()
    for agent, theirs in others:
        if theirs != ids:
            raise ValueError(f"{agent} ran other episodes than {first}: pair them on the same --dataset and --stride")
    return ids


def parse_variants(given: list[list[str]]) -> dict[str, tuple[str, dict]]:
    """``--variant LABEL AGENT KWARGS_JSON`` triples -> {label: (agent, keyword arguments)}."""
    variants = {}
    for label, name, text in given:
        try:
            kwargs = json.loads(text)
        except json.JSONDecodeError as e:
            raise ValueError(f"--variant {label}: KWARGS_JSON is not JSON ({e})") from None
        if not isinstance(kwargs, dict):
            raise ValueError(f"--variant {label}: KWARGS_JSON must be a JSON object of keyword arguments")
        variants[label] = (name, kwargs)
    return variants


def run(
    agents: list[str],
    dataset: str,
    stride: int,
    workers: int,
    runs: Path,
    command: str,
    variants: dict[str, tuple[str, dict]] | None = None,
) -> tuple:
    """Evaluate (or resume) each agent; (summary rows, per-episode figures by agent, episode ids, houses).
    ``variants``: label -> (registered agent, its keyword arguments), for labels in ``agents``."""
    from mjhot.evaluate import evaluate

    variants = variants or {}
    rows, per_episode, order, houses = [], {}, {}, {}
    for agent in agents:
        out = runs / agent
        name, kwargs = variants.get(agent, (agent, None))
        s = evaluate(name, dataset, out, stride=stride, workers=workers, command=command, agent_kwargs=kwargs)
        results = {r["episode_id"]: r for r in map(json.loads, (out / "results.jsonl").read_text().splitlines())}
        order[agent] = ids = list(s["episode_ids"])
        houses.update({i: results[i]["house"] for i in ids})
        per_episode[agent] = {
            "success": [bool(results[i]["success"]) for i in ids],
            "spl": [round(float(results[i]["spl"]), 4) for i in ids],
            "steps": [int(results[i]["steps"]) for i in ids],
        }
        rows.append(
            {
                "agent": agent,
                "episodes": s["episodes"],
                "success": s["%Success"],
                "spl": s["SPL"],
                "progress": s["%Progress"],
                "mean_steps": s["mean_steps"],
                "commit": s["commit"],
                "code_id": s["code_id"],
                "resumed": s.get("resumed", False),
            }
        )
        print(f"  {agent}: success {s['%Success']:.1f} SPL {s['SPL']:.1f} ({s['episodes']} episodes)")
    ids = same_episodes(order)
    return rows, per_episode, ids, [houses[i] for i in ids]


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--agents", nargs="+", default=DEFAULT_AGENTS, help="registered agent names (two or more)")
    p.add_argument("--dataset", default="standard")
    p.add_argument("--stride", type=int, default=2)
    p.add_argument("--workers", type=int, default=2)
    p.add_argument("--runs", default="runs/standard_stride2", help="the evaluations, one folder per agent")
    p.add_argument("--out", default="docs/results/paired_standard.json")
    p.add_argument(
        "--variant",
        nargs=3,
        action="append",
        default=[],
        metavar=("LABEL", "AGENT", "KWARGS_JSON"),
        help="also an agent configured by keyword arguments, under LABEL (repeatable)",
    )
    args = p.parse_args()
    try:
        variants = parse_variants(args.variant)
    except ValueError as e:
        p.error(str(e))
    agents = list(dict.fromkeys([*args.agents, *variants]))
    if len(agents) < 2:
        p.error("--agents: name at least two agents to compare")
    from mjhot.bench.common import machine_info

    t0 = time.monotonic()
    registered = [a for a in agents if a not in variants]
    command = f"python scripts/paired_variants.py --agents {' '.join(registered)} --dataset {args.dataset}"
    command += f" --stride {args.stride} --workers {args.workers} --runs {args.runs}"
    command += "".join(f" --variant {label} {name} '{json.dumps(kw)}'" for label, (name, kw) in variants.items())
    if args.out != p.get_default("out"):
        command += f" --out {args.out}"
    rows, per_episode, ids, houses = run(
        agents, args.dataset, args.stride, args.workers, Path(args.runs), command, variants
    )
    pairs = [
        {"a": a, "b": b, **paired(per_episode[a], per_episode[b], houses)} for a, b in itertools.combinations(agents, 2)
    ]
    result = {
        "command": command,
        **machine_info(),
        "dataset": args.dataset,
        "stride": args.stride,
        "rows": rows,
        "pairs": pairs,
        "episode_ids": ids,
        "houses": houses,
        "bootstrap": "10,000 resamples of the houses, each with all its episodes (seed 0)",
        "per_episode": per_episode,
        "resumed": any(r["resumed"] for r in rows),
        "seconds": round(time.monotonic() - t0, 1),  # of this invocation (a rerun resumes the evaluations)
    }
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Path(args.out).write_text(json.dumps(result, indent=2) + "\n")
    print(f"written to {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
