"""Model cards: a markdown page per shipped checkpoint (docs/models/<module>.md) with a learning-curve PNG,
written from the card `mjhot train --export` stores in the checkpoint (nothing typed by hand)."""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

import cv2
import numpy as np

TITLES = {
    "closeness": 'F_O, the object-closeness CNN (`closeness="cnn"`)',
    "exploration": 'The exploration CNN (`scorer="cnn"`)',
    "autoencoder": 'F_A, the auto-encoder whose latent is the node feature (`encoder="autoencoder"`)',
}


def _checkpoint_text(checkpoint: Path) -> str:
    """Where the card's checkpoint is: its path in the repository when it is in it (a shipped one,
    `policies/learned/checkpoints/<name>`), else the path it was written to (a candidate kept elsewhere)."""
    checkpoint = Path(checkpoint).resolve()
    root = Path(__file__).resolve().parents[2]
    return str(checkpoint.relative_to(root)) if checkpoint.is_relative_to(root) else str(checkpoint)


def _code_text(code: dict) -> str:
    """The commit a run trained at (its first invocation's), the later ones of a resumed run, and how many
    invocations ran before runs recorded their code (`sb3_run.runs_code`)."""
    text = f"commit {code.get('commit')}{' (with uncommitted changes)' if code.get('dirty') else ''}"
    later = code.get("commits", [])[1:]
    text += f", resumed at {', '.join(map(str, later))}" if later else ""
    n = code.get("unrecorded", 0)
    if n and code.get("stand_in"):
        return text + f" (the export's: the run's {n} invocation{'s' if n > 1 else ''} did not record their code)"
    return text + (f" ({n} earlier invocation{'s' if n > 1 else ''} did not record their code)" if n else "")


def _curve_series(name: str, curve: list[dict]) -> dict[str, list[float]]:
    series: dict[str, list[float]] = {"train loss": [c["train_loss"] for c in curve]}
    if name == "closeness":
        series["val MAE (in view)"] = [c["val"]["cnn"]["mae_in_view"] or 0.0 for c in curve]
        series["val F1 at F_O^th"] = [c["val"]["cnn"]["pick"]["f1"] for c in curve]
    elif name == "exploration":
        series["val Pearson r"] = [c["val"]["pearson"] or 0.0 for c in curve]
    else:
        series["val weighted MSE"] = [c["val"]["weighted_mse"] for c in curve]
    return series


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


def _data_line(d: dict) -> str:
    agents = ", ".join(f"{v} {k}" for k, v in d["agents"].items())
    return (
        f"{d['frames']:,} frames from {d['episodes']} episodes in {d['houses']} houses of "
        f"{', '.join(d['datasets'])} (split {', '.join(d['splits'])}; "
        f"episode generator {', '.join(d['generator_versions'])}; "
        f"frames schema {d['schema_version']}; {d['resolution']} x {d['resolution']} px; visuals "
        f"{', '.join(d['visuals'])}; episodes played by {agents}), folders {', '.join(d['folders'])}"
    )


