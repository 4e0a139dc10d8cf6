"""The results blocks: agents' results (`mjhot evaluate`, `mjhot compare` JSONs under docs/results/) and the
learned modules' cards (docs/models/), as the README and docs/results.md show them."""

from __future__ import annotations

import json
from pathlib import Path

from mjhot.metrics import TABLE_COLUMNS, format_cell
from mjhot.stats import house_interval
from policies.htp.config import PRESETS
from policies.learned.store import default_stem
from policies.report.provenance import ROOT, made, sources_line

OBJECT_NAV = default_stem("objectnav")  # the object-nav checkpoint HTP loads unless a row's config names one
OBJECTNAV_STARTS = {"any": ("facing any way", "any-heading"), "in_view": ("the object in view", "in-view")}

COLUMNS = TABLE_COLUMNS


SET_ORDER = ("standard", "large_default", "large_hard", "large_harder")


AGENT_ORDER = {"oracle": 0, "htp-nearest": 1, "htp-nearest-paper": 2, "htp-cnn": 3, "htp-gcn": 4, "htp-potential": 5}


# The paper's learned baselines, in the order of its Table 2.
BASELINE_NAMES = {
    "oraclemap-occ": "OracleMap (Occ)",
    "oraclemap-occobj": "OracleMap (Occ+Obj)",
    "oraclemap-waypoints": "OracleMap-Waypoints",
    "nomap": "NoMap",
}


HTP_NAMES = {
    "htp-nearest": "HTP-NearestFrontier",
    "htp-nearest-paper": "HTP-NearestFrontier (paper)",
    "htp-cnn": "HTP-CNN",
    "htp-gcn": "HTP-GCN",
    "htp-potential": "HTP-Potential",
    "htp-oracle-scorer": "HTP with the oracle scorer (privileged)",  # the label of its paired runs
}


# The appendix A.1 ablations (HTP's presets of the same names), in the order of the paper's appendix Fig. 1,
# as a row's label goes on after its variant's name.
ABLATIONS = {
    "no_graph": " w/o graph",
    "random_closeness": " - random closeness scores",
    "random_exploration": " - random exploration scores",
    "random_object_nav": " - random object navigation (50%)",
}


# The variants ablated (the preset an ablation starts from): the agent of the full variant's row, its name.
ABLATION_BASES = {"nearest_frontier": ("htp-nearest", "HTP-NearestFrontier"), "gcn": ("htp-gcn", "HTP-GCN")}


def _world(d: dict) -> str:
    """The look and the distractors a run had (runs from before either existed: flat, none)."""
    cfg = d.get("config", {})
    distractors = cfg.get("distractors", "distractors" in cfg)
    return f"{cfg.get('visuals', 'flat')}, {'distractors' if distractors else 'no distractors'}"


def _table(rows: list[tuple[str, dict]]) -> str:
    """Paper-style rows (label, evaluation summary), then the command, machine and time of each."""
    if not rows:
        return "(no results yet)"
    lines = [
        "| agent | dataset | world | episodes | " + " | ".join(COLUMNS) + " |",
        "|---|---|---|---|" + "---|" * len(COLUMNS),
    ]
    for name, d in rows:
        vals = [format_cell(c, d[c]) for c in COLUMNS]
        lines.append(f"| {name} | {d['dataset']} | {_world(d)} | {d['episodes']} | " + " | ".join(vals) + " |")
    lines += ["", sources_line([d for _, d in rows], "docs/results/")]
    return "\n".join(lines)


def _summaries(prefix: str) -> dict[str, dict]:
    return {p.stem[len(prefix) :]: json.loads(p.read_text()) for p in (ROOT / "docs/results").glob(f"{prefix}*.json")}


