"""Write the README's figure blocks from the benchmark and result JSON files (never by hand), and check
that every table was made by the code that ships.

    mjhot bench world --out docs/bench/world.json
    python scripts/readme_figures.py          # rewrites the blocks between <!-- figures:NAME --> markers
    python scripts/readme_figures.py --check  # fails unless every block is current and made by HEAD's code

Every JSON records the git commit of the code that made it, whether that code had uncommitted changes, and
a digest of the code itself (`mjhot.bench.common.code_version`); each block prints its commit. ``--check``
fails when a block's text differs from what its JSON renders to, when a JSON records no code version or
uncommitted changes, or when the code under `CODE_PATHS` (``mjhot/``, ``planners/``, ``policies/``,
``xml/``) differs from the code that made it -- compared by digest, so a shallow clone checks as well as a
full one -- unless the block is marked as kept on purpose, with the reason:
``<!-- figures:NAME kept: REASON -->``.
"""

from __future__ import annotations

import argparse
import functools
import hashlib
import json
import re
import subprocess
import sys
from collections.abc import Callable
from pathlib import Path

from mjhot.bench.common import CODE_PATHS, MODELS_PATH, code_digest, model_digests, models_digest
from mjhot.metrics import TABLE_COLUMNS, format_cell
from policies.htp.config import PRESETS
from policies.learned.store import default_stem

ROOT = Path(__file__).resolve().parent.parent
OBJECT_NAV = default_stem("objectnav")  # the object-nav checkpoint HTP loads unless a row's config names one


def _commit(d: dict) -> str:
    """The short commit a result was made at, as its block prints it. A commit this history lacks (made by
    a session whose work landed later as one commit of the same code) is printed with the code digest it
    recorded and the commit of this history that holds the same code, so a reader can still check it out."""
    c = d.get("commit")
    if not c:
        return "commit unknown"
    dirty = " with uncommitted changes" if d.get("dirty") else ""
    if _git("cat-file", "-e", f"{c}^{{commit}}").returncode == 0 or not d.get("code_id"):
        return f"commit `{c[:10]}`{dirty}"
    same = _commit_with_code(d["code_id"])
    where = f"the code of `{same[:7]}`" if same else "in no commit of this history"
    return f"commit `{c[:10]}`{dirty} (not in this history; code digest `{d['code_id']}`, {where})"


@functools.cache  # a block is rendered and checked in one run, and git's answer does not change meanwhile
def _commit_with_code(code_id: str, depth: int = 200) -> str | None:
    """The oldest of the last ``depth`` commits whose code under `CODE_PATHS` has digest ``code_id``
    (`mjhot.bench.common.code_digest` of a clean checkout of it), or None."""
    found = None
    for commit in _git("rev-list", f"--max-count={depth}", "HEAD").stdout.split():
        if code_digest(ROOT, commit) == code_id:
            found = commit
        elif found:
            break  # the digest held for a run of commits up to here
    return found


def _made(d: dict, default_command: str = "") -> str:
    """``command`` on machine, time, commit (and whether the run was resumed): the provenance of one JSON."""
    resumed = " (resumed)" if d.get("resumed") else ""
    return (
        f"`{d.get('command') or default_command}` on {d.get('machine', '?')}, {d.get('when', '?')}, "
        f"{_commit(d)}{resumed}"
    )


