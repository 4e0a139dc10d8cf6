"""`mjhot calibrate`: fit HTP-NearestFrontier's perception thresholds on train houses, check them on val houses,
print the choice.

Nothing here looks at a test house. Frames come from the shipped ``train_mini`` (fit) and ``val_mini`` (check)
episodes under the benchmark's look (realistic visuals, the episodes' distractors): the robot is put at random
reachable poses 0.5-6 m from each target, the container, the goal and the distractors, facing them within
about 25 degrees, and renders one frame. The ground truth of a frame is, per object, the paper's closeness
label max(1 - d / 5, 0) where the object is in the field of view and in sight (MuJoCo rays from the camera),
0 elsewhere.

1. Colour ranges (``hue_tol``, ``sat_tol``, ``value_frac``, ``min_pixels`` of
   `policies.htp.perception.ColourSegmenter`): a grid, scored by the F1 of "the object is in view within
   5 m" over (frame, object) pairs, where a detection counts as true only within 0.5 m of the object (a
   distractor taken for a target is a false positive). Ties go to the smaller mean closeness error.
2. F_O^th, the closeness the pick-drop module acts above: the pick margin inside R is the 95th percentile of
   (true - estimated distance) over detections closer than 2.5 m, so that 95 % of the picks the agent tries
   are within reach; the drop waits 0.1 m more (a missed drop costs a re-pick).
3. ``--behaviour``: T_p and the smallest frontier (cells), each varied around the default with the others
   fixed, by HTP-NearestFrontier runs on val_mini episodes (``--stride``), chosen by success then SPL.

    mjhot calibrate [--out docs/results/calibration_htp.json] [--behaviour --stride 3]

HTPConfig's defaults are these choices; tests/policies/htp/test_calibration.py keeps them equal.
"""

from __future__ import annotations

import argparse
import itertools
import json
import math
import os
import shlex
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

os.environ.setdefault("MUJOCO_GL", "egl")

from tqdm import tqdm

from mjhot.bench.common import code_version, machine_info
from mjhot.env import make_longhot_env
from mjhot.episodes.dataset import load_dataset
from mjhot.evaluate import evaluate
from mjhot.robot.body import CAMERA_FORWARD
from mjhot.tasks.sight import prop_points, sees_any
from policies.htp.config import HTPConfig
from policies.htp.perception import CLOSENESS_RANGE_M, ColourSegmenter, closeness_of, object_classes

DROP = 4  # with empty hands nothing happens, and the step renders a fresh frame
MATCH_M = 0.5  # a detection within this of the object is that object
# The ranges before this calibration, set by eye on flat-visual frames of the old (test) standard set.
HAND_SET = {"hue_tol": 5, "sat_tol": 25, "value_frac": 0.62, "min_pixels": 20}
GRID = {
    "hue_tol": (3, 4, 5, 6, 8),
    "sat_tol": (15, 25, 40, 60),
    "value_frac": (0.45, 0.55, 0.62, 0.7),
    "min_pixels": (10, 20, 40),
}


@dataclass
class Frame:
    rgb: np.ndarray
    depth: np.ndarray
    pose: np.ndarray  # the robot's own (odometry) pose
    truth_xy: np.ndarray  # (K + 2, 2) object centres
    truth: np.ndarray  # (K + 2,) closeness labels (0: out of view, occluded or beyond 5 m)
    distance: np.ndarray  # (K + 2,) true 2D distances from the base centre


def _aims(ep) -> list[tuple[float, float]]:
    return [*ep.objects, ep.container, ep.goal, *[d.xy for d in ep.distractors]]


