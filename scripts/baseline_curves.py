"""The learning-curve figure of the results: success and progress on val against training steps for NoMap and
OracleMap (Occ+Obj), from their shipped cards (docs/models/<name>.json, written by `mjhot train <name>
--export`), to docs/models/baselines_curve.png.

    python scripts/baseline_curves.py [--names nomap oraclemap-occobj]
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from policies.learned.cards import write_baselines_curve

ROOT = Path(__file__).resolve().parents[1]


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--names", nargs="+", default=["nomap", "oraclemap-occobj"])
    p.add_argument("--out", default=str(ROOT / "docs/models/baselines_curve.png"))
    args = p.parse_args(argv)
    cards = {}
    for name in args.names:
        path = ROOT / "docs/models" / f"{name}.json"
        if not path.exists():
            raise SystemExit(f"{path} is missing: train and ship it first (mjhot train {name} --export)")
        cards[name] = json.loads(path.read_text())
    write_baselines_curve(cards, Path(args.out))
    print(args.out)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
