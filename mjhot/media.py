"""`mjhot media`: the pictures the docs show of the world and of the shipped episode sets.

    mjhot media                 # both below, with their defaults
    mjhot media world           # docs/media/frame.png, topdown.png, sizes.png, htp.png and media.json
    mjhot media paths           # docs/media/path_lengths.png and path_lengths.json

``world``: a camera frame (RGB + depth) and a top-down map with the walked path of a random walk in a
house, one frame per house size class, and HTP's own view of a large house in the style of the paper's
Fig. 4 (the agent registered as ``htp``, found by name); ``media.json`` records the command, machine, time
and commit, from which the README's caption is made. ``paths``: histograms of the reference path length
G_ref per episode set (the paper's appendix Fig. 2 style), one panel per set, bins of ``--bin`` metres,
the median marked, and beside the PNG a JSON with the counts, the summary statistics, the command, the
machine, the time and the code version.
"""

from __future__ import annotations

import argparse
import json
import shlex
from pathlib import Path

import cv2
import imageio.v2 as imageio
import numpy as np
from tqdm import tqdm

from mjhot.agents import bind, make_agent
from mjhot.bench.common import code_version, machine_info, utc_now
from mjhot.env import make_longhot_env, make_roam_env
from mjhot.episodes.dataset import load_dataset
from mjhot.house.spec import SIZE_CLASSES
from mjhot.render.topdown import TopDownMap
from mjhot.render.video import colourise_depth, label, side_by_side
from mjhot.walk import RandomWalk

IMAGES = ("frame.png", "topdown.png", "sizes.png", "htp.png")
DEFAULT_SETS = ("standard", "large_default", "large_hard", "large_harder")
PANEL_W, PANEL_H, MARGIN = 520, 260, 48


# ------------------------------------------------------------------------------------------------------
# The world's pictures


def best_view(env, walk, steps: int):
    """The frame of a random walk that looks farthest down a room (largest mean depth), with its pose."""
    ts = env.reset()
    best = None
    for _ in range(steps):
        if ts.last():
            break
        ts = env.step(walk(ts))
        score = float(ts.observation["robot/depth"].mean())
        if best is None or score > best[0]:
            best = (
                score,
                ts.observation["robot/rgb"].copy(),
                ts.observation["robot/depth"].copy(),
                env.task.robot.true_pose(env.physics),
            )
    if best is None:
        raise ValueError(f"the walk ended before its first step: give --steps a positive number, got {steps}")
    return best[1:]


def size_frames(path: Path, seed: int, steps: int) -> None:
    """One RGB frame per house size class, under the benchmark's (realistic) look."""
    panels = []
    for size in ("small", "medium", "large"):
        env = make_roam_env(seed, size, max_steps=steps + 1)
        rgb, _, _ = best_view(env, RandomWalk(seed), steps)
        length, width = env.task.house.footprint
        env.close()
        panels.append(label(rgb, f"{size} house, {length:.0f} x {width:.0f} m"))
    imageio.imwrite(path, side_by_side(panels))


def htp_frame(path: Path, dataset: str = "large_default", index: int = 2, step: int = 400) -> None:
    """HTP-NearestFrontier's camera view and its own map, graph, frontiers and subgoal at ``step`` (the agent
    registered as ``htp``; its ``render`` draws the map panel)."""
    episode = load_dataset(dataset).episodes[index]
    env = make_longhot_env(episodes=[episode])
    agent = make_agent("htp", {"seed": 0})
    policy = bind(agent, env)
    env.task.set_next_episode(episode)
    ts = env.reset()
    for _ in range(step):
        if ts.last():
            break
        ts = env.step(policy(ts))
    policy(ts)
    size_px = 384
    camera = label(np.asarray(ts.observation["robot/rgb"]), "rgb")
    imageio.imwrite(path, side_by_side([camera, agent.render(size_px)], height=size_px))
    env.close()


def world(out: Path, seed: int = 0, size: str = "large", steps: int = 150, command: str = "") -> dict:
    """Write the world's pictures (`IMAGES`) and ``media.json`` into ``out``; returns the JSON.

    :param out: the folder (made if missing).
    :param seed: the house seed of the frame and the map, and of the size classes' frames.
    :param size: the house size class of the frame and the map.
    :param steps: the random walk's length, whose deepest view is shown.
    :param command: the command line to record.
    """
    if size not in SIZE_CLASSES:
        raise ValueError(f"unknown house size {size!r}: use one of {', '.join(SIZE_CLASSES)}")
    if steps <= 0:
        raise ValueError(f"--steps must be a positive number of moves, got {steps}")
    meta = {"benchmark": "media", "command": command}
    meta.update(machine_info())
    out.mkdir(parents=True, exist_ok=True)
    with tqdm(total=len(IMAGES), desc="media world", unit="image") as bar:
        env = make_roam_env(seed, size, max_steps=steps)
        rgb, depth, pose = best_view(env, RandomWalk(seed), steps)
        imageio.imwrite(out / "frame.png", side_by_side([rgb, colourise_depth(depth)]))
        bar.update(1)
        task = env.task
        topdown = TopDownMap(task.house, max_side_px=900).draw(pose=pose, path=task.trajectory)
        imageio.imwrite(out / "topdown.png", topdown)
        env.close()
        bar.update(1)
        size_frames(out / "sizes.png", seed, steps)
        bar.update(1)
        htp_frame(out / "htp.png")
        bar.update(1)
    meta["images"] = list(IMAGES)
    (out / "media.json").write_text(json.dumps(meta, indent=2) + "\n")
    print(f"wrote {', '.join(str(out / i) for i in meta['images'])} and {out / 'media.json'}")
    return meta