def _quality(name: str, val: dict) -> list[str]:
    if name == "closeness":
        rows = [
            "| on val frames | MAE (all) | MAE (in view) | P / R / F1 at F_O^th | P / R / F1 of found (> 0.1) |",
            "|---|---|---|---|---|",
        ]
        who_key = [("closeness CNN (raw scores)", "cnn"), ("closeness CNN, calibrated on val", "cnn_calibrated")]
        who_key.append(("colour module (HTP's default)", "colour_module"))
        for who, key in who_key:
            if key not in val:
                continue
            q = val[key]
            p, f = q["pick"], q["found"]
            rows.append(
                f"| {who} | {q['mae']:.4f} | {q['mae_in_view']:.4f} | {p['precision']:.3f} / {p['recall']:.3f} / "
                f"{p['f1']:.3f} | {f['precision']:.3f} / {f['recall']:.3f} / {f['f1']:.3f} |"
            )
        rows.append("")
        rows.append(
            f"F_O^th = {val['pick_threshold']} (HTP's pick threshold for R = 1.5 m); {val['cnn']['pick']['positives']} "
            f"(frame, object) pairs closer than it and {val['cnn']['found']['positives']} in view within 4.5 m, "
            f"of {val['frames']} frames with distractors present."
        )
        if "calibration" in val:
            cal = val["calibration"]
            rows.append("")
            rows.append(
                f"Calibration (fitted on these val frames by F1, so the calibrated row is optimistic; the test sets "
                f"are the check): raw scores {cal['thresholds']} map onto HTP's thresholds {cal['targets']}, "
                "linearly in between."
            )
        return rows
    if name == "exploration":
        return [
            "| on val frames | Pearson r (all sectors) | r (sectors with a frontier) | MAE | MAE of the mean |",
            "|---|---|---|---|---|",
            f"| exploration CNN | {val['pearson']} | {val['pearson_with_frontier']} | {val['mae']} "
            f"| {val['mae_of_the_mean']} |",
        ]
    return [
        "| on val frames | reconstruction MSE | weighted MSE (lambda = 2 on object pixels) |",
        "|---|---|---|",
        f"| auto-encoder | {val['mse']} | {val['weighted_mse']} |",
    ]


def write_card(name: str, card: dict, checkpoint: Path, path: Path) -> None:
    path = Path(path)
    curve_png = path.with_name(f"{name}_curve.png")
    plot_curves(_curve_series(name, card["learning_curve"]), curve_png)
    code = card.get("code", {})
    lines = [
        f"# {TITLES[name]}",
        "",
        "Written by `mjhot train --export` from the checkpoint's own card; do not edit by hand.",
        "",
        f"- Command: `{card.get('command', '?')}`",
        f"- Checkpoint: `{_checkpoint_text(checkpoint)}`, "
        f"{checkpoint.stat().st_size / 1e6:.2f} MB (float16), {card['parameters']:,} parameters",
        f"- CPU inference: {card['cpu_inference_ms']} ms per frame (one thread, batch 1)",
        f"- Training: {card['epochs']} epochs, {card['steps']:,} steps of batch {card['batch']}",
        f"- Train data: {_data_line(card['train_data'])}",
        f"- Val data: {_data_line(card['val_data'])}",
        f"- Code: {_code_text(code)}",
        "",
        "## Quality on val",
        "",
        *_quality(name, card["val"]),
        "",
        "## Learning curve",
        "",
        f"![learning curve]({curve_png.name})",
        "",
        "| epoch | train loss | val |",
        "|---|---|---|",
    ]
    for c in card["learning_curve"]:
        v = c["val"]
        short = (
            json.dumps({k: x for k, x in v.items() if k in ("pearson", "mse", "weighted_mse")})
            if name != "closeness"
            else (
                f"MAE in view {v['cnn']['mae_in_view']}, F1 at F_O^th {v['cnn']['pick']['f1']}, "
                f"F1 found {v['cnn']['found']['f1']}"
            )
        )
        lines.append(f"| {c['epoch']} | {c['train_loss']} | {short} |")
    if name == "autoencoder" and card.get("reconstructions"):
        lines += [
            "",
            "## Val inputs (top) and reconstructions (bottom)",
            "",
            f"![reconstructions]({card['reconstructions']})",
        ]
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text("\n".join(lines) + "\n")


