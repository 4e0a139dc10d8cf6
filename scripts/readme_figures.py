"""Write the README's figure blocks from the benchmark JSON files (never by hand).

mjhot bench world --out docs/bench/world.json
python scripts/readme_figures.py          # rewrites the blocks between <!-- figures:NAME --> markers
"""

from __future__ import annotations

import json
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def world_block(data: dict) -> str:
    gen = data["generation"]
    lines = [
        f"Measured by `{data.get('command', 'mjhot bench world')}` on {data['machine']}, {data['when']} "
        f"(renderer {data['renderer']}, MuJoCo {data['mujoco']}); medians of {data['repeats']} houses.",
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
        "| env step, large house | substeps | env (ms) | raw MuJoCo, same substeps + 1 render (ms) | ratio |",
        "|---|---|---|---|---|",
    ]
    for res in ("256", "128"):
        block = data[f"env_large_{res}"]
        for kind in ("forward", "turn"):
            r = block[kind]
            lines.append(
                f"| {kind.upper()} {res}x{res} RGB-D | {r['substeps_median']} | {r['env_step_ms']:.2f} | "
                f"{r['raw_mujoco_ms']:.2f} | {r['ratio']:.2f} |"
            )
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


def task_block(data: dict) -> str:
    env, geo, ev = data["env_large"], data["geodesic"], data["evaluation"]
    lines = [
        f"Measured by `{data.get('command', 'mjhot bench task')}` on {data['machine']}, {data['when']}.",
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
            f"({r['ratio']:.2f}x raw MuJoCo: {r['raw_mujoco_ms']:.2f} ms) |"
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


COLUMNS = ("%Success", "%Progress", "SPL", "PPL", "Episode energy", "%Picked")
SET_ORDER = ("standard", "large_default", "large_hard", "large_harder")
# The appendix A.1 ablations that need no learning, in the order of the paper's appendix Fig. 1.
ABLATIONS = {
    "no_graph": "HTP w/o graph",
    "random_closeness": "HTP - random closeness scores",
    "random_exploration": "HTP - random exploration scores",
    "random_object_nav": "HTP - random object navigation (50%)",
}


def _table(rows: list[tuple[str, dict]]) -> str:
    """Paper-style rows (label, evaluation summary), then the command, machine and time of each."""
    if not rows:
        return "(no results yet)"
    lines = [
        "| agent | dataset | episodes | " + " | ".join(COLUMNS) + " |",
        "|---|---|---|" + "---|" * len(COLUMNS),
    ]
    for name, d in rows:
        vals = [f"{d[c]:.2f}" if c == "Episode energy" else f"{d[c]:.1f}" for c in COLUMNS]
        lines.append(f"| {name} | {d['dataset']} | {d['episodes']} | " + " | ".join(vals) + " |")
    lines.append("")
    lines += [f"- `{d.get('command', '')}` on {d.get('machine', '')}, {d.get('when', '')}" for _, d in rows]
    return "\n".join(lines)


def _summaries(prefix: str) -> dict[str, dict]:
    return {p.stem[len(prefix) :]: json.loads(p.read_text()) for p in (ROOT / "docs/results").glob(f"{prefix}*.json")}


def _by_set(found: dict[str, dict]) -> list[tuple[str, dict]]:
    order = {name: i for i, name in enumerate(SET_ORDER)}
    return [(d["agent"], d) for key, d in sorted(found.items(), key=lambda kv: (order.get(kv[0], 99), kv[0]))]


def results_block(_: dict) -> str:
    return _table(_by_set(_summaries("oracle_")))


def htp_block(_: dict) -> str:
    return _table([("HTP-NearestFrontier" if n == "htp-nearest" else n, d) for n, d in _by_set(_summaries("htp_"))])


def ablations_block(_: dict) -> str:
    """Per dataset: full HTP (htp_<set>.json), then each ablation found (ablation_*.json, told apart by the
    preset in their agent_kwargs) in the paper's order."""
    full = _summaries("htp_")
    by_set: dict[str, dict[str, dict]] = {}
    for d in _summaries("ablation_").values():
        by_set.setdefault(d["dataset"], {})[str(d.get("agent_kwargs", {}).get("config"))] = d
    rows: list[tuple[str, dict]] = []
    for name in sorted(by_set, key=lambda n: (SET_ORDER.index(n) if n in SET_ORDER else 99, n)):
        if name in full:
            rows.append(("HTP-NearestFrontier (full)", full[name]))
        rows += [(label, by_set[name][key]) for key, label in ABLATIONS.items() if key in by_set[name]]
    return _table(rows)


def htp_bench_block(data: dict) -> str:
    a, e = data["agent_call_ms"], data["env_step_ms"]
    st = data["stages_ms"]
    stages = ", ".join(f"{k} {v['median']:.2f}" for k, v in st.items())
    return "\n".join(
        [
            f"Measured by `{data.get('command', 'mjhot bench htp')}` on {data['machine']}, {data['when']}: "
            f"HTP-NearestFrontier's decision time per step (the agent's call alone, no rendering) over "
            f"{a['n']} steps in {data['setup']['houses']} large houses of `{data['setup']['dataset']}`.",
            "",
            "| per step | median (ms) | p90 (ms) | p99 (ms) | max (ms) |",
            "|---|---|---|---|---|",
            f"| HTP agent call | {a['median']:.1f} | {a['p90']:.1f} | {a['p99']:.1f} | {a['max']:.0f} |",
            f"| env.step (physics + one RGB-D render) | {e['median']:.1f} | {e['p90']:.1f} | {e['p99']:.1f} | "
            f"{e['max']:.0f} |",
            "",
            f"Agent / env median: {data['agent_over_env_median']:.2f}. Median per stage (ms): {stages}.",
        ]
    )


def validate_block(_: dict) -> str:
    lines = [
        "| size class | houses | failed | rooms (min-max) | min reachable fraction | ray casts | grid/ray mismatches |",
        "|---|---|---|---|---|---|---|",
    ]
    runs = []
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
        runs.append(f"- `{d['command']}` on {d['machine']}, {d['when']} ({d['seconds']:.0f} s)")
    return "\n".join([*lines, "", *runs])


def planners_block(data: dict) -> str:
    a, o = data["astar"], data["ompl"]
    r = o["length_ratio_vs_astar"]
    lines = [
        f"Measured by `{data.get('command', 'python -m planners.bench_houses')}` on {data['machine']}, "
        f"{data['when']}: {data['queries_per_house']} random point-goal queries in each of {data['houses']} large "
        "houses on the ground-truth grid.",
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
            f"Measured by `{data['command']}` on {data['machine']}, {data['when']} "
            f"({data['setup']['episodes_per_house']} episodes in each of {len(data['setup']['houses'])} houses, "
            "geodesic "
            f"{data['setup']['geodesic_range_m'][0]:g}-{data['setup']['geodesic_range_m'][1]:g} m, success within "
            f"{data['setup']['success_distance_m']:g} m):",
            "",
            data["table_markdown"],
        ]
    )


