"""HTP and its appendix A.1 ablations for an increasing number of target objects K (the paper's appendix Fig. 1).

The paper trains its modules on the default level with K = 4 and tests HTP-GCN and its ablations on episodes
with more targets. Here every K gets a test set made as the shipped ``standard`` is (the same houses, levels,
episodes per house, distractors; `mjhot.episodes.dataset.SHIPPED`), with K targets instead of 4; K = 4 is the
shipped ``standard`` itself. Each agent runs on every ``--stride``-th episode of each set (the same episodes
for every agent) and the script writes success, progress and SPL per agent and K (JSON) and a figure of
success and SPL against K.

The agents are HTP with the GCN scorer in the composition the GCN was trained in (the colour closeness and
the servo object navigation, `mjhot train gcn`'s default), the ablations over it, and HTP-NearestFrontier in
the same composition (`htp-nearest`) beside them. The paper's HTP-GCN
(F_O and the PPO object navigation, the ``gcn`` preset) cannot run past K = 4 here: F_O has one output per
target colour it was trained on, four, while a set with K targets paints them in the first K colours of
the palette (the paper instead reused the training colours for the added targets).

    python experiments/k_sweep.py [--k 4 8] [--agents gcn no_graph random_closeness random_exploration nearest]
        [--stride 8] [--workers 2] [--runs runs/k_sweep] [--out docs/results/k_sweep.json]
        [--plot docs/media/k_sweep]

A rerun resumes the evaluations in ``--runs``; the test sets are written there too. An invocation adds its
cells to the ones ``--out`` already holds at the same stride (a cell it reruns replaces the old one), so a
sweep can grow by K or by agent one invocation at a time; ``--fresh`` starts the JSON over. Each invocation's
command and code stay in the JSON (``invocations``, with the cells it made; the README's check reads every
one), and its top-level provenance is the oldest of them.
"""

from __future__ import annotations

import argparse
import json
import os
import time
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")

# The GCN in the composition it was trained in: the colour closeness and the servo (HTP's defaults).
_GCN = {"encoder": "autoencoder", "scorer": "gcn"}
AGENTS: dict[str, tuple[str, dict]] = {
    "gcn": ("HTP-GCN (colour closeness, servo)", _GCN),
    "no_graph": ("w/o graph", {**_GCN, "memory": "view"}),
    "random_closeness": ("random closeness scores", {**_GCN, "closeness": "random"}),
    "random_exploration": ("random exploration scores", {"scorer": "random"}),
    "random_object_nav": ("random object navigation (50%)", {**_GCN, "random_object_nav": 0.5}),
    "nearest": ("HTP-NearestFrontier (colour closeness, servo)", {}),
}
DEFAULT_AGENTS = ["gcn", "no_graph", "random_closeness", "random_exploration", "nearest"]


def test_set(k: int, runs: Path) -> Path | str:
    """The shipped ``standard`` set's recipe with ``k`` targets (the shipped set itself for K = 4)."""
    from mjhot.episodes.dataset import SHIPPED, generate_shipped

    spec = SHIPPED["standard"]
    if k == 4:
        return "standard"
    path = runs / f"standard_k{k}.json.gz"
    if path.exists():
        from mjhot.episodes.dataset import load_dataset

        have = load_dataset(path)
        if have.k != k or len(have) != sum(spec["houses"].values()) * spec["per_house"]:
            raise ValueError(
                f"{path} is not the standard recipe with K = {k} (K = {have.k}, {len(have)} episodes): delete it"
            )
    else:
        command = f"experiments/k_sweep.py (the standard set's recipe with --k {k})"
        ds = generate_shipped("standard", k=k, command=command, out_name=f"standard_k{k}")
        runs.mkdir(parents=True, exist_ok=True)
        ds.save(path)
    return path


def sweep(ks: list[int], agents: list[str], stride: int, workers: int, runs: Path) -> list[dict]:
    from mjhot.evaluate import evaluate

    rows = []
    for k in ks:
        dataset = test_set(k, runs)  # the standard set's recipe: test split
        for name in agents:
            label, config = AGENTS[name]
            command = f"experiments/k_sweep.py --k {k} --agents {name} --stride {stride}"
            s = evaluate(
                "htp",
                dataset,
                runs / f"{name}_k{k}",
                stride=stride,
                workers=workers,
                agent_kwargs={"config": config},
                command=command,
            )
            row = {
                "agent": name,
                "label": label,
                "config": config,
                "k": k,
                "episodes": s["episodes"],
                "success": s["%Success"],
                "progress": s["%Progress"],
                "spl": s["SPL"],
                "mean_steps": s["mean_steps"],
                "commit": s["commit"],
                "resumed": s.get("resumed", False),  # some episodes from an earlier invocation (same code digest)
            }
            rows.append(row)
            print(f"  K={k} {name}: success {row['success']:.1f} SPL {row['spl']:.1f} ({row['episodes']} episodes)")
    return rows


# A sweep JSON's own fields; the rest of its top level is the provenance of an invocation (machine_info's, the
# command).
OWN = ("dataset", "stride", "rows", "resumed", "seconds", "invocations")


def cells(rows: list[dict]) -> list[list]:
    """The sweep's cells that ``rows`` fill: [agent, K] each."""
    return [[r["agent"], r["k"]] for r in rows]