def write_objectnav_card(card: dict, checkpoint: Path, path: Path) -> None:
    """The card of the PPO object-navigation policy (`policies.learned.objectnav.export`)."""
    from policies.learned import store

    path = Path(path)
    curve_png = path.with_name(f"{path.stem}_curve.png")  # beside its card: a candidate has its own
    train, val = card["train_curve"], card["val_curve"]
    series, xs = {}, {}
    if train:
        series["train success (last 100 episodes)"] = [r["success"] for r in train]
        series["train return"] = [r["return"] for r in train]
        xs["train success (last 100 episodes)"] = xs["train return"] = [r["steps"] for r in train]
    series["val success"] = [r["success"] for r in val]
    series["val SPL"] = [r["spl"] for r in val]
    xs["val success"] = xs["val SPL"] = [r["steps"] for r in val]
    plot_curves(series, curve_png, xs=xs, x_label=f"env steps 0 .. {card['steps']:,}")
    s, code, last = card["settings"], card.get("code", {}), card["val"]
    runs = card.get("runs", [])
    imitated = card.get("imitation") or []
    houses = f" (its first {s['houses']} houses)" if s["houses"] else ""
    lstm = s.get("lstm_hidden", 0)
    algorithm = f"sb3-contrib RecurrentPPO (an LSTM of {lstm} units)" if lstm else "SB3 PPO"
    stem = checkpoint.stem
    title = (
        '# The object-navigation policy (`object_nav="ppo"`)'
        if stem == store.default_stem("objectnav")
        else f"# A candidate object-navigation policy, `{stem}` "
        f'(`object_nav={{"name": "ppo", "checkpoint": "{stem}"}}`)'
    )
    training = (
        f"- Training: {algorithm}, "
        f"{card['steps']:,} env steps, {s['workers']} workers x {s['n_steps']} steps a rollout, "
        f"mini-batch {s['batch']}, {s['epochs']} epochs an update, lr {s['lr']}, gamma {s['gamma']}, entropy "
        f"{s['ent_coef']}; {card['minutes']} minutes over {len(runs)} invocation(s) on "
        f"{', '.join(sorted({r['device'] for r in runs})) or '?'}"
        if card["steps"]
        else f"- Training: DAgger alone (below), {s['workers']} env workers; no PPO step"
    )
    lines = [
        title,
        "",
        "Written by `mjhot train objectnav --export` from the checkpoint's own card; do not edit by hand.",
        "",
        f"- Command: `{card.get('command', '?')}`",
        f"- Checkpoint: `{_checkpoint_text(checkpoint)}`, "
        f"{checkpoint.stat().st_size / 1e6:.2f} MB (float16, the policy alone), {card['parameters']:,} parameters",
        f"- CPU inference: {card['cpu_inference_ms']} ms per step (one thread, batch 1)",
        training,
        *(
            [
                f"- Started from an exported policy of {card['init']['steps']:,} env steps "
                f"(`{card['init']['command']}`, "
                f"sha {card['init']['sha']}, val success {card['init']['val_sampled']['success']:.3f} sampling); "
                f"the env steps here are this run's, {card['init']['steps'] + card['steps']:,} in all"
            ]
            if card.get("init")
            else []
        ),
        *(
            [
                f"- Imitation before PPO: DAgger from the geodesic expert (`policies.learned.imitation`: privileged, "
                f"train houses only), {s['imitation_frames']:,} expert-labelled env steps over "
                f"{s['imitation_rounds']} rounds ({sum(r['minutes'] for r in imitated):.1f} minutes; images "
                f"shifted by up to {s.get('imitation_shift', 0)} px in the fit); "
                + (
                    f"PPO starts from the policy of the last round; {s['imitation_frames'] + card['steps']:,} env "
                    "steps in all"
                    if card["steps"]
                    else "no PPO after it (`--steps 0`): the shipped policy is the last round's"
                )
            ]
            if imitated
            else []
        ),
        f"- Train episodes: {s['per_house']} starts 1-5 m (geodesic) from an object in each house of `{s['train']}`"
        f"{houses}, {_STARTS_WORDS[s.get('starts', 'any')]}; "
        f"{s['resolution']} x {s['resolution']} px RGB-D; episodes end on success or after {s['max_steps']} steps",
        f"- Val episodes: {s['val_per_house']} per house of `{s['val']}` (the same starts as the train episodes), "
        f"{_seeds_words(s.get('val_seeds', 1))}, actions sampled from a seeded generator (as HTP acts); at export "
        "the shipped weights again, sampling and taking the most probable action, and sampling from the other "
        "kind of starts",
        f"- Machine: {card.get('machine', {}).get('machine')}; code: {_code_text(code)}",
        "",
        "## Quality on val",
        "",
        "| policy | env steps | val episodes | success | SPL | mean steps |",
        "|---|---|---|---|---|---|",
        *[
            f"| {who} | {r['steps']:,} | {r['episodes']} | {r['success']:.3f} | {r['spl']:.3f} "
            f"| {r['mean_steps']:.1f} |"
            for who, r in (
                ("sampled actions, the run's float32 weights (the curve below)", last),
                ("sampled actions, the shipped float16 weights (HTP's default)", card["val_sampled"]),
                ("the most probable action, the shipped weights", card["val_argmax"]),
                *(
                    (f"sampled actions, the shipped weights, val starts {_STARTS_WORDS[k]}", r)
                    for k, r in (card.get("val_sampled_by_starts") or {}).items()
                    if k != s.get("starts", "any")
                ),
            )
        ],
        "",
        "## Learning curve",
        "",
        f"![learning curve]({curve_png.name})",
        "",
        *(
            [
                "DAgger rounds (before PPO; frames: the expert-labelled env steps of all rounds so far; agreement: "
                "the policy's most probable move against the expert's on those frames):",
                "",
                "| round | beta | frames | agreement | val success | val SPL |",
                "|---|---|---|---|---|---|",
                *[
                    f"| {r['round'] + 1} | {r['beta']:g} | {r['frames_in_all']:,} | {r['agreement']:.3f} "
                    f"| {r['val']['success']:.3f} | {r['val']['spl']:.3f} |"
                    for r in imitated
                ],
                "",
                "PPO (env steps of PPO alone):",
                "",
            ]
            if imitated
            else []
        ),
        "| env steps | val success | val SPL |",
        "|---|---|---|",
        *[f"| {r['steps']:,} | {r['success']:.3f} | {r['spl']:.3f} |" for r in val],
    ]
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text("\n".join(lines) + "\n")
    keys = ("command", "steps", "parameters", "cpu_inference_ms", "minutes", "val", "val_sampled", "val_argmax")
    keys += (
        *(("val_sampled_by_starts",) if card.get("val_sampled_by_starts") else ()),
        *(("imitation",) if card.get("imitation") else ()),
        "settings",
        *(("init",) if card.get("init") else ()),
    )
    _write_record(card, "objectnav", keys, checkpoint, path)


