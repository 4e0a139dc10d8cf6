"""Choose HTP-CNN's distance weight on val houses and print the choice.

`policies.htp.exploration.CNNScorer` ranks a node-direction by the exploration CNN's score minus
``distance_weight`` times the nearest-frontier path distance (m) to its representative frontier. The paper
takes the highest score alone; a weight near 0 does that, a large one is the nearest frontier again. Each
weight runs HTP-CNN (the ``cnn`` preset with that weight) on the same ``val_mini`` episodes (``--stride``,
every house); the choice is the highest success, then SPL. Nothing here looks at a test house.

    python scripts/tune_htp_cnn.py [--weights 0.01 0.05 0.2 0.5] [--stride 3] [--workers 2]
        [--out docs/results/val/tune_htp_cnn.json]

The runs go to runs/tune_htp_cnn/ (a rerun resumes them). CNNScorer's default is the choice;
tests/policies/htp/test_learned_modules.py keeps them equal.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")
ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))


def tune(weights: list[float], stride: int, workers: int, runs: Path) -> dict:
    from calibrate_htp import val_trial  # the HTP run on val_mini that calibrate_htp's behaviour trials make

    rows = []
    for w in weights:
        if not w >= 0:
            raise ValueError(f"a distance weight is a score per metre, >= 0; got {w}")
        config = {"preset": "cnn", "scorer": {"name": "cnn", "distance_weight": w}}
        command = f"scripts/tune_htp_cnn.py --stride {stride} (distance_weight {w:g})"
        r = {"distance_weight": w, **val_trial(config, runs / f"w{w:g}", stride, workers, command)}
        rows.append(r)
        print(f"  distance_weight={w:g}: success {r['success']:.1f} SPL {r['spl']:.1f} ({r['episodes']} episodes)")
    best = max(rows, key=lambda r: (r["success"], r["spl"]))
    return {"dataset": "val_mini", "stride": stride, "chosen": best["distance_weight"], "trials": rows}


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--weights", type=float, nargs="+", default=[0.01, 0.05, 0.2, 0.5])
    p.add_argument("--stride", type=int, default=3)
    p.add_argument("--workers", type=int, default=2)
    p.add_argument("--runs", default="runs/tune_htp_cnn", help="where the evaluations go (a rerun resumes)")
    p.add_argument("--out", default="docs/results/val/tune_htp_cnn.json")
    args = p.parse_args()
    from mjhot.bench.common import code_version

    t0 = time.monotonic()
    result = tune(args.weights, args.stride, args.workers, Path(args.runs))
    result.update(seconds=round(time.monotonic() - t0, 1), code=code_version())
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Path(args.out).write_text(json.dumps(result, indent=2) + "\n")
    print(f"chosen distance_weight = {result['chosen']:g} (CNNScorer's default); written to {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