def world_block(data: dict) -> str:
    gen = data["generation"]
    lines = [
        f"Measured by {_made(data, 'mjhot bench world')} (renderer {data['renderer']}, MuJoCo {data['mujoco']}); "
        f"medians of {data['repeats']} houses.",
        "",
        "| house size | generate (ms) | MJCF text (ms) | compile (ms) | total (ms, worst) | geoms |",
        "|---|---|---|---|---|---|",
    ]
    for size, row in gen.items():
        lines.append(
            f"| {size} | {row['generate_ms']:.0f} | {row['emit_mjcf_ms']:.0f} | {row['compile_ms']:.0f} | "
            f"{row['total_ms']:.0f} ({row['total_max_ms']:.0f}) | {row['last_house']['geoms']} |"
        )
    lines += [
        "",
        "| env step, large house | substeps | env (ms) | raw MuJoCo, same substeps + 1 render (ms) | env / raw: median "
        "[p25, p75] of interleaved steps | steps |",
        "|---|---|---|---|---|---|",
    ]
    for res in ("256", "128"):
        block = data[f"env_large_{res}"]
        for kind in ("forward", "turn"):
            r = block[kind]
            lines.append(
                f"| {kind.upper()} {res}x{res} RGB-D | {r['substeps_median']} | {r['env_step_ms']:.2f} | "
                f"{r['raw_mujoco_ms']:.2f} | {_ratio(r)} | {r['n']} |"
            )
    if "sizes_256" in data:
        lines += [
            "",
            "The raw side renders every geom; the env sends the renderer only the rooms its camera can see "
            "(room culling, same frames). What that makes of house size:",
            "",
            "| house size | geoms | FORWARD step (ms) | TURN step (ms) | one frame at the last pose, culled (ms) "
            "| the same frame, all geoms (ms) | resolution |",
            "|---|---|---|---|---|---|---|",
        ]
        for res in ("256", "128"):
            block = data[f"sizes_{res}"]
            for size in ("small", "medium", "large"):
                r = block[size]
                lines.append(
                    f"| {size} | {r['geoms']} | {r['forward_step_ms']:.2f} | {r['turn_step_ms']:.2f} | "
                    f"{r['frame_culled_ms']:.2f} | {r['frame_full_ms']:.2f} | {res}x{res} |"
                )
        lines += [
            "",
            "Large / small step (medians of the same moves, interleaved): "
            + "; ".join(
                f"{res}x{res} FORWARD {data[f'sizes_{res}']['large_over_small_forward']:.2f}, TURN "
                f"{data[f'sizes_{res}']['large_over_small_turn']:.2f}"
                for res in ("256", "128")
            )
            + f" (target <= 1.2: {'met' if data['targets'].get('large_over_small_step<=1.2') else 'not met'}).",
        ]
    if "visuals_256" in data:
        lines += [
            "",
            "What realistic visuals (textures, per-room light colour and brightness) cost over flat ones, the "
            "same large house in both looks, the same moves interleaved:",
            "",
            "| resolution | look | FORWARD step (ms) | TURN step (ms) | one frame (ms) |",
            "|---|---|---|---|---|",
        ]
        for res in ("256", "128"):
            block = data[f"visuals_{res}"]
            for look in ("flat", "realistic"):
                r = block[look]
                lines.append(
                    f"| {res}x{res} | {look} | {r['forward_step_ms']:.2f} | {r['turn_step_ms']:.2f} | "
                    f"{r['frame_ms']:.2f} |"
                )
            lines.append(
                f"| {res}x{res} | realistic / flat | {block['realistic_over_flat_forward']:.2f} | "
                f"{block['realistic_over_flat_turn']:.2f} | {block['realistic_over_flat_frame']:.2f} |"
            )
        met = data["targets"].get("realistic_over_flat_step<=1.3")
        lines += ["", f"Target: a realistic step at most 1.3x a flat one at 256x256: {'met' if met else 'not met'}."]
    rr = data["env_large_256"]["rgbd_render"]
    phys = data["physics_large"]
    mem = data["memory_large_256"]
    lines += [
        "",
        f"RGB-D at 256x256: one pass {rr['one_pass_ms']:.2f} ms, two separate passes "
        f"{rr['two_passes_ms']:.2f} ms ({rr['two_over_one']:.2f}x), dm_control's stock rgb + depth renders "
        f"{rr['dm_control_rgb_plus_depth_ms']:.2f} ms. "
        f"`mj_step` in a large house: {phys['mj_step_per_s']:,} steps/s ({phys['geoms']} geoms). "
        f"Memory: {mem['rss_per_env_mb']:.0f} MB per large-house environment.",
    ]
    return "\n".join(lines)


def _ratio(r: dict) -> str:
    """A per-step env / raw ratio with its spread, where the benchmark recorded one."""
    if "ratio_p25" not in r:
        return f"{r['ratio']:.2f}"
    return f"{r['ratio']:.2f} [{r['ratio_p25']:.2f}, {r['ratio_p75']:.2f}]"