def _earlier(out: Path, fresh: bool) -> dict | None:
    """The sweep ``out`` holds, or None for a first sweep or ``--fresh``."""
    return None if fresh or not out.exists() else json.loads(out.read_text())


def check_stride(earlier: dict | None, stride: int, out: Path) -> None:
    if earlier is not None and earlier.get("stride") != stride:
        raise ValueError(
            f"{out} holds a sweep at --stride {earlier.get('stride')}, not {stride}: its cells ran other episodes; "
            "pass --fresh to start it over or another --out"
        )


def merge(earlier: dict | None, rows: list[dict], invocation: dict, stride: int, out: Path) -> dict:
    """The sweep JSON with ``rows`` (made by ``invocation``) added to ``earlier``'s cells: a cell is one agent
    at one K, and a new one replaces an old one. An earlier invocation whose cells were all replaced is
    dropped. The top-level provenance is the oldest remaining invocation's; ``resumed`` and ``seconds`` sum
    up all of them."""
    check_stride(earlier, stride, out)
    earlier = earlier or {"rows": []}
    # A sweep written before invocations were recorded was one invocation, described by its top level.
    invocations = earlier.get("invocations") or [
        {
            **{k: v for k, v in earlier.items() if k not in OWN},
            "resumed": earlier.get("resumed", False),
            "seconds": earlier.get("seconds"),
            "cells": cells(earlier["rows"]),
        }
    ]
    new = {(r["agent"], r["k"]) for r in rows}
    invocations = [{**inv, "cells": [c for c in inv["cells"] if tuple(c) not in new]} for inv in invocations]
    invocations = [inv for inv in invocations if inv["cells"]] + [invocation]
    order = {name: i for i, name in enumerate(AGENTS)}
    kept = [r for r in earlier["rows"] if (r["agent"], r["k"]) not in new]
    return {
        **{k: v for k, v in invocations[0].items() if k not in ("resumed", "seconds", "cells")},
        "dataset": "standard's recipe (mjhot.episodes.dataset.SHIPPED['standard']) with K targets",
        "stride": stride,
        "rows": sorted(kept + rows, key=lambda r: (order[r["agent"]], r["k"])),
        "resumed": any(inv.get("resumed") for inv in invocations),
        "seconds": round(sum(inv.get("seconds") or 0 for inv in invocations), 1),
        "invocations": invocations,
    }


def plot(rows: list[dict], prefix: Path) -> list[Path]:
    """Success and SPL against K, one line per agent: ``<prefix>_success.png`` and ``<prefix>_spl.png``."""
    from policies.learned.cards import plot_curves

    ks = sorted({r["k"] for r in rows})
    paths = []
    for key, title in (("success", "% success"), ("spl", "SPL")):
        series, xs = {}, {}
        for name in dict.fromkeys(r["agent"] for r in rows):
            mine = sorted((r for r in rows if r["agent"] == name), key=lambda r: r["k"])
            series[mine[0]["label"]] = [r[key] for r in mine]
            xs[mine[0]["label"]] = [r["k"] for r in mine]
        path = prefix.parent / f"{prefix.name}_{key}.png"
        label = f"{title} against target objects K = {', '.join(map(str, ks))} (x from 0)"
        plot_curves(series, path, xs=xs, x_label=label, y_range=(0.0, 100.0))
        paths.append(path)
    return paths


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--k", type=int, nargs="+", default=[4, 8])
    p.add_argument("--agents", nargs="+", choices=sorted(AGENTS), default=DEFAULT_AGENTS)
    p.add_argument("--stride", type=int, default=8)
    p.add_argument("--workers", type=int, default=2)
    p.add_argument("--runs", default="runs/k_sweep", help="the test sets and evaluations (a rerun resumes)")
    p.add_argument("--out", default="docs/results/k_sweep.json")
    p.add_argument("--plot", default="docs/media/k_sweep", help="figures <PLOT>_success.png and <PLOT>_spl.png")
    p.add_argument("--fresh", action="store_true", help="write --out anew instead of adding to its cells")
    args = p.parse_args()
    from mjhot.bench.common import machine_info
    from mjhot.episodes.levels import check_k

    for k in args.k:
        check_k(k)
    t0 = time.monotonic()
    out = Path(args.out)
    check_stride(_earlier(out, args.fresh), args.stride, out)  # before the hours of evaluation, not after
    rows = sweep(
        list(dict.fromkeys(args.k)), list(dict.fromkeys(args.agents)), args.stride, args.workers, Path(args.runs)
    )
    command = f"python experiments/k_sweep.py --k {' '.join(map(str, args.k))} --agents {' '.join(args.agents)}"
    command += f" --stride {args.stride} --workers {args.workers}"
    invocation = {
        "command": command,
        **machine_info(),
        "resumed": any(r["resumed"] for r in rows),
        "seconds": round(time.monotonic() - t0, 1),  # of this invocation (a rerun resumes the evaluations)
        "cells": cells(rows),
    }
    # Read again: another invocation may have added its cells while this one evaluated.
    result = merge(_earlier(out, args.fresh), rows, invocation, args.stride, out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(result, indent=2) + "\n")
    rows = result["rows"]
    figures = plot(rows, Path(args.plot))
    print(f"written to {args.out}, {', '.join(map(str, figures))}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