def _by_set(found: dict[str, dict]) -> list[tuple[str, dict]]:
    """Rows by set (in ``SET_ORDER``), then the benchmark's world before its variants (flat, no distractors)."""
    order = {name: i for i, name in enumerate(SET_ORDER)}

    def key(kv: tuple[str, dict]) -> tuple:
        d = kv[1]
        agent = AGENT_ORDER.get(d["agent"], 99)
        return (
            order.get(d["dataset"], 99),
            d["dataset"],
            _world(d) != "realistic, distractors",
            _world(d),
            agent,
            kv[0],
        )

    return [(d["agent"], d) for _, d in sorted(found.items(), key=key)]


def results_block(_: dict) -> str:
    return _table(_by_set(_summaries("oracle_")))


def _object_nav_checkpoint(d: dict) -> str:
    """The object-nav checkpoint a run's HTP agent loaded: the default's stem or the stem its configuration
    names (``--agent-kwargs '{"config": {"object_nav": {"name": "ppo", "checkpoint": ...}}}'``)."""
    spec = ((d.get("agent_kwargs") or {}).get("config") or {}).get("object_nav")
    return str(spec.get("checkpoint") or OBJECT_NAV) if isinstance(spec, dict) else OBJECT_NAV


def _label(d: dict) -> str:
    """A row's agent as the tables name it, with a candidate object-nav checkpoint when it ran one."""
    name = BASELINE_NAMES.get(d["agent"], HTP_NAMES.get(d["agent"], d["agent"]))
    nav = _object_nav_checkpoint(d)
    return name if nav == OBJECT_NAV else f"{name}, object-nav {nav}"


def htp_block(_: dict) -> str:
    return _table([(_label(d), d) for _, d in _by_set(_summaries("htp_"))])


def _card(name: str) -> dict | None:
    path = ROOT / "docs/models" / f"{name}.json"
    return json.loads(path.read_text()) if path.exists() else None


def _budget(agent: str, object_nav: str = OBJECT_NAV) -> str:
    """What a row's agent was trained with, from the shipped checkpoints' cards (``object_nav``: the card
    of the object-nav checkpoint it ran)."""
    if agent == "oracle":
        return "none (ground truth)"
    if agent == "htp-nearest":
        return "none (colour thresholds fit on train / val)"
    if agent in BASELINE_NAMES:
        card = _card(agent)
        if card is None:
            return "?"
        unit = "waypoints" if agent == "oraclemap-waypoints" else "env steps"
        return f"{card['steps']:,} {unit} (RecurrentPPO; the paper: ~40M)"
    parts = []
    nav = _card(object_nav)
    if nav is not None:
        total = nav["steps"] + (nav.get("init") or {}).get("steps", 0)
        imitated = int(nav.get("settings", {}).get("imitation_frames", 0))
        parts.append(
            (
                f"object-nav {imitated:,} env steps of DAgger, then {total:,} of PPO"
                if total
                else f"object-nav {imitated:,} env steps of DAgger"
            )
            if imitated
            else f"object-nav {total:,} env steps (PPO)"
        )
    if agent == "htp-gcn" and (gcn := _card("gcn")) is not None:
        parts.append(f"GCN {gcn['steps']:,} env steps (Q-learning)")
    if agent == "htp-cnn" and (cnn := _card("exploration")) is not None:
        parts.append(f"exploration CNN {cnn['epochs']} epochs over {cnn['train_data']['frames']:,} frames")
    return "; ".join(parts) + "; F_O, F_A on collected frames" if parts else "?"


def _baseline_selection() -> list[Path]:
    """The JSONs of the baselines table, in its order: on each set a baseline ran on, the learned baselines,
    the HTP variants and the oracle under the benchmark's look."""
    found = {p: json.loads(p.read_text()) for p in sorted((ROOT / "docs/results").glob("baseline_*.json"))}
    sets = sorted(
        {d["dataset"] for d in found.values()}, key=lambda n: (SET_ORDER.index(n) if n in SET_ORDER else 9, n)
    )
    for prefix in ("oracle_", "htp_"):
        found.update({p: json.loads(p.read_text()) for p in sorted((ROOT / "docs/results").glob(f"{prefix}*.json"))})
    order = {**{n: i for i, n in enumerate(BASELINE_NAMES)}, **{n: 10 + i for n, i in AGENT_ORDER.items()}}
    order["oracle"] = -1
    chosen: list[Path] = []
    for name in sets:
        here = [p for p, d in found.items() if d["dataset"] == name and _world(d) == "realistic, distractors"]
        chosen += sorted(here, key=lambda p: order.get(found[p]["agent"], 99))
    return chosen