_STARTS_WORDS = {
    "any": "any heading",
    "in_view": "the object in sight and in the picture (HTP's hand-over)",
}


def _seeds_words(seeds: int) -> str:
    return "once each" if seeds == 1 else f"each figure the mean over {seeds} sampling seeds"


def write_flat_card(card: dict, checkpoint: Path, path: Path) -> None:
    """The card of a flat baseline (NoMap, OracleMap; `policies.learned.flat_train.export`)."""
    from policies.learned.baselines import baseline

    path = Path(path)
    s, code, runs = card["settings"], card.get("code", {}), card.get("runs", [])
    spec = baseline(s["baseline"])
    curve_png = path.with_name(f"{spec.name}_curve.png")
    train, val = card["train_curve"], card["val_curve"]
    series, xs = {}, {}
    if train:
        series["train return (last 100 episodes)"] = [r["return"] for r in train]
        series["train success (last 100 episodes)"] = [r["success"] for r in train]
        xs["train return (last 100 episodes)"] = xs["train success (last 100 episodes)"] = [r["steps"] for r in train]
    series["val progress"] = [r["progress"] for r in val]
    series["val success"] = [r["success"] for r in val]
    xs["val progress"] = xs["val success"] = [r["steps"] for r in val]
    maps = " + ".join(m.split("/")[-1] for m in spec.maps) or "none"
    # How val was measured: one rule for every row, or (a card measured again by `mjhot train <baseline>
    # --remeasure`, flat_train.remeasure) the run's rule for its rows and the shipped weights' own.
    run_rule = card.get("val_actions", "the most probable action")
    shipped_rule = card.get("val_shipped_actions", run_rule)
    val_rule, run_tag, shipped_tag = run_rule, "", ""
    if shipped_rule != run_rule:
        again = card.get("remeasured", {})
        val_rule = (
            f"the run's rows with {run_rule}; the shipped weights' row with {shipped_rule}, measured again by "
            f"`{again.get('command', '?')}` ({again.get('when', '?')}, code {str(again.get('commit'))[:7]})"
        )
        run_tag, shipped_tag = f", {run_rule}", f", {shipped_rule.split(' from ')[0]}"
    if spec.images:
        inputs = (
            f"{s['resolution']} x {s['resolution']} px RGB-D (the paper: 256 x 256), hand and goal state, previous "
            f"action; ground-truth maps: {maps}"
        )
        count, unit = "env steps", "env steps"
    else:  # OracleMap-Waypoints (policies.learned.waypoints)
        inputs = (
            f"ground-truth maps {maps}, hand and goal state (no images); actions: 100 waypoint bins x "
            f"{{PICKUP, DROP}}, each driven for at most t_k = {s['t_k']} env steps"
        )
        count, unit = "waypoints", f"waypoints (at most {s['t_k']} env steps each)"
    plot_curves(series, curve_png, xs=xs, x_label=f"{count} 0 .. {card['steps']:,}")
    lines = [
        f"# The {spec.label} baseline (`mjhot evaluate --agent {spec.name}`)",
        "",
        f"Written by `mjhot train {spec.name} --export` from the checkpoint's own card; do not edit by hand.",
        "",
        f"- Command: `{card.get('command', '?')}`",
        f"- Checkpoint: `{_checkpoint_text(checkpoint)}`, "
        f"{checkpoint.stat().st_size / 1e6:.2f} MB (float16, the policy alone), {card['parameters']:,} parameters",
        f"- CPU inference: {card['cpu_inference_ms']} ms per step (one thread, batch 1, LSTM state carried)",
        f"- Inputs: {inputs}",
        f"- Training: sb3-contrib RecurrentPPO (LSTM {s['lstm_hidden']}), **{card['steps']:,} {unit}** (the "
        f"paper: about 40M env steps), {s['workers']} workers x {s['n_steps']} steps a rollout, "
        f"mini-batch {s['batch']}, "
        f"{s['epochs']} epochs an update, lr {s['lr']}, gamma {s['gamma']}, entropy {s['ent_coef']}; "
        f"{card['minutes']} minutes over {len(runs)} invocation(s) on "
        f"{', '.join(sorted({r['device'] for r in runs})) or '?'}",
        f"- Train episodes: `{s['train']}` (train split, default level), each cut at {s['max_steps']} steps "
        "(the benchmark's T is 2,500)",
        f"- Val episodes: the first episode of each of {len(card['val_houses'])} houses of `{s['val']}` "
        f"({', '.join(card['val_houses'])}), {val_rule}, cut at {s['max_steps']} steps",
        f"- Machine: {card.get('machine', {}).get('machine')}; code: {_code_text(code)}",
        "",
        "## Quality on val",
        "",
        f"| policy | {count} | val episodes | success | progress | SPL | share of targets picked | mean env steps |",
        "|---|---|---|---|---|---|---|---|",
        *[
            f"| {who} | {r['steps']:,} | {r['episodes']} | {r['success']:.3f} | {r['progress']:.3f} "
            f"| {r['spl']:.3f} | {r['picked']:.2f} | {r['mean_steps']:.1f} |"
            for who, r in (
                (f"the run's float32 weights (the curve below){run_tag}", card["val"]),
                (f"the shipped float16 weights{shipped_tag}", card["val_shipped"]),
            )
        ],
        "",
        "## Learning curve",
        "",
        f"![learning curve]({curve_png.name})",
        "",
        f"| {count} | val success | val progress | val SPL |",
        "|---|---|---|---|",
        *[f"| {r['steps']:,} | {r['success']:.3f} | {r['progress']:.3f} | {r['spl']:.3f} |" for r in val],
    ]
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text("\n".join(lines) + "\n")
    keys = ("command", "steps", "parameters", "cpu_inference_ms", "minutes", "val", "val_shipped", "val_curve")
    again = tuple(k for k in ("val_actions", "val_shipped_actions", "remeasured") if k in card)
    _write_record(card, spec.name, (*keys, *again, "settings"), checkpoint, path)
    if spec.name in CURVE_BASELINES:  # the figure that shows this card beside the other: current with it
        refresh_baselines_curve(path.parent)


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