def collect(name: str, per_aim: int, seed: int) -> list[Frame]:
    """Frames of the dataset ``name`` (module docstring), ``per_aim`` per object and distractor of each episode."""
    ds = load_dataset(name)
    rng = np.random.default_rng(seed)
    houses: dict[tuple[str, int], list] = {}
    for ep in ds.episodes:
        houses.setdefault((ep.house_size, ep.house_seed), []).append(ep)
    frames: list[Frame] = []
    bar = tqdm(total=len(ds.episodes), desc=f"frames from {name}", unit="ep")
    for eps in houses.values():
        env = make_longhot_env(episodes=eps)
        task = env.task
        shapes = [(c.radius, c.height) for c in object_classes(eps[0].k)]
        mount = task.robot.camera_config.mount_height
        half_fov = math.radians(task.robot.camera_config.fovy) / 2
        for ep in eps:
            task.set_next_episode(ep)
            env.reset()
            truth_xy = np.array([*ep.objects, ep.container, ep.goal], dtype=np.float64)
            for aim in _aims(ep):
                for _ in range(per_aim):
                    for _try in range(50):
                        d, a = rng.uniform(0.5, 6.0), rng.uniform(-math.pi, math.pi)
                        p = np.array([aim[0] + d * math.cos(a), aim[1] + d * math.sin(a)])
                        if task.house.is_reachable(p):
                            break
                    else:
                        continue
                    yaw = math.atan2(aim[1] - p[1], aim[0] - p[0]) + rng.uniform(-0.45, 0.45)
                    task.robot.place(env.physics, float(p[0]), float(p[1]), yaw)
                    ts = env.step(DROP)
                    x, y, th = task.robot.true_pose(env.physics)
                    cam = np.array([x + CAMERA_FORWARD * math.cos(th), y + CAMERA_FORWARD * math.sin(th), mount])
                    truth = np.zeros(len(truth_xy))
                    dist = np.hypot(truth_xy[:, 0] - x, truth_xy[:, 1] - y)
                    for i, (oxy, shape) in enumerate(zip(truth_xy, shapes, strict=True)):
                        bearing = math.atan2(oxy[1] - cam[1], oxy[0] - cam[0]) - th
                        bearing = (bearing + math.pi) % (2 * math.pi) - math.pi
                        if dist[i] >= CLOSENESS_RANGE_M or abs(bearing) > half_fov:
                            continue
                        pts = prop_points((cam[0], cam[1]), tuple(oxy), *shape)
                        if sees_any(env.physics.model.ptr, env.physics.data.ptr, cam, pts):
                            truth[i] = closeness_of(float(dist[i]))
                    obs = ts.observation
                    frames.append(
                        Frame(
                            np.array(obs["robot/rgb"]),
                            np.array(obs["robot/depth"]),
                            np.array(obs["robot/pose"], dtype=np.float64),
                            truth_xy,
                            truth,
                            dist,
                        )
                    )
            bar.update(1)
        env.close()
    bar.close()
    return frames


def score(frames: list[Frame], k: int, camera, params: dict) -> dict:
    """Detection quality of a ColourSegmenter with ``params`` on ``frames`` (module docstring, part 1)."""
    seg = ColourSegmenter(k, camera, **params)
    tp = fp = fn = 0
    abs_err: list[float] = []
    near_err: list[float] = []  # true - estimated distance, detections closer than 2.5 m
    for f in frames:
        dets = seg.detect(f.rgb, f.depth, f.pose)
        pred = np.zeros_like(f.truth)
        for i, det in dets.items():
            c = closeness_of(det.distance)
            if c <= 0:
                continue
            if math.hypot(det.xy[0] - f.truth_xy[i, 0], det.xy[1] - f.truth_xy[i, 1]) > MATCH_M:
                fp += 1  # something else (a distractor, a piece of furniture) taken for object i
                continue
            pred[i] = c
            if f.distance[i] < 2.5:
                near_err.append(float(f.distance[i] - det.distance))
        pos, hit = f.truth > 0, pred > 0
        tp += int((pos & hit).sum())
        fp += int((~pos & hit).sum())
        fn += int((pos & ~hit).sum())
        abs_err.extend(np.abs(pred - f.truth)[pos | hit].tolist())
    precision = tp / max(tp + fp, 1)
    recall = tp / max(tp + fn, 1)
    return {
        "precision": round(precision, 4),
        "recall": round(recall, 4),
        "f1": round(2 * precision * recall / max(precision + recall, 1e-9), 4),
        "closeness_mae": round(float(np.mean(abs_err)) if abs_err else 0.0, 4),
        "pairs_in_view": tp + fn,
        "near_errors_m": near_err,
    }


def _public(s: dict) -> dict:
    out = {k: v for k, v in s.items() if k != "near_errors_m"}
    e = np.asarray(s["near_errors_m"])
    if e.size:
        out["near_error_m"] = {"p50": round(float(np.median(e)), 3), "p95": round(float(np.quantile(e, 0.95)), 3)}
    return out


def val_trial(config: dict, out: Path, stride: int, workers: int, command: str) -> dict:
    """HTP with ``config`` on every ``stride``-th ``val_mini`` episode: its success, SPL and episode count (a
    rerun into the same ``out`` resumes). Also the trial of experiments/tune_distance_weight.py."""
    if load_dataset("val_mini").split != "val":
        raise ValueError("val_mini is not a val-split dataset: choose settings on val houses only")
    s = evaluate(
        "htp", "val_mini", out, stride=stride, workers=workers, agent_kwargs={"config": config}, command=command
    )
    return {"success": s["%Success"], "spl": s["SPL"], "episodes": s["episodes"]}