def baselines_block(_: dict) -> str:
    """Table 2 (standard) and Table 3 left (large sets) style, with each row's training budget."""
    paths = _baseline_selection()
    if not paths:
        return "(no results yet)"
    rows = [(_label(d), d) for d in (json.loads(p.read_text()) for p in paths)]
    lines = [
        "| agent | dataset | episodes | training budget | " + " | ".join(COLUMNS) + " |",
        "|---|---|---|---|" + "---|" * len(COLUMNS),
    ]
    for label, d in rows:
        vals = [format_cell(c, d[c]) for c in COLUMNS]
        head = f"| {label} | {d['dataset']} | {d['episodes']} | {_budget(d['agent'], _object_nav_checkpoint(d))} | "
        lines.append(head + " | ".join(vals) + " |")
    lines += ["", sources_line([d for _, d in rows], "docs/results/")]
    return "\n".join(lines)


def a1_block(_: dict) -> str:
    """Table A.1 style: runs where a PICKUP of no target object ends the episode (``--wrong-pickup-terminates``)."""
    found = [d for d in _summaries("a1_").values() if d.get("config", {}).get("wrong_pickup_terminates")]
    order = {**{n: i for i, n in enumerate(BASELINE_NAMES)}, **{n: 10 + i for n, i in AGENT_ORDER.items()}}
    found.sort(key=lambda d: (d["dataset"], order.get(d["agent"], 99)))
    return _table([(_label(d), d) for d in found])


def _ablation_of(d: dict) -> tuple[str, str] | None:
    """(the preset an ablation run starts from, the ablation it applies), from its configuration: a preset
    name (``--config no_graph``: the colour HTP-NearestFrontier's) or a preset with one ablation's settings
    over it (``{"preset": "gcn", "memory": "view"}``); None for a run that is no ablation."""
    cfg = (d.get("agent_kwargs") or {}).get("config")
    if isinstance(cfg, str):
        return ("nearest_frontier", cfg) if cfg in ABLATIONS else None
    if isinstance(cfg, dict):
        rest = {k: v for k, v in cfg.items() if k != "preset"}
        for name in ABLATIONS:
            if rest == PRESETS[name]:
                return str(cfg.get("preset", "nearest_frontier")), name
    return None


def ablations_block(_: dict) -> str:
    """Per dataset and HTP variant (the colour HTP-NearestFrontier, HTP-GCN as the paper ablates): the full
    variant (its htp_*.json under the benchmark's look), then each ablation found (ablation_*.json, told
    apart by their configuration) in the paper's order."""
    full = {(d["agent"], d["dataset"]): d for d in _summaries("htp_").values() if _world(d) == "realistic, distractors"}
    found: dict[tuple[str, str], dict[str, dict]] = {}
    for d in _summaries("ablation_").values():
        if (key := _ablation_of(d)) is not None:
            found.setdefault((d["dataset"], key[0]), {})[key[1]] = d

    def order(key: tuple[str, str]) -> tuple:
        name, base = key
        return (
            SET_ORDER.index(name) if name in SET_ORDER else 99,
            name,
            list(ABLATION_BASES).index(base) if base in ABLATION_BASES else 9,
            base,
        )

    rows: list[tuple[str, dict]] = []
    for name, base in sorted(found, key=order):
        agent, label = ABLATION_BASES.get(base, (None, f"HTP ({base})"))
        if (agent, name) in full:
            rows.append((f"{label} (full)", full[(agent, name)]))
        runs = found[(name, base)]
        rows += [(label + words, runs[a]) for a, words in ABLATIONS.items() if a in runs]
    return _table(rows)


