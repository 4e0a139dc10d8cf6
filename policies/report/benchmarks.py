"""The benchmark blocks: measurements of a machine on a day (`mjhot bench ...`). They show their command,
machine, date and commit and are never stale; rerun them when the code they time changes."""

from __future__ import annotations

import json

from policies.report.provenance import ROOT, made

# The per-frame networks mjhot bench htp times alone, by checkpoint name.
NETWORK_LABELS = {"closeness": "F_O", "exploration": "the exploration CNN", "autoencoder": "F_A"}


def world_block(data: dict) -> str:
    gen = data["generation"]
    lines = [
        f"Measured by {made(data, 'mjhot bench world')} (renderer {data['renderer']}, MuJoCo {data['mujoco']}); "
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
        f"Measured by {made(data, 'mjhot bench task')}.",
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


def objectnav_bench_block(data: dict) -> str:
    """`mjhot bench objectnav`: the training env against bare MuJoCo, PPO samples/s by workers, the split."""
    env, split = data["env"], data["split"]
    lines = [
        f"Measured by {made(data, 'mjhot bench objectnav')} at {data['resolution']} x {data['resolution']} px, "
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


def htp_bench_block(data: dict) -> str:
    rows = data["agents"]
    first = next(iter(rows.values()))
    lines = [
        f"Measured by {made(data, 'mjhot bench htp')}: each HTP variant's decision time per step (the agent's "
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


def validate_block(_: dict) -> str:
    lines = [
        "| size class | houses | failed | rooms (min-max) | min reachable fraction | ray casts | grid/ray mismatches |",
        "|---|---|---|---|---|---|---|",
    ]
    runs, made_by = [], []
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
        made_by.append((size, d))
        limits = r.get("thresholds", limits)
    if made_by:
        took = ", ".join(f"{size} {d['seconds']:.0f} s" for size, d in made_by)
        runs.append(f"Measured by {made(made_by[0][1])} and the same for the other size classes ({took}).")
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
        f"Measured by {made(data, 'python -m planners.bench_houses')}: {data['queries_per_house']} random "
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
            f"Measured by {made(data)} "
            f"({data['setup']['episodes_per_house']} episodes in each of {len(data['setup']['houses'])} houses, "
            "geodesic "
            f"{data['setup']['geodesic_range_m'][0]:g}-{data['setup']['geodesic_range_m'][1]:g} m, success within "
            f"{data['setup']['success_distance_m']:g} m):",
            "",
            data["table_markdown"],
        ]
    )


def media_block(data: dict) -> str:
    return f"Images made by {made(data, 'mjhot media world')}."