def write_baselines_curve(cards: dict[str, dict], path: Path) -> None:
    """Success and progress on val against training steps for the flat baselines in ``cards`` (name -> card
    JSON, `write_flat_card`'s), on one 0..1 axis: the learning-curve figure of the results."""
    from policies.learned.baselines import baseline

    series, xs = {}, {}
    for name, card in cards.items():
        label = baseline(name).label
        for key in ("success", "progress"):
            series[f"{label}: val {key}"] = [r[key] for r in card["val_curve"]]
            xs[f"{label}: val {key}"] = [r["steps"] for r in card["val_curve"]]
    steps = max(max(x) for x in xs.values())
    plot_curves(series, Path(path), xs=xs, x_label=f"env steps 0 .. {steps:,}", y_range=(0.0, 1.0))


def _write_record(card: dict, module: str, keys: tuple[str, ...], checkpoint: Path, path: Path) -> None:
    """The card's figures as JSON beside its markdown (what the README's models table and test_shipped read),
    tied to the checkpoint file by its sha and to the code that made it."""
    code = card.get("code", {})
    record = {k: card[k] for k in keys}
    record.update(
        module=module,
        checkpoint=checkpoint.name,
        checkpoint_sha=hashlib.sha256(checkpoint.read_bytes()).hexdigest()[:16],
        machine=card.get("machine", {}).get("machine"),
        when=card.get("machine", {}).get("when"),
        commit=code.get("commit"),
        dirty=code.get("dirty"),
        code_id=code.get("code_id"),
        **{k: code[k] for k in ("commits", "unrecorded", "stand_in") if k in code},  # a resumed run's later commits
        checkpoint_bytes=checkpoint.stat().st_size,
    )
    path.with_suffix(".json").write_text(json.dumps(record, indent=2) + "\n")