def models_block(_: dict) -> str:
    """The shipped learned modules: their val quality (the colour module beside F_O on the same frames),
    training budget and size, from docs/models/<module>.json (written by `mjhot train --export`)."""
    found = {p.stem: json.loads(p.read_text()) for p in sorted((ROOT / "docs/models").glob("*.json"))}
    if not found:
        return "(no learned modules shipped yet)"
    lines = [
        "| module | val quality (val houses, distractors present) | trained on | budget | size, CPU time |",
        "|---|---|---|---|---|",
    ]
    for name in ("closeness", "exploration", "autoencoder", OBJECT_NAV, "gcn", "potential", *BASELINE_NAMES):
        d = found.get(name)
        if d is None:
            continue
        v = d["val"]
        if name in BASELINE_NAMES:
            s, w = d["settings"], d["val_shipped"]
            unit = "waypoints" if name == "oraclemap-waypoints" else "env steps"
            lines.append(
                f"| [{name}](docs/models/{name}.md) | success {w['success']:.3f}, progress {w['progress']:.3f}, "
                f"SPL {w['spl']:.3f}, share of the K targets ever picked {w['picked']:.2f} on {w['episodes']} "
                f"val episodes cut at "
                f"{s['max_steps']} steps | {s['train']} episodes, each cut at {s['max_steps']} steps | "
                f"{d['steps']:,} {unit} (RecurrentPPO), {d['minutes']} min | "
                f"{d['checkpoint_bytes'] / 1e6:.1f} MB, {d['cpu_inference_ms']} ms |"
            )
            continue
        if name == "gcn":
            s, g, nf = d["settings"], v["gcn"], v["nearest_frontier"]
            lines.append(
                f"| [{name}](docs/models/{name}.md) | {g['found_per_1000_steps']:.2f} objects found per 1,000 steps "
                f"(nearest frontier {nf['found_per_1000_steps']:.2f}), all K + 2 found in {g['all_found']} of "
                f"{g['episodes']} val episodes ({nf['all_found']}) within {v['episode_steps']} steps | "
                f"{d['episodes']} episodes of {s['dataset']} | {d['steps']:,} env steps (Q-learning), "
                f"{d['minutes']} min | {d['checkpoint_bytes'] / 1e6:.1f} MB, {d['cpu_inference_ms']} ms |"
            )
            continue
        if name == "potential":
            c, data = v["choice"], d["data"]
            path = c.get("path") or {}
            lines.append(
                f"| [{name}](docs/models/{name}.md) | the shortest way to an object through a frontier as a share of "
                f"the way through its pick {path.get('network')} (nearest frontier {path.get('nearest')}, random "
                f"{path.get('random')}); object potential at its pick / the best {c['network']} (nearest "
                f"{c['nearest']}) on {c['samples']:,} maps of {data['val_houses']} val houses | "
                f"{data['train_samples']:,} maps from {data['train_houses']:,} train houses explored on maps | "
                f"{d['epochs']} epochs, {d['steps']:,} steps, {d['minutes']} min | "
                f"{d['checkpoint_bytes'] / 1e6:.1f} MB, {d['cpu_inference_ms']} ms |"
            )
            continue
        if name.startswith("objectnav"):
            s = d["settings"]
            starts = s.get("starts", "any")
            seeds = d["val_sampled"].get("seeds", 1)
            others = [
                f"; from {OBJECTNAV_STARTS[k][1]} starts {r['success']:.3f}, SPL {r['spl']:.3f}"
                for k, r in (d.get("val_sampled_by_starts") or {}).items()
                if k != starts
            ]
            lines.append(
                f"| [{name}](docs/models/{name}.md) | success {d['val_sampled']['success']:.3f}, SPL "
                f"{d['val_sampled']['spl']:.3f} sampling its actions"
                + (f" (mean of {seeds} seeds)" if seeds > 1 else "")
                + f" (most probable action: "
                f"{d['val_argmax']['success']:.3f}, {d['val_argmax']['spl']:.3f}) on {v['episodes']} val starts "
                f"1-5 m away, {OBJECTNAV_STARTS[starts][0]}{''.join(others)} | {s['per_house']} starts in each house "
                f"of {s['train']} | "
                + (
                    f"{s['imitation_frames']:,} env steps of DAgger from a geodesic expert"
                    + (", then " if d["steps"] else f" ({sum(r['minutes'] for r in d['imitation']):.1f} min), no PPO")
                    if s.get("imitation_frames")
                    else ""
                )
                + (f"{d['steps']:,} env steps (PPO), {d['minutes']} min" if d["steps"] else "")
                + (f", after an exported policy of {d['init']['steps']:,}" if d.get("init") else "")
                + " | "
                f"{d['checkpoint_bytes'] / 1e6:.1f} MB, {d['cpu_inference_ms']} ms |"
            )
            continue
        if name == "closeness":
            where = v.get("held_out", v)  # judged on the val houses its calibration was not fitted on, where it was
            c, m = where.get("cnn_calibrated", where["cnn"]), where["colour_module"]
            quality = (
                f"MAE in view {c['mae_in_view']:.3f} (colour module {m['mae_in_view']:.3f}); F1 of d < 1.45 m "
                f"{c['pick']['f1']:.3f} (colour {m['pick']['f1']:.3f}); F1 of found {c['found']['f1']:.3f} "
                f"(colour {m['found']['f1']:.3f})"
                + (
                    f", on the {len(where['houses'])} val houses held out from its calibration"
                    if "held_out" in v
                    else ""
                )
            )
        elif name == "exploration":
            quality = f"Pearson r {v['pearson']} (sectors with a frontier {v['pearson_with_frontier']}); MAE {v['mae']}"
        else:
            quality = f"reconstruction MSE {v['mse']}, weighted {v['weighted_mse']}"
        t = d["train_data"]
        lines.append(
            f"| [{name}](docs/models/{name}.md) | {quality} | {t['frames']:,} frames, {t['houses']} train houses | "
            f"{d['epochs']} epochs, {d['steps']:,} steps, {d['minutes']} min | "
            f"{d['checkpoint_bytes'] / 1e6:.1f} MB, {d['cpu_inference_ms']} ms |"
        )
    lines += ["", sources_line(list(found.values()), "docs/models/")]
    return "\n".join(lines)