def task_block(data: dict) -> str:
    env, geo, ev = data["env_large"], data["geodesic"], data["evaluation"]
    lines = [
        f"Measured by {_made(data, 'mjhot bench task')}.",
        "",
        "| what | figure |",
        "|---|---|",
    ]
    for name, row in data["sampling"].items():
        lines.append(f"| episode sampling, {name.replace('_', ' house, ')} level | {row['ms_per_episode']:.0f} ms |")
    lines += [
        f"| one geodesic field, large house ({geo['grid_cells']:,} cells) | {geo['large_field_ms']:.0f} ms |",
    ]
    for kind in ("forward", "turn"):
        r = env["steps_256"][kind]
        lines.append(
            f"| Long-HOT step, {kind.upper()}, 256x256 RGB-D | {r['env_step_ms']:.2f} ms "
            f"({_ratio(r)}x raw MuJoCo: {r['raw_mujoco_ms']:.2f} ms, {r['n']} interleaved steps) |"
        )
    lines += [
        f"| reset, new episode in the same house (no recompile) | {env['reset_same_house_ms']:.1f} ms |",
        f"| first step of an episode (its geodesic fields for the shaping rewards) | "
        f"{env['first_step_with_shaping_ms']:.0f} ms |",
        f"| reset into a new large house (generate + compile) | {env['reset_new_large_house_ms']:.0f} ms |",
        f"| evaluation, {ev['agent']} on {ev['dataset']}, {ev['workers']} workers | "
        f"{ev['episodes_per_hour']:,} episodes/hour ({ev['mean_steps']:.0f} steps each) |",
    ]
    return "\n".join(lines)


COLUMNS = TABLE_COLUMNS
SET_ORDER = ("standard", "large_default", "large_hard", "large_harder")
AGENT_ORDER = {"oracle": 0, "htp-nearest": 1, "htp-nearest-paper": 2, "htp-cnn": 3, "htp-gcn": 4}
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
    "htp-oracle-scorer": "HTP with the oracle scorer (privileged)",  # paired_variants.py --variant's label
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
    lines.append("")
    lines += [f"- {_made(d)}" for _, d in rows]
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


def baselines_block(_: dict) -> str:
    """Table 2 (standard) and Table 3 left (large sets) style: on each set a baseline ran on, the learned
    baselines, the HTP variants and the oracle under the benchmark's look, with each row's training budget."""
    base = _summaries("baseline_")
    if not base:
        return "(no results yet)"
    sets = sorted({d["dataset"] for d in base.values()}, key=lambda n: (SET_ORDER.index(n) if n in SET_ORDER else 9, n))
    others = [d for prefix in ("oracle_", "htp_") for d in _summaries(prefix).values()]
    order = {**{n: i for i, n in enumerate(BASELINE_NAMES)}, **{n: 10 + i for n, i in AGENT_ORDER.items()}}
    order["oracle"] = -1
    rows: list[tuple[str, dict]] = []
    for name in sets:
        here = [d for d in [*base.values(), *others] if d["dataset"] == name and _world(d) == "realistic, distractors"]
        here.sort(key=lambda d: order.get(d["agent"], 99))
        rows += [(_label(d), d) for d in here]
    lines = [
        "| agent | dataset | episodes | training budget | " + " | ".join(COLUMNS) + " |",
        "|---|---|---|---|" + "---|" * len(COLUMNS),
    ]
    for label, d in rows:
        vals = [format_cell(c, d[c]) for c in COLUMNS]
        head = f"| {label} | {d['dataset']} | {d['episodes']} | {_budget(d['agent'], _object_nav_checkpoint(d))} | "
        lines.append(head + " | ".join(vals) + " |")
    lines.append("")
    lines += [f"- {_made(d)}" for _, d in rows]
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