# ------------------------------------------------------------------------------------------------------
# The episode sets' path lengths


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


def path_lengths(sets=DEFAULT_SETS, bin_m: float = 10.0, out: Path = Path("docs/media/path_lengths.png"), command=""):
    """Write the histogram PNG ``out`` of the sets' reference path lengths and its JSON beside; returns the JSON.

    :param sets: shipped set names or ``.json.gz`` paths, one panel each.
    :param bin_m: the bin width (m); the sets share one x axis.
    :param out: the PNG; the JSON goes beside it (``.json``).
    :param command: the command line to record.
    """
    if not bin_m > 0:
        raise ValueError(f"--bin must be a width > 0 m, got {bin_m}")
    if Path(out).suffix.lower() != ".png":
        raise ValueError(f"--out {out}: give a .png path (the JSON goes beside it)")
    out = Path(out)
    lengths = {}
    for name in sets:
        ds = load_dataset(name)
        lengths[ds.name] = np.array([e.reference_path_length for e in ds.episodes], dtype=float)
    hi = max(float(v.max()) for v in lengths.values())
    edges = np.arange(0.0, np.ceil(hi / bin_m) * bin_m + bin_m / 2, bin_m)  # one x axis for all
    panels = [draw_panel(name, v, edges) for name, v in lengths.items()]
    cols = 2 if len(panels) > 1 else 1
    rows = -(-len(panels) // cols)
    sheet = np.full((rows * PANEL_H, cols * PANEL_W, 3), 255, np.uint8)
    for i, p in enumerate(panels):
        r, c = divmod(i, cols)
        sheet[r * PANEL_H : (r + 1) * PANEL_H, c * PANEL_W : (c + 1) * PANEL_W] = p
    out.parent.mkdir(parents=True, exist_ok=True)
    if not cv2.imwrite(str(out), sheet):
        raise FileNotFoundError(f"could not write {out}: is its folder writable?")
    record = {
        "figure": "path_lengths",
        "command": command,
        **machine_info(),
        **code_version(),
        "when": utc_now(),
        "bin_m": bin_m,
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
    side = out.with_suffix(".json")
    side.write_text(json.dumps(record, indent=2) + "\n")
    for name, s in record["sets"].items():
        print(f"{name}: {s['episodes']} episodes, G_ref median {s['median_m']} m (min {s['min_m']}, max {s['max_m']})")
    print(f"wrote {out} and {side}")
    return record


# ------------------------------------------------------------------------------------------------------
# Command line


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="mjhot media", description=__doc__.split("\n\n")[0], formatter_class=argparse.RawDescriptionHelpFormatter
    )
    p.epilog = __doc__.split("\n\n", 1)[1]
    sub = p.add_subparsers(dest="what", metavar="{world,paths}", help="one of the two (default: both, as they are)")
    w = sub.add_parser("world", help="a camera frame, a top-down map, one frame per size class and HTP's Fig. 4 view")
    w.add_argument("--seed", type=int, default=0, help="house seed")
    w.add_argument("--size", choices=sorted(SIZE_CLASSES), default="large", help="house size class of frame and map")
    w.add_argument("--steps", type=int, default=150, help="moves of the random walk whose deepest view is shown")
    w.add_argument("--out", type=Path, default=Path("docs/media"), help="folder of the images and media.json")
    h = sub.add_parser("paths", help="histograms of the reference path length G_ref per episode set")
    h.add_argument("--sets", nargs="+", default=list(DEFAULT_SETS), help="shipped set names or .json.gz paths")
    h.add_argument("--bin", type=float, default=10.0, help="bin width in metres (default 10)")
    h.add_argument("--out", type=Path, default=Path("docs/media/path_lengths.png"), help="the PNG (JSON beside)")
    return p


def main(argv: list[str]) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    command = shlex.join(["mjhot", "media", *argv])
    parts = [args.what] if args.what else ["world", "paths"]
    for what in parts:
        a = args if args.what else parser.parse_args([what])  # no part named: each with its defaults
        if what == "world":
            world(a.out, seed=a.seed, size=a.size, steps=a.steps, command=command)
        else:
            path_lengths(a.sets, a.bin, a.out, command=command)
    return 0