def _moving_mean(values: list[float], window: int) -> list[float]:
    v = np.asarray(values, dtype=np.float64)
    c = np.cumsum(np.insert(v, 0, 0.0))
    lo = np.maximum(np.arange(1, len(v) + 1) - window, 0)
    return list((c[1:] - c[lo]) / (np.arange(1, len(v) + 1) - lo))


def _gcn_actor(settings: dict) -> str:
    """What the GCN's actor ran, from its training settings (the first GCN's card predates both keys)."""
    features = "F_A node features" + (" and distances to the frontiers" if settings.get("distances") else "")
    others = {
        "paper": "the learned closeness F_O and PPO object navigation, as HTP-GCN",
        "colour": "colour closeness, servo object navigation",
    }[settings.get("composition", "colour")]
    return f"{features}, {others}"


def write_gcn_card(card: dict, checkpoint: Path, path: Path) -> None:
    """The card of the GCN exploration scorer (`policies.learned.gcn_train.export`)."""
    path = Path(path)
    curve_png = path.with_name(f"{path.stem}_curve.png")
    train = card["train_curve"]
    window = 20
    steps = [r["steps"] for r in train]
    series = {
        f"train: share of the K + 2 objects found (mean of {window} episodes)": _moving_mean(
            [r["found"] / r["objects"] for r in train], window
        ),
        f"train return (mean of {window} episodes)": _moving_mean([r["return"] for r in train], window),
    }
    with_loss = [r for r in train if r["loss"] is not None]
    xs = {k: steps for k in series}
    if with_loss:
        series["TD loss (mean of 20 episodes)"] = _moving_mean([r["loss"] for r in with_loss], window)
        xs["TD loss (mean of 20 episodes)"] = [r["steps"] for r in with_loss]
    plot_curves(series, curve_png, xs=xs, x_label=f"env steps 0 .. {card['steps']:,}")
    s, code, val, runs = card["settings"], card.get("code", {}), card["val"], card.get("runs", [])
    lines = [
        '# The GCN exploration scorer (`scorer="gcn"`, HTP-GCN)',
        "",
        "Written by `mjhot train gcn --export` from the checkpoint's own card; do not edit by hand.",
        "",
        f"- Command: `{card.get('command', '?')}`",
        f"- Checkpoint: `{_checkpoint_text(checkpoint)}`, "
        f"{checkpoint.stat().st_size / 1e6:.2f} MB (float16), {card['parameters']:,} parameters: three GCNConv "
        f"layers of {s['hidden']} and a two-layer head, one Q-value per node-direction",
        f"- CPU inference: {card['cpu_inference_ms']} ms per scorer call on a {card['graph_nodes']}-node graph "
        "(one thread)",
        f"- Training: Q-learning in HTP ({_gcn_actor(s)}), "
        f"{card['steps']:,} env steps, {card['updates']:,} updates of {s['batch']} graphs, {card['episodes']} "
        f"episodes of at most {s['episode_steps']} steps from `{s['dataset']}`; a decision every "
        f"{s['decide_every']} exploring steps"
        f"{', each held until the next' if s.get('held_decisions') else ''}, gamma {s['gamma']} per decision, "
        f"replay {s['buffer']:,}, target "
        f"network every {s['target_every']} updates, lr {s['lr']}, epsilon {s['epsilon_start']} -> "
        f"{s['epsilon_end']} over {s['epsilon_steps']:,} steps; reward +{s['found_bonus']} per object newly in "
        f"view within 5 m, +{s['success_bonus']} when all K + 2 are found, {s['slack']} a step; "
        f"{card['minutes']} minutes over {len(runs)} invocation(s) on "
        f"{', '.join(sorted({r['device'] for r in runs})) or '?'}",
        f"- Machine: {card.get('machine', {}).get('machine')}; code: {_code_text(code)}",
        "",
        "## Quality on val",
        "",
        f"Objects (of the K + 2: targets, container, goal) first seen in view within 5 m, per 1,000 steps, on "
        f"{val['gcn']['episodes']} episodes of `{val['dataset']}` (the first {s['val_per_house']} of each of "
        f"{s['val_episodes']} houses, small to large), each cut at {val['episode_steps']} steps or when all are "
        "found; the same episodes, seeds and modules with the nearest-frontier scorer beside it:",
        "",
        "| scorer | episodes | steps | objects found | found per 1,000 steps | all found |",
        "|---|---|---|---|---|---|",
        *[
            f"| {who} | {r['episodes']} | {r['steps']:,} | {r['found']} | {r['found_per_1000_steps']:.2f} "
            f"| {r['all_found']} |"
            for who, r in (("GCN (greedy)", val["gcn"]), ("nearest frontier", val["nearest_frontier"]))
        ],
        "",
        "## Training curve",
        "",
        f"![training curve]({curve_png.name})",
    ]
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text("\n".join(lines) + "\n")
    keys = ("command", "steps", "updates", "episodes", "parameters", "cpu_inference_ms", "minutes", "val")
    _write_record(card, "gcn", (*keys, "settings"), checkpoint, path)