BLOCKS = {
    "planners": ("docs/bench/planners.json", planners_block),
    "pointnav": ("docs/bench/pointnav.json", pointnav_block),
    "world": ("docs/bench/world.json", world_block),
    "task": ("docs/bench/task.json", task_block),
    "results": ("docs/results", results_block),
    "validate": ("docs/bench", validate_block),
    "htp": ("docs/results", htp_block),
    "ablations": ("docs/results", ablations_block),
    "htp-bench": ("docs/bench/htp.json", htp_bench_block),
}


def main() -> None:
    readme = ROOT / "README.md"
    text = readme.read_text()
    for name, (path, render) in BLOCKS.items():
        src = ROOT / path
        if not src.exists():
            print(f"skip {name}: {path} missing (run the benchmark first)")
            continue
        block = render(json.loads(src.read_text()) if src.is_file() else {})
        pattern = re.compile(rf"(<!-- figures:{name} -->\n).*?(\n<!-- /figures:{name} -->)", re.S)
        if not pattern.search(text):
            raise SystemExit(f"README.md has no <!-- figures:{name} --> ... <!-- /figures:{name} --> block")
        text = pattern.sub(lambda m, b=block: m.group(1) + b + m.group(2), text)
    readme.write_text(text)
    print("README.md figures updated")


if __name__ == "__main__":
    main()