def behaviour(stride: int, workers: int, base: dict) -> dict:
    """T_p and the smallest frontier by HTP runs on val_mini (module docstring, part 3)."""
    default = HTPConfig()
    trials = {"t_p": (30, default.t_p, 120), "frontier_min_size": (5, default.frontier_min_size, 20)}
    out: dict = {}
    for key, values in trials.items():
        rows = []
        for v in values:
            cfg = {**base, key: v}
            tag = "_".join(f"{a}{b}" for a, b in sorted(cfg.items()))
            command = f"mjhot calibrate --behaviour --stride {stride}"
            r = {"value": v, **val_trial(cfg, Path("runs/calibration") / tag, stride, workers, command)}
            rows.append(r)
            print(f"  {key}={v}: success {r['success']:.1f} SPL {r['spl']:.1f} ({r['episodes']} val episodes)")
        best = max(rows, key=lambda r: (r["success"], r["spl"], r["value"] == getattr(default, key)))
        out[key] = {"chosen": best["value"], "trials": rows}
    return out


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(
        prog="mjhot calibrate", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("--out", default="docs/results/calibration_htp.json", help="the JSON of the choice")
    ap.add_argument("--per-aim", type=int, default=2, help="frames per object and distractor of each episode")
    ap.add_argument("--seed", type=int, default=0, help="seed of the frames' poses (val: seed + 1)")
    ap.add_argument("--behaviour", action="store_true", help="also choose T_p and the frontier size (HTP runs)")
    ap.add_argument("--stride", type=int, default=3, help="--behaviour: every S-th val_mini episode")
    ap.add_argument("--workers", type=int, default=2, help="--behaviour: processes of the HTP runs")
    return ap


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    args = build_parser().parse_args(argv)
    for flag, value in (("--per-aim", args.per_aim), ("--stride", args.stride), ("--workers", args.workers)):
        if value <= 0:
            raise ValueError(f"{flag} must be a positive integer, got {value}")
    t0 = time.time()
    train = collect("train_mini", args.per_aim, args.seed)
    val = collect("val_mini", args.per_aim, args.seed + 1)
    k = load_dataset("train_mini").episodes[0].k
    env = make_longhot_env("train_mini")
    camera = env.task.robot.camera_config
    pick_radius = env.task.config.pick_radius
    env.close()
    current = HAND_SET
    keys = list(GRID)
    results = []
    for combo in tqdm(list(itertools.product(*GRID.values())), desc="colour grid on train", unit="setting"):
        params = dict(zip(keys, combo, strict=True))
        s = score(train, k, camera, params)
        results.append((params, s))
    params, fit = max(results, key=lambda r: (r[1]["f1"], -r[1]["closeness_mae"]))
    on_val = score(val, k, camera, params)
    current_val = score(val, k, camera, current)
    near = np.asarray(fit["near_errors_m"])
    pick_margin = max(0.05, math.ceil(float(np.quantile(near, 0.95)) / 0.05) * 0.05) if near.size else 0.1
    pick_margin = round(pick_margin, 2)
    drop_margin = round(pick_margin + 0.1, 2)
    chosen = {**params, "pick_margin": pick_margin, "drop_margin": drop_margin}
    report = {
        **machine_info(),
        **code_version(),
        "command": shlex.join(["mjhot", "calibrate", *argv]),
        "seconds": round(time.time() - t0, 1),
        "frames": {"train_mini": len(train), "val_mini": len(val)},
        "grid": {k: list(v) for k, v in GRID.items()},
        "chosen": chosen,
        "pick_threshold": round(closeness_of(pick_radius - pick_margin), 4),
        "drop_threshold": round(closeness_of(pick_radius - drop_margin), 4),
        "pick_radius_m": pick_radius,
        "train": _public(fit),
        "val": _public(on_val),
        "hand_set": current,
        "hand_set_val": _public(current_val),
    }
    print(
        f"colour ranges (train F1 {fit['f1']:.3f}, val F1 {on_val['f1']:.3f}; the hand-set ranges: val F1 "
        f"{current_val['f1']:.3f})"
    )
    for key in keys:
        print(f"  {key} = {params[key]}")
    print(
        f"F_O^th: pick margin {pick_margin} m (95th percentile of true - estimated distance under 2.5 m), "
        f"pick threshold {report['pick_threshold']}, drop margin {drop_margin} m, drop threshold "
        f"{report['drop_threshold']} (R = {pick_radius} m)"
    )
    if args.behaviour:
        report["behaviour"] = behaviour(args.stride, args.workers, chosen)
        for key, r in report["behaviour"].items():
            chosen[key] = r["chosen"]
            print(f"  {key} = {r['chosen']}")
    report["seconds"] = round(time.time() - t0, 1)  # the whole calibration, the HTP runs included
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Path(args.out).write_text(json.dumps(report, indent=2) + "\n")
    print(f"wrote {args.out} ({report['seconds']} s)")
    return 0
