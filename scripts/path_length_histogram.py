"""Histograms of the reference path length G_ref per episode set (the paper's appendix Fig. 2 style).

    python scripts/path_length_histogram.py            # every shipped test set -> docs/media/path_lengths.png
    python scripts/path_length_histogram.py --sets standard large_harder --bin 5 --out /tmp/h.png

Writes the PNG (one panel per set, bins of ``--bin`` metres, the median marked) and, beside it, a JSON with
the counts, the summary statistics, the command, the machine, the time and the code version.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import cv2
import numpy as np

ROOT = Path(__file__).resolve().parent.parent
DEFAULT_SETS = ("standard", "large_default", "large_hard", "large_harder")
PANEL_W, PANEL_H, MARGIN = 520, 260, 48


def _text(img: np.ndarray, s: str, org: tuple[int, int], scale: float = 0.45, color=(40, 40, 40)) -> None:
    cv2.putText(img, s, org, cv2.FONT_HERSHEY_SIMPLEX, scale, color, 1, cv2.LINE_AA)


def draw_panel(name: str, lengths: np.ndarray, edges: np.ndarray) -> np.ndarray:
    """One histogram panel (BGR) with x ticks in metres, y ticks in episodes and the median as a line."""
    counts, _ = np.histogram(lengths, bins=edges)
    img = np.full((PANEL_H, PANEL_W, 3), 255, np.uint8)
    x0, y0, x1, y1 = MARGIN, 28, PANEL_W - 16, PANEL_H - 36  # plot area
    top = max(1, int(counts.max()))
    cv2.rectangle(img, (x0, y0), (x1, y1), (160, 160, 160), 1)
    span = edges[-1] - edges[0]

    def px(v: float) -> int:
        return int(round(x0 + (v - edges[0]) / span * (x1 - x0)))

    for c, lo, hi in zip(counts, edges[:-1], edges[1:], strict=True):
        if c:
            h = int(round(c / top * (y1 - y0)))
            cv2.rectangle(img, (px(lo) + 1, y1 - h), (px(hi) - 1, y1), (180, 120, 60), -1)
    step = max(1, int(np.ceil(len(edges) / 8)))
    for v in edges[::step]:
        cv2.line(img, (px(v), y1), (px(v), y1 + 4), (80, 80, 80), 1)
        _text(img, f"{v:.0f}", (px(v) - 10, y1 + 18), 0.4)
    for frac in (0.0, 0.5, 1.0):
        y = int(round(y1 - frac * (y1 - y0)))
        _text(img, f"{frac * top:.0f}", (8, y + 4), 0.4)
    med = float(np.median(lengths))
    cv2.line(img, (px(med), y0), (px(med), y1), (40, 40, 200), 1)
    _text(img, f"{name}: {len(lengths)} episodes, median {med:.1f} m", (x0, 18), 0.5)
    _text(img, "reference path length G_ref (m)", (x0 + 120, PANEL_H - 6), 0.4)
    return img


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sets", nargs="+", default=list(DEFAULT_SETS), help="shipped set names or json.gz paths")
    ap.add_argument("--bin", type=float, default=10.0, help="bin width in metres (default 10)")
    ap.add_argument("--out", type=Path, default=ROOT / "docs" / "media" / "path_lengths.png")
    args = ap.parse_args(argv)
    if not args.bin > 0:
        ap.error(f"--bin must be > 0 m, got {args.bin}")
    sys.path.insert(0, str(ROOT))
    from mjhot.bench.common import code_version, machine_info, utc_now
    from mjhot.episodes.dataset import load_dataset

    lengths = {}
    for name in args.sets:
        ds = load_dataset(name)
        lengths[ds.name] = np.array([e.reference_path_length for e in ds.episodes], dtype=float)
    hi = max(float(v.max()) for v in lengths.values())
    edges = np.arange(0.0, np.ceil(hi / args.bin) * args.bin + args.bin / 2, args.bin)  # one x axis for all
    panels = [draw_panel(name, v, edges) for name, v in lengths.items()]
    cols = 2 if len(panels) > 1 else 1
    rows = -(-len(panels) // cols)
    sheet = np.full((rows * PANEL_H, cols * PANEL_W, 3), 255, np.uint8)
    for i, p in enumerate(panels):
        r, c = divmod(i, cols)
        sheet[r * PANEL_H : (r + 1) * PANEL_H, c * PANEL_W : (c + 1) * PANEL_W] = p
    args.out.parent.mkdir(parents=True, exist_ok=True)
    if not cv2.imwrite(str(args.out), sheet):
        raise SystemExit(f"could not write {args.out}")
    record = {
        "figure": "path_lengths",
        "command": "python scripts/path_length_histogram.py " + " ".join(argv if argv is not None else sys.argv[1:]),
        **machine_info(),
        **code_version(),
        "when": utc_now(),
        "bin_m": args.bin,
        "edges_m": edges.tolist(),
        "sets": {
            name: {
                "episodes": len(v),
                "counts": np.histogram(v, bins=edges)[0].tolist(),
                "median_m": round(float(np.median(v)), 2),
                "mean_m": round(float(v.mean()), 2),
                "min_m": round(float(v.min()), 2),
                "max_m": round(float(v.max()), 2),
            }
            for name, v in lengths.items()
        },
    }
    side = args.out.with_suffix(".json")
    side.write_text(json.dumps(record, indent=2) + "\n")
    for name, s in record["sets"].items():
        print(f"{name}: {s['episodes']} episodes, G_ref median {s['median_m']} m (min {s['min_m']}, max {s['max_m']})")
    print(f"wrote {args.out} and {side}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