def _sweep_cells(cells: list, labels: dict[str, str]) -> str:
    """Which cells of the K sweep one invocation made: the Ks that share a set of agents, and the agents, all
    of them, all but a few, or by name."""
    by_k: dict[int, set[str]] = {}
    for agent, k in cells:
        by_k.setdefault(k, set()).add(agent)
    groups: dict[frozenset[str], list[int]] = {}
    for k, agents in sorted(by_k.items()):
        groups.setdefault(frozenset(agents), []).append(k)

    def named(agents: frozenset[str]) -> str:
        missing = [labels[a] for a in labels if a not in agents]
        if not missing:
            return "every agent"
        if len(missing) < len(agents):
            return "every agent but " + ", ".join(missing)
        return ", ".join(labels[a] for a in labels if a in agents)

    return "; ".join(f"K = {', '.join(map(str, ks))}: {named(agents)}" for agents, ks in groups.items())


def k_sweep_block(data: dict) -> str:
    """HTP and its ablations against the number of targets K (scripts/k_sweep.py): success / SPL per agent
    and K, and the two figures the script draws."""
    ks = sorted({r["k"] for r in data["rows"]})
    cells = {(r["agent"], r["k"]): r for r in data["rows"]}
    labels = {r["agent"]: r["label"] for r in data["rows"]}
    n = sorted({r["episodes"] for r in data["rows"]})
    invocations = data.get("invocations") or [data]
    by = " and ".join(
        made(inv) + (f" ({_sweep_cells(inv['cells'], labels)})" if len(invocations) > 1 else "") for inv in invocations
    )
    lines = [
        f"Made by {by}: one episode in {data['stride']} of each set, "
        f"{'/'.join(map(str, n))} episodes per cell"
        + (
            ", the episodes of the invocations marked resumed run in part by earlier invocations of the same code "
            "(a resumed evaluation refuses other code)"
            if data.get("resumed")
            else ""
        )
        + "; %Success / SPL.",
        "",
        "| agent | " + " | ".join(f"K = {k}" for k in ks) + " |",
        "|---|" + "---|" * len(ks),
    ]
    for agent, label in labels.items():
        row = [
            f"{cells[agent, k]['success']:.0f} / {cells[agent, k]['spl']:.1f}" if (agent, k) in cells else ""
            for k in ks
        ]
        lines.append(f"| {label} | " + " | ".join(row) + " |")
    lines += ["", "![success against K](docs/media/k_sweep_success.png) ![SPL against K](docs/media/k_sweep_spl.png)"]
    return "\n".join(lines)


