"""Choose a learned HTP scorer's distance weight on val houses and print the choice.

`policies.htp.exploration.CNNScorer` (HTP-CNN) ranks a node-direction by the exploration CNN's score, and
`GCNScorer` (HTP-GCN) by the GCN's Q-value, minus ``distance_weight`` times the nearest-frontier path
distance (m) to its representative frontier. The paper takes the highest score alone; a weight of 0 does
that, a large one is the nearest frontier again. Each weight runs HTP with the scorer's preset (``cnn`` or
``gcn``) and that weight on the same ``val_mini`` episodes (``--stride``, every house); the choice is the
highest success, then SPL. Nothing here looks at a test house.

    python experiments/tune_distance_weight.py --scorer cnn|gcn [--weights ...] [--stride 3] [--workers 2]
        [--out docs/results/val/tune_htp_<scorer>.json]

The runs go to runs/tune_htp_<scorer>/ (a rerun resumes them). Each scorer's default is its choice;
tests/policies/htp/test_learned_modules.py (CNN) and tests/policies/learned/networks/test_gcn.py (GCN) keep them equal.
"""

from __future__ import annotations

import argparse
import json
import os
import time
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")

from policies.htp.calibrate import val_trial  # the HTP run on val_mini of mjhot calibrate's behaviour trials

# The weights tried by default. The CNN's scores are gains in units of 5 m (0.2 per metre prices a metre of
# path at a metre of predicted gain); the GCN's Q-values of one decision differ by about 0.2 between the
# best two node-directions and 0.4-0.8 between all (measured on val_mini), so its weights are smaller.
WEIGHTS = {"cnn": [0.01, 0.05, 0.2, 0.5], "gcn": [0.0, 0.01, 0.03, 0.1]}


def tune(scorer: str, weights: list[float], stride: int, workers: int, runs: Path) -> dict:
    rows = []
    for w in weights:
        if not w >= 0:
            raise ValueError(f"a distance weight is a score per metre, >= 0; got {w}")
        config = {"preset": scorer, "scorer": {"name": scorer, "distance_weight": w}}
        command = f"experiments/tune_distance_weight.py --scorer {scorer} --stride {stride} (distance_weight {w:g})"
        r = {"distance_weight": w, **val_trial(config, runs / f"w{w:g}", stride, workers, command)}
        rows.append(r)
        print(f"  distance_weight={w:g}: success {r['success']:.1f} SPL {r['spl']:.1f} ({r['episodes']} episodes)")
    best = max(rows, key=lambda r: (r["success"], r["spl"]))
    return {
        "scorer": scorer,
        "dataset": "val_mini",
        "stride": stride,
        "chosen": best["distance_weight"],
        "trials": rows,
    }


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--scorer", choices=sorted(WEIGHTS), required=True)
    p.add_argument("--weights", type=float, nargs="+", help="default: " + str(WEIGHTS))
    p.add_argument("--stride", type=int, default=3)
    p.add_argument("--workers", type=int, default=2)
    p.add_argument("--runs", help="where the evaluations go (a rerun resumes); default runs/tune_htp_<scorer>")
    p.add_argument("--out", help="default docs/results/val/tune_htp_<scorer>.json")
    args = p.parse_args()
    from mjhot.bench.common import code_version

    t0 = time.monotonic()
    weights = args.weights or WEIGHTS[args.scorer]
    result = tune(args.scorer, weights, args.stride, args.workers, Path(args.runs or f"runs/tune_htp_{args.scorer}"))
    result.update(seconds=round(time.monotonic() - t0, 1), code=code_version())
    out = Path(args.out or f"docs/results/val/tune_htp_{args.scorer}.json")
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(result, indent=2) + "\n")
    print(f"chosen distance_weight = {result['chosen']:g} (the {args.scorer} scorer's default); written to {out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
