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


BLOCKS = {"world": ("docs/bench/world.json", world_block)}


def main() -> None:
    readme = ROOT / "README.md"
    text = readme.read_text()
    for name, (path, render) in BLOCKS.items():
        src = ROOT / path
        if not src.exists():
            print(f"skip {name}: {path} missing (run the benchmark first)")
            continue
        block = render(json.loads(src.read_text()))
        pattern = re.compile(rf"(<!-- figures:{name} -->\n).*?(\n<!-- /figures:{name} -->)", re.S)
        if not pattern.search(text):
            raise SystemExit(f"README.md has no <!-- figures:{name} --> ... <!-- /figures:{name} --> block")
        text = pattern.sub(lambda m, b=block: m.group(1) + b + m.group(2), text)
    readme.write_text(text)
    print("README.md figures updated")


if __name__ == "__main__":
    main()