def _mean(value: float | dict) -> float:
    """A row's figure: a plain mean, or `mjhot compare`'s mean with its interval."""
    return value["mean"] if isinstance(value, dict) else value


def paired_block(data: dict) -> str:
    """The paper's HTP variants on a larger sample of one set, and each pair compared on the same episodes
    (`mjhot compare`)."""
    names = {r["agent"]: HTP_NAMES.get(r["agent"], r["agent"]) for r in data["rows"]}
    lines = [
        f"Made by {made(data)}: "
        + (f"one episode in {data['stride']} of " if data.get("stride", 1) > 1 else "every episode of ")
        + f"`{data['dataset']}`, {len(data['episode_ids'])} episodes, the same for every agent"
        + (
            ", their episodes run by an earlier invocation of the same code (a resumed evaluation refuses other code)"
            if data.get("resumed")
            else ""
        )
        + ".",
        "",
        "| agent | episodes | %Success | SPL | %Progress | mean steps |",
        "|---|---|---|---|---|---|",
    ]
    for r in data["rows"]:
        lines.append(
            f"| {names[r['agent']]} | {r['episodes']} | {_mean(r['success']):.1f} | {_mean(r['spl']):.1f} | "
            f"{_mean(r['progress']):.1f} | {r['mean_steps']:.0f} |"
        )
    lines += [
        "",
        "| A against B | both solved | A only | B only | neither | sign test p (A only vs B only) | "
        "SPL of A - B, mean [95% CI, houses resampled] |",
        "|---|---|---|---|---|---|---|",
    ]
    for q in data["pairs"]:
        lo, hi = q["spl_diff_ci95"]
        lines.append(
            f"| {names[q['a']]} against {names[q['b']]} | {q['both']} | {q['a_only']} | {q['b_only']} | "
            f"{q['neither']} | {q['sign_test_p']:.3f} | {q['spl_diff']:+.1f} [{lo:+.1f}, {hi:+.1f}] |"
        )
    return "\n".join(lines)


def _ablation_sources() -> list[Path]:
    """The ablations, and the full agent's summary of each dataset they ran on (its reference row)."""
    ablations = sorted(ROOT.glob("docs/results/ablation_*.json"))
    sets = {json.loads(p.read_text())["dataset"] for p in ablations}
    return ablations + [p for p in sorted(ROOT.glob("docs/results/htp_*.json")) if p.stem[len("htp_") :] in sets]


