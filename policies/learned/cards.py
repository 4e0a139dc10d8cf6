"""What the model cards share: a markdown page per shipped checkpoint (docs/models/<module>.md) with a
learning-curve PNG, written from the card `mjhot train NAME --export` stores in the checkpoint (nothing typed
by hand; each trainer's `card_lines` says what its card holds, `policies.learned.training.base.Trainer`)."""

from __future__ import annotations

import json
from pathlib import Path

import cv2
import numpy as np

from policies.learned.baselines.specs import baseline


def checkpoint_text(checkpoint: Path) -> str:
    """Where the card's checkpoint is: its path in the repository when it is in it (a shipped one,
    `policies/learned/checkpoints/<name>`), else the path it was written to (a candidate kept elsewhere)."""
    checkpoint = Path(checkpoint).resolve()
    root = Path(__file__).resolve().parents[2]
    return str(checkpoint.relative_to(root)) if checkpoint.is_relative_to(root) else str(checkpoint)


def code_text(code: dict) -> str:
    """The commit a run trained at (its first invocation's), the later ones of a resumed run, and how many
    invocations ran before runs recorded their code (`policies.learned.training.base.runs_code`)."""
    text = f"commit {code.get('commit')}{' (with uncommitted changes)' if code.get('dirty') else ''}"
    later = code.get("commits", [])[1:]
    text += f", resumed at {', '.join(map(str, later))}" if later else ""
    n = code.get("unrecorded", 0)
    if n and code.get("stand_in"):
        return text + f" (the export's: the run's {n} invocation{'s' if n > 1 else ''} did not record their code)"
    return text + (f" ({n} earlier invocation{'s' if n > 1 else ''} did not record their code)" if n else "")


def plot_curves(
    series: dict[str, list[float]],
    path: Path,
    size: tuple[int, int] = (640, 360),
    xs: dict[str, list[float]] | None = None,
    x_label: str | None = None,
    y_range: tuple[float, float] | None = None,
) -> None:
    """Each series on its own min-max scale (a legend gives each one's range), or all on ``y_range``, against
    the epoch, or against its own ``xs`` (e.g. training steps; all on one shared axis from 0, labelled
    ``x_label``)."""
    w, h = size
    img = np.full((h, w, 3), 255, np.uint8)
    left, right, top, bottom = 50, 20, 20, 40
    cv2.rectangle(img, (left, top), (w - right, h - bottom), (0, 0, 0), 1)
    colours = [(200, 60, 30), (30, 120, 220), (40, 160, 60), (150, 50, 150), (0, 150, 150), (110, 110, 110)]
    n = max(len(v) for v in series.values())
    x_max = max(max(x) for x in xs.values()) if xs else 0.0
    for i, (label, values) in enumerate(series.items()):
        v = np.asarray(values, dtype=np.float64)
        lo, hi = (float(v.min()), float(v.max())) if y_range is None else y_range
        span = hi - lo if hi > lo else 1.0
        if xs:
            frac = np.asarray(xs[label], dtype=np.float64) / max(x_max, 1e-9)
        else:
            frac = np.arange(len(v)) / max(n - 1, 1)
        px = left + frac * (w - left - right)
        ys = h - bottom - (v - lo) / span * (h - top - bottom)
        pts = np.stack([px, ys], axis=1).round().astype(np.int32)
        c = colours[i % len(colours)]
        cv2.polylines(img, [pts], False, c, 2, cv2.LINE_AA)
        for p in pts:
            cv2.circle(img, tuple(int(q) for q in p), 3, c, -1, cv2.LINE_AA)
        cv2.putText(
            img,
            f"{label}: {lo:.3g} .. {hi:.3g}",
            (left + 8, top + 18 + 18 * i),
            cv2.FONT_HERSHEY_SIMPLEX,
            0.45,
            c,
            1,
            cv2.LINE_AA,
        )
    if y_range is not None:
        cv2.putText(img, f"{y_range[1]:g}", (8, top + 5), cv2.FONT_HERSHEY_SIMPLEX, 0.4, (0, 0, 0), 1, cv2.LINE_AA)
        cv2.putText(img, f"{y_range[0]:g}", (8, h - bottom), cv2.FONT_HERSHEY_SIMPLEX, 0.4, (0, 0, 0), 1, cv2.LINE_AA)
    label = x_label if xs else f"epoch 1 .. {n}"
    cv2.putText(img, label, (w // 2 - 60, h - 12), cv2.FONT_HERSHEY_SIMPLEX, 0.45, (0, 0, 0), 1, cv2.LINE_AA)
    path.parent.mkdir(parents=True, exist_ok=True)
    cv2.imwrite(str(path), img[..., ::-1])


def write_baselines_curve(cards: dict[str, dict], path: Path) -> None:
    """Success and progress on val against training steps for the flat baselines in ``cards`` (name -> card
    JSON, `FlatTrainer.write_card`'s), on one 0..1 axis: the learning-curve figure of the results."""
    series, xs = {}, {}
    for name, card in cards.items():
        label = baseline(name).label
        for key in ("success", "progress"):
            series[f"{label}: val {key}"] = [r[key] for r in card["val_curve"]]
            xs[f"{label}: val {key}"] = [r["steps"] for r in card["val_curve"]]
    steps = max(max(x) for x in xs.values())
    plot_curves(series, Path(path), xs=xs, x_label=f"env steps 0 .. {steps:,}", y_range=(0.0, 1.0))


# The flat baselines whose learning curves the results' figure shows together, and the figure beside their cards.
CURVE_BASELINES = ("nomap", "oraclemap-occobj")
BASELINES_CURVE = "baselines_curve.png"


def refresh_baselines_curve(
    folder: Path, out: Path | None = None, names: tuple[str, ...] = CURVE_BASELINES
) -> Path | None:
    """Draw `write_baselines_curve` from the cards (``NAME.json``) of ``names`` in ``folder``, as every
    ``mjhot train <baseline> --export`` or ``--remeasure`` of one of them does; returns the figure's path, or
    None while a card is missing (the figure waits for both).

    :param folder: where the cards are (docs/models/).
    :param out: the PNG (default ``folder / BASELINES_CURVE``).
    :param names: the baselines shown.
    """
    paths = [Path(folder) / f"{name}.json" for name in names]
    if not all(p.exists() for p in paths):
        return None
    out = Path(out) if out is not None else Path(folder) / BASELINES_CURVE
    write_baselines_curve({name: json.loads(p.read_text()) for name, p in zip(names, paths, strict=True)}, out)
    return out