# An object-nav card's kinds of val starts: (after "val starts 1-5 m away, ...", before "starts").
OBJECTNAV_STARTS = {"any": ("facing any way", "any-heading"), "in_view": ("the object in view", "in-view")}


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
    for name in ("closeness", "exploration", "autoencoder", OBJECT_NAV, "gcn", *BASELINE_NAMES):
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
            c, m = v.get("cnn_calibrated", v["cnn"]), v["colour_module"]
            quality = (
                f"MAE in view {c['mae_in_view']:.3f} (colour module {m['mae_in_view']:.3f}); F1 of d < 1.45 m "
                f"{c['pick']['f1']:.3f} (colour {m['pick']['f1']:.3f}); F1 of found {c['found']['f1']:.3f} "
                f"(colour {m['found']['f1']:.3f})"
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
    lines.append("")
    lines += [f"- {name}: {_made(d)}" for name, d in found.items()]
    return "\n".join(lines)


def objectnav_bench_block(data: dict) -> str:
    """`mjhot bench objectnav`: the training env against bare MuJoCo, PPO samples/s by workers, the split."""
    env, split = data["env"], data["split"]
    lines = [
        f"Measured by {_made(data, 'mjhot bench objectnav')} at {data['resolution']} x {data['resolution']} px, "
        f"PPO rollouts of {data['settings']['n_steps']} steps a worker, mini-batch {data['settings']['batch']}, "
        f"{data['settings']['epochs']} epochs.",
        "",
        "| move | env step (ms) | bare MuJoCo, same substeps + 1 render (ms) | ratio (median, 95% CI) |",
        "|---|---|---|---|",
    ]
    for kind in ("forward", "turn"):
        r = env[kind]
        lo, hi = r["ratio_ci95"]
        lines.append(
            f"| {kind.upper()} | {r['env_step_ms']:.2f} | {r['raw_mujoco_ms']:.2f} | {r['ratio']:.2f} "
            f"({lo:.2f}-{hi:.2f}) |"
        )
    lines += [
        "",
        "The vectorised env alone (the trainer's `vec_env`, seeded random moves, no policy) against the "
        "bare-MuJoCo floor summed over its workers, each block of env steps beside a block of bare MuJoCo timed "
        "right after it (the target: 0.8 or more), and beside the same bare block run in as many processes at "
        "once (one per core used), their rates summed: what bare MuJoCo itself reaches when the workers share "
        "the machine:",
        "",
        "| workers (envs) | processes | env steps/s | bare-MuJoCo floor (steps/s) | vec env / floor (median, range "
        "over blocks) | bare MuJoCo, processes at once (steps/s) | vec env / that (median, range) |",
        "|---|---|---|---|---|---|---|",
    ]
    grouped = []
    for r in data["vec_env"]:
        lo, hi = r["ratio_range"]
        clo, chi = r["concurrent_ratio_range"]
        if "one_env_a_process_steps_per_s" in r:
            grouped.append(r)
        lines.append(
            f"| {r['workers']} | {r['processes']} | {r['env_steps_per_s']:.1f} | {r['raw_floor_steps_per_s']:.1f} | "
            f"{r['vec_env_over_raw_floor']:.2f} ({lo:.2f}-{hi:.2f}, {r['blocks']} blocks) | "
            f"{r['concurrent_floor_steps_per_s']:.1f} | {r['vec_env_over_concurrent_floor']:.2f} "
            f"({clo:.2f}-{chi:.2f}) |"
        )

    def mb(value: float | None) -> str:
        return "n/a" if value is None else f"{value:.0f} MB"

    for r in grouped:
        glo, ghi = r["grouped_ratio_range"]
        lines += [
            "",
            f"With {r['workers']} envs in {r['processes']} processes (each stepping its group one env after another, "
            f"`GroupedSubprocVecEnv`), the same envs one a process ({r['one_env_a_process_processes']} processes, "
            f"SB3's `SubprocVecEnv` layout), given the same moves in blocks beside them, ran "
            f"{r['one_env_a_process_steps_per_s']:.1f} env steps/s (median over blocks); block by block, grouped "
            f"over one a process: median {r['grouped_over_one_env_a_process']:.2f}, range {glo:.2f}-{ghi:.2f} over "
            f"{r['blocks']} blocks. Memory of the subprocesses together (proportional set sizes): "
            f"{mb(r['workers_pss_mb'])} grouped against {mb(r['one_env_a_process_pss_mb'])} one env a process.",
        ]
    lines += [
        "",
        "PPO learning with the same env (policy forward passes and updates included):",
        "",
        "| workers | PPO samples/s | env steps/s collecting rollouts | bare-MuJoCo floor (steps/s) | rollout / floor |",
        "|---|---|---|---|---|",
    ]
    for r in data["ppo"]:
        lines.append(
            f"| {r['workers']} | {r['samples_per_s']:.1f} | {r['rollout_env_steps_per_s']:.1f} | "
            f"{r['raw_floor_steps_per_s']:.1f} | {r['rollout_over_raw_floor']:.2f} |"
        )
    lines += [
        "",
        f"Per PPO sample with 1 worker ({split['per_sample_ms']:.1f} ms): physics {split['physics_ms']:.1f}, render "
        f"{split['render_ms']:.1f}, the rest of the env step {split['env_overhead_ms']:.1f}, observation packing "
        f"{split['obs_packing_ms']:.2f}, policy forward pass and vec-env {split['policy_forward_and_vecenv_ms']:.1f}, "
        f"policy update {split['policy_update_ms']:.1f} ms.",
    ]
    return "\n".join(lines)


# The per-frame networks mjhot bench htp times alone, by checkpoint name.
NETWORK_LABELS = {"closeness": "F_O", "exploration": "the exploration CNN", "autoencoder": "F_A"}


def htp_bench_block(data: dict) -> str:
    rows = data["agents"]
    first = next(iter(rows.values()))
    lines = [
        f"Measured by {_made(data, 'mjhot bench htp')}: each HTP variant's decision time per step (the agent's "
        f"call alone, no rendering) over {first['agent_call_ms']['n']} steps in {data['setup']['houses']} large "
        f"houses of `{data['setup']['dataset']}`, beside env.step (physics + one RGB-D render) in the same run "
        f"(target: agent / env at most {data['target']['agent_over_env_median_max']:g}).",
        "",
        "| variant | agent call median (ms) | p90 | p99 | env.step median (ms) | agent / env (median) "
        "| its per-frame networks alone (ms) | networks alone / env |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for name, r in rows.items():
        a, e = r["agent_call_ms"], r["env_step_ms"]
        nets = [n for n in r["networks_ms"] if n != "input"]
        its = "its" if len(nets) == 1 else "their"
        alone = f"{r['networks_floor_ms']:.1f} ({', '.join(NETWORK_LABELS[n] for n in nets)} and {its} input)"
        lines.append(
            f"| {name} | {a['median']:.1f} | {a['p90']:.1f} | {a['p99']:.1f} | {e['median']:.1f} | "
            f"{r['agent_over_env_median']:.2f} | {alone if nets else 'none'} | {r['networks_floor_over_env']:.2f} |"
        )
    stages = list(first["stages_ms"])
    lines += [
        "",
        "Median per stage (ms; the learned networks run in graph: F_O, F_A; and scoring: the exploration CNN, "
        "the GCN):",
        "",
        "| variant | " + " | ".join(stages) + " |",
        "|---|" + "---|" * len(stages),
    ]
    for name, r in rows.items():
        lines.append(f"| {name} | " + " | ".join(f"{r['stages_ms'][k]['median']:.2f}" for k in stages) + " |")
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
    made = " and ".join(
        _made(inv) + (f" ({_sweep_cells(inv['cells'], labels)})" if len(invocations) > 1 else "") for inv in invocations
    )
    lines = [
        f"Made by {made}: one episode in {data['stride']} of each set, "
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


def paired_block(data: dict) -> str:
    """The paper's HTP variants on a larger sample of one set, and each pair compared on the same episodes
    (scripts/paired_variants.py)."""
    names = {r["agent"]: HTP_NAMES.get(r["agent"], r["agent"]) for r in data["rows"]}
    lines = [
        f"Made by {_made(data)}: one episode in {data['stride']} of `{data['dataset']}`, "
        f"{len(data['episode_ids'])} episodes, the same for every agent"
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
            f"| {names[r['agent']]} | {r['episodes']} | {r['success']:.1f} | {r['spl']:.1f} | {r['progress']:.1f} | "
            f"{r['mean_steps']:.0f} |"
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


def validate_block(_: dict) -> str:
    lines = [
        "| size class | houses | failed | rooms (min-max) | min reachable fraction | ray casts | grid/ray mismatches |",
        "|---|---|---|---|---|---|---|",
    ]
    runs = []
    limits: dict = {}
    for size in ("small", "medium", "large"):
        path = ROOT / f"docs/bench/world_validate_{size}.json"
        if not path.exists():
            continue
        d = json.loads(path.read_text())
        r = d[size]
        lines.append(
            f"| {size} | {r['houses']:,} | {r['failed']} | {r['rooms_min_max'][0]}-{r['rooms_min_max'][1]} | "
            f"{r['min_reachable_fraction']:.3f} | {r['rays']:,} | {r['ray_mismatches']:,} |"
        )
        runs.append(f"- {_made(d)} ({d['seconds']:.0f} s)")
        limits = r.get("thresholds", limits)
    if limits:
        runs.append(
            f"\nA house fails on a MuJoCo warning, an unreachable room, a reachable fraction under "
            f"{limits['min_reachable_fraction']:g} or a ray/grid mismatch off a boundary; a sweep also fails above "
            f"{limits['max_ray_mismatch_rate']:g} mismatches per ray (the thresholds of `mjhot.house.validate`, "
            "which the test suite's seed sweeps use too)."
        )
    return "\n".join([*lines, "", *runs])


def planners_block(data: dict) -> str:
    a, o = data["astar"], data["ompl"]
    r = o["length_ratio_vs_astar"]
    lines = [
        f"Measured by {_made(data, 'python -m planners.bench_houses')}: {data['queries_per_house']} random "
        f"point-goal queries in each of {data['houses']} large houses on the ground-truth grid.",
        "",
        "| planner | median query (ms) | p95 (ms) | no path where A* found one | length / A* (median, p99, max) |",
        "|---|---|---|---|---|",
        f"| grid A* (8-connected) | {a['query_ms']['median']:.0f} | {a['query_ms']['p95']:.0f} | - | 1 |",
        f"| OMPL `{o['planner']}` roadmap | {o['query_ms']['median']:.0f} | {o['query_ms']['p95']:.0f} | "
        f"{o['missed']} | {r['p50']:.3f}, {r['p99']:.3f}, {r['p100']:.3f} |",
    ]
    extra = {k: v for k, v in data.items() if k in ("mapping", "frontiers")}
    if "mapping" in extra:
        lines.append("")
        lines.append(
            f"Mapping a 256x256 depth frame: {_ms(extra['mapping'])}; frontier extraction on a mapped "
            f"large house: {_ms(extra.get('frontiers', {}))}."
        )
    return "\n".join(lines)


def _ms(d: dict) -> str:
    for key in ("ms_per_frame", "median_ms", "ms"):
        if key in d:
            v = d[key]
            return f"{v['median'] if isinstance(v, dict) else v:.1f} ms"
    return "n/a"


def pointnav_block(data: dict) -> str:
    return "\n".join(
        [
            f"Measured by {_made(data)} "
            f"({data['setup']['episodes_per_house']} episodes in each of {len(data['setup']['houses'])} houses, "
            "geodesic "
            f"{data['setup']['geodesic_range_m'][0]:g}-{data['setup']['geodesic_range_m'][1]:g} m, success within "
            f"{data['setup']['success_distance_m']:g} m):",
            "",
            data["table_markdown"],
        ]
    )


def _ablation_sources() -> list[Path]:
    """The ablations, and the full agent's summary of each dataset they ran on (its reference row)."""
    ablations = sorted(ROOT.glob("docs/results/ablation_*.json"))
    sets = {json.loads(p.read_text())["dataset"] for p in ablations}
    return ablations + [p for p in sorted(ROOT.glob("docs/results/htp_*.json")) if p.stem[len("htp_") :] in sets]


def media_block(data: dict) -> str:
    return f"Images made by {_made(data, 'python scripts/readme_media.py')}."


def failures_block(data: dict) -> str:
    """The failure strips of scripts/failure_videos.py, with the run, the modes and the episodes shown."""
    modes = "; ".join(f"{mode}: {n}" for mode, n in data["modes"].items())
    lines = [
        f"{data['failures']} of {data['episodes']} episodes of `{data['run']}` ({data['run_title']}) failed ({modes}). "
        f"Two of them, rerun alone with the recorder (the videos under the run's `failure_videos/`); strips by "
        f"{_made(data, 'python scripts/failure_videos.py')}:",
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


def _glob(pattern: str) -> Callable[[], list[Path]]:
    return lambda: sorted(ROOT.glob(pattern))


def _file(path: str) -> Callable[[], list[Path]]:
    return lambda: [ROOT / path] if (ROOT / path).exists() else []


def _one(render: Callable[[dict], str], path: str) -> Callable[[], str]:
    return lambda: render(json.loads((ROOT / path).read_text()))


def _many(render: Callable[[dict], str]) -> Callable[[], str]:
    return lambda: render({})


# name -> (the JSON files the block is made from, the block's text)
BLOCKS: dict[str, tuple[Callable[[], list[Path]], Callable[[], str]]] = {
    "planners": (_file("docs/bench/planners.json"), _one(planners_block, "docs/bench/planners.json")),
    "pointnav": (_file("docs/bench/pointnav.json"), _one(pointnav_block, "docs/bench/pointnav.json")),
    "world": (_file("docs/bench/world.json"), _one(world_block, "docs/bench/world.json")),
    "task": (_file("docs/bench/task.json"), _one(task_block, "docs/bench/task.json")),
    "results": (_glob("docs/results/oracle_*.json"), _many(results_block)),
    "validate": (_glob("docs/bench/world_validate_*.json"), _many(validate_block)),
    "htp": (_glob("docs/results/htp_*.json"), _many(htp_block)),
    "ablations": (_ablation_sources, _many(ablations_block)),
    # The HTP and oracle rows beside the baselines are checked in their own blocks.
    "baselines": (_glob("docs/results/baseline_*.json"), _many(baselines_block)),
    "a1": (_glob("docs/results/a1_*.json"), _many(a1_block)),
    "k-sweep": (_file("docs/results/k_sweep.json"), _one(k_sweep_block, "docs/results/k_sweep.json")),
    "paired": (_file("docs/results/paired_standard.json"), _one(paired_block, "docs/results/paired_standard.json")),
    "paired-large": (
        _file("docs/results/paired_large_default.json"),
        _one(paired_block, "docs/results/paired_large_default.json"),
    ),
    "paired-oracle": (
        _file("docs/results/paired_oracle_standard.json"),
        _one(paired_block, "docs/results/paired_oracle_standard.json"),
    ),
    "paired-oracle-large": (
        _file("docs/results/paired_oracle_large_default.json"),
        _one(paired_block, "docs/results/paired_oracle_large_default.json"),
    ),
    "htp-bench": (_file("docs/bench/htp.json"), _one(htp_bench_block, "docs/bench/htp.json")),
    "objectnav-bench": (_file("docs/bench/objectnav.json"), _one(objectnav_bench_block, "docs/bench/objectnav.json")),
    "models": (_glob("docs/models/*.json"), _many(models_block)),
    "media": (_file("docs/media/media.json"), _one(media_block, "docs/media/media.json")),
    "failures": (_file("docs/media/failures.json"), _one(failures_block, "docs/media/failures.json")),
}


def _pattern(name: str) -> re.Pattern:
    n = re.escape(name)
    # The body may be empty (a block not rendered yet): then the closing marker follows the opening one.
    return re.compile(
        rf"(<!-- figures:{n}(?: kept: (?P<kept>.*?))? -->\n)(?P<body>.*?)\n?(<!-- /figures:{n} -->)", re.S
    )


def _git(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run(["git", "-C", str(ROOT), *args], capture_output=True, text=True)


# What names the learned modules in a result's settings.
LEARNED_NAMES = (
    *('"cnn"', '"autoencoder"', '"ppo"', '"gcn"', "htp-cnn", "htp-gcn", "htp-nearest-paper", "nearest_paper"),
    *("nomap", "oraclemap"),
)


def _uses_models(d: dict) -> bool:
    """Whether a result's agent loaded the shipped checkpoints (its settings name a learned module; a sweep's
    rows each name their own)."""
    settings = [d.get("agent"), d.get("agent_kwargs"), d.get("config")]
    settings += [[r.get("agent"), r.get("config")] for r in d.get("rows", []) if isinstance(r, dict)]
    return any(n in json.dumps(settings) for n in LEARNED_NAMES)


def _file_sha(path: Path) -> str | None:
    return hashlib.sha256(path.read_bytes()).hexdigest()[:16] if path.exists() else None


def stale_sources(paths: list[Path]) -> list[str]:
    """Why each of ``paths`` (result JSONs) was not made by the code (and the shipped checkpoints, for results
    that use them) in the working tree."""
    problems = []
    current = code_digest(ROOT)
    models = models_digest(ROOT / MODELS_PATH)
    shas = model_digests(ROOT / MODELS_PATH)
    for path in paths:
        d = json.loads(path.read_text())
        rel = path.relative_to(ROOT) if path.is_relative_to(ROOT) else path
        if "checkpoint_sha" in d:  # a model card: it describes one checkpoint file
            file = d.get("checkpoint", f"{d['module']}.pt")
            if d["checkpoint_sha"] != _file_sha(ROOT / MODELS_PATH / file):
                problems.append(f"{rel} describes another {file} than the one shipped (export it again)")
        uses_models = "checkpoint_sha" not in d and _uses_models(d)  # a card's checkpoint is checked above
        # A JSON grown by several invocations (scripts/k_sweep.py) records each one's code and checkpoints.
        for made in d.get("invocations") or [d]:
            problems += _provenance_problems(rel, made, uses_models, current, models, shas)
    return list(dict.fromkeys(problems))


def _provenance_problems(rel, d: dict, uses_models: bool, current: str, models: str, shas: dict) -> list[str]:
    """Why one invocation's provenance ``d`` is not the working tree's code (and shipped checkpoints)."""
    problems = []
    if uses_models and "models" in d:  # per checkpoint: one shipped since could not have been read
        changed = sorted(n for n, sha in d["models"].items() if shas.get(n) != sha)
        if changed:
            problems.append(f"{rel}: made with another {', '.join(changed[:3])} than the one shipped (rerun it)")
    elif uses_models and d.get("models_id") != models:
        problems.append(f"{rel}: made with other shipped checkpoints than these (rerun it)")
    commit, made_by = d.get("commit"), d.get("code_id")
    if not made_by:
        problems.append(f"{rel} records no code version (made before versions were recorded, or outside git)")
    elif d.get("dirty"):
        problems.append(f"{rel} was made with uncommitted changes ({', '.join(d.get('dirty_paths', [])[:3])})")
    elif made_by != current:
        known = bool(commit) and _git("cat-file", "-e", f"{commit}^{{commit}}").returncode == 0
        changed = _git("diff", "--name-only", commit, "--", *CODE_PATHS).stdout.split() if known else []
        where = f": the code differs in {', '.join(changed[:3])}" + (" and more" if len(changed) > 3 else "")
        problems.append(f"{rel}: made by other code (commit {str(commit)[:10]}){where if changed else ''}")
    return problems


def check(text: str) -> list[str]:
    """Every reason the README's figure blocks are not current (empty: all good)."""
    problems = []
    for name, (sources, render) in BLOCKS.items():
        m = _pattern(name).search(text)
        if m is None:
            problems.append(f"README.md has no <!-- figures:{name} --> block")
            continue
        paths = sources()
        if not paths:
            problems.append(f"figures:{name}: no source JSON (run its command)")
            continue
        if m.group("body") != render():
            problems.append(
                f"figures:{name}: the README block differs from its JSON: run python scripts/readme_figures.py"
            )
        stale = stale_sources(paths)
        if stale and m.group("kept"):
            print(f"figures:{name} kept on purpose ({m.group('kept')}): {'; '.join(stale)}")
        else:
            problems += [f"figures:{name}: {s}" for s in stale]
    return problems


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--check", action="store_true", help="check the blocks instead of writing them")
    args = ap.parse_args(argv)
    readme = ROOT / "README.md"
    text = readme.read_text()
    if args.check:
        problems = check(text)
        for p in problems:
            print(p, file=sys.stderr)
        print(f"{len(BLOCKS)} figure blocks checked: " + (f"{len(problems)} problems" if problems else "all current"))
        return 1 if problems else 0
    for name, (sources, render) in BLOCKS.items():
        if not sources():
            print(f"skip {name}: no source JSON (run its command first)")
            continue
        pattern = _pattern(name)
        if not pattern.search(text):
            raise SystemExit(f"README.md has no <!-- figures:{name} --> ... <!-- /figures:{name} --> block")
        block = render()
        text = pattern.sub(lambda m, b=block: m.group(1) + b + "\n" + m.group(4), text)
    readme.write_text(text)
    print("README.md figures updated")
    return 0


if __name__ == "__main__":
    sys.exit(main())