def failures_block(data: dict) -> str:
    """The failure strips of scripts/failure_videos.py, with the run, the modes and the episodes shown."""
    modes = "; ".join(f"{mode}: {n}" for mode, n in data["modes"].items())
    lines = [
        f"{data['failures']} of {data['episodes']} episodes of `{data['run']}` ({data['run_title']}) failed ({modes}). "
        f"Two of them, rerun alone with the recorder (the videos under the run's `failure_videos/`); strips by "
        f"{made(data, 'python scripts/failure_videos.py')}:",
        "",
    ]
    for s in data["shown"]:
        lines += [
            f"**{s['episode_id']}**: {s['mode']}; {s['steps']} steps, {100 * s['progress']:.0f}% progress"
            + (" (the rerun did not repeat the recorded episode)" if s["repeated"] is False else ""),
            "",
            f"![{s['episode_id']}: frames of its video](docs/media/{s['image']})",
            "",
        ]
    return "\n".join(lines).rstrip()


# The README's summary: per set, the agents run on the same episodes (summaries and paired runs), side by side.
SUMMARY_SETS = {
    "standard": ("summary_oracle_standard.json", "paired_standard.json", "paired_oracle_standard.json"),
    "large_default": (
        "summary_oracle_large_default.json",
        "paired_large_default.json",
        "paired_oracle_large_default.json",
    ),
}
SUMMARY_NAMES = {"oracle": "Oracle (privileged: the house's ground truth)", **HTP_NAMES}


def summary_sources() -> list[Path]:
    found = [ROOT / "docs/results" / f for files in SUMMARY_SETS.values() for f in files]
    return [p for p in found if p.exists()]


def _interval(values: list[float], houses: list[str]) -> str:
    lo, hi = house_interval(values, houses)
    return f"{sum(values) / len(values):.1f} [{lo:.1f}, {hi:.1f}]"


def _summary_rows(d: dict) -> list[tuple[str, dict, list[str], list[str], float]]:
    """``(agent, per-episode figures, houses, episode ids, mean progress)`` of an evaluation summary or a
    paired JSON (whose per-episode figures may lack progress)."""
    if "rows" in d:
        return [
            (r["agent"], d["per_episode"][r["agent"]], d["houses"], d["episode_ids"], _mean(r["progress"]))
            for r in d["rows"]
        ]
    per = d["per_episode"]
    return [(d["agent"], per, per["house"], d["episode_ids"], d["%Progress"])]


def summary_block(_: dict) -> str:
    """Long-HOT at a glance: on each set, the agents that ran the same episodes, with 95% intervals by a
    stratified bootstrap over houses (`mjhot.stats.house_interval`)."""
    lines = [
        "| set | agent | episodes (houses) | %Success [95% CI] | SPL [95% CI] | %Progress [95% CI] |",
        "|---|---|---|---|---|---|",
    ]
    used = []
    for name, files in SUMMARY_SETS.items():
        seen: dict[str, tuple] = {}
        for f in files:
            path = ROOT / "docs/results" / f
            if path.exists():
                d = json.loads(path.read_text())
                used.append(d)
                for agent, per, houses, ids, progress in _summary_rows(d):
                    seen.setdefault(agent, (per, houses, ids, progress))
        episodes = {tuple(ids) for _, _, ids, _ in seen.values()}
        if len(episodes) > 1:
            raise ValueError(f"the summary's {name} rows ran different episodes: remake them on the same ones")
        for agent, (per, houses, _, mean_progress) in seen.items():
            success = [100.0 * s for s in per["success"]]
            spl = [100.0 * s for s in per["spl"]]
            progress = [100.0 * s for s in per.get("progress", [])]
            lines.append(
                f"| {name} | {SUMMARY_NAMES.get(agent, agent)} | {len(success)} ({len(set(houses))}) | "
                f"{_interval(success, houses)} | {_interval(spl, houses)} | "
                + (_interval(progress, houses) if progress else f"{mean_progress:.1f}")
                + " |"
            )
    lines += ["", sources_line(used, "docs/results/")]
    return "\n".join(lines)
