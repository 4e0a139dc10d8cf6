"""Perception frames: the network input made from an RGB-D frame, the label definitions, and the shard files
`policies.learned.collect` writes and the trainers read.

One shard per episode, ``frames-<episode_id>.npz`` (numpy, compressed), holding N frames:

==================  ================  ==========================================================================
``rgb``             (N, R, R, 3) u8   the robot's RGB, area-resized to R x R (`frame_input`)
``depth``           (N, R, R) f16     depth in metres, area-resized, missing returns 0
``mask``            (N, R, R) i8      object index of each pixel (0..K-1 targets, K container, K+1 goal), -1 none
``closeness``       (N, K+2) f32      the paper's label max(1 - d / 5, 0); 0 out of view, occluded or beyond 5 m
``distance``        (N, K+2) f32      true 2D distance (m) from the base centre to each object's centre
``visible_px``      (N, K+2) i32      pixels of each object in the full-resolution segmentation render
``explore``         (N, 3) f32        exploration labels of the sectors (-45..-15, -15..15, 15..45 degrees,
                                      left positive), `EXPLORE_SECTORS_DEG`: max(max_o (d_a,o - d_f,o) / 5, 0)
``explore_frontier``(N, 3) bool       the sector has a frontier of the robot's own map (else the label is 0)
``colour_closeness``(N, K+2) f32      HTP's colour module on the same full-resolution frame (for comparison)
``pose``            (N, 3) f64        true pose (x, y, yaw)
``step``            (N,) i32          the step of the episode the frame was taken at
==================  ================  ==========================================================================

and ``meta``, a JSON string: `SCHEMA_VERSION`, the episode dataset's name and generator version, the
collector's settings, the camera, the code version. The labels are those of the paper's section 4.1.
"""

from __future__ import annotations

import json
import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np

from policies.htp.perception import CLOSENESS_RANGE_M
from policies.learned.safe import CorruptFileError, read_npz

SCHEMA_VERSION = 1
SHARD_GLOB = "frames-*.npz"
# The depth the networks see is clipped here and scaled to [0, 1] (the agent's map uses the same range).
MAX_DEPTH_M = 8.0
# A frame shows an object when the segmentation render has at least this many of its pixels (256 x 256:
# a target 5 m away covers about 70).
MIN_VISIBLE_PX = 5
# The exploration sectors of the paper's CNN scorer, degrees around the heading (left positive), in the
# order of the node-directions theta - 1, theta, theta + 1 they are written to.
EXPLORE_SECTORS_DEG: tuple[tuple[float, float], ...] = ((-45.0, -15.0), (-15.0, 15.0), (15.0, 45.0))
EXPLORE_SCALE_M = 5.0
ARRAYS = (
    "rgb",
    "depth",
    "mask",
    "closeness",
    "distance",
    "visible_px",
    "explore",
    "explore_frontier",
    "colour_closeness",
    "pose",
    "step",
)


def frame_input(rgb: np.ndarray, depth: np.ndarray, resolution: int) -> tuple[np.ndarray, np.ndarray]:
    """The robot's frame at the networks' resolution: (R, R, 3) uint8 RGB and (R, R) float16 depth (m),
    both area-averaged; missing depth (NaN, 0) reads 0. The one resize the collector and the modules share."""
    rgb = np.ascontiguousarray(rgb)
    d = np.nan_to_num(np.asarray(depth, dtype=np.float32), nan=0.0, posinf=MAX_DEPTH_M)
    d = np.clip(d, 0.0, MAX_DEPTH_M)
    if rgb.shape[:2] != (resolution, resolution):
        rgb = cv2.resize(rgb, (resolution, resolution), interpolation=cv2.INTER_AREA)
        d = cv2.resize(d, (resolution, resolution), interpolation=cv2.INTER_AREA)
    return rgb, d.astype(np.float16)


def network_input(rgb: np.ndarray, depth: np.ndarray) -> np.ndarray:
    """(..., R, R, 3) uint8 and (..., R, R) depth -> (..., 4, R, R) float32 in [0, 1], channel-first."""
    rgb_f = np.moveaxis(np.asarray(rgb, dtype=np.float32) / 255.0, -1, -3)
    d = np.clip(np.asarray(depth, dtype=np.float32), 0.0, MAX_DEPTH_M)[..., None, :, :] / MAX_DEPTH_M
    return np.concatenate([rgb_f, d], axis=-3)


def downsample_mask(mask: np.ndarray, resolution: int) -> np.ndarray:
    """(H, W) object indices -> (R, R): a cell takes an object's index if any of its pixels shows one (the
    nearest object pixel wins over background), so small far objects survive the resize."""
    h, w = mask.shape
    if (h, w) == (resolution, resolution):
        return mask.astype(np.int8)
    if h % resolution or w % resolution:
        return cv2.resize(mask.astype(np.int16), (resolution, resolution), interpolation=cv2.INTER_NEAREST).astype(
            np.int8
        )
    fh, fw = h // resolution, w // resolution
    blocks = mask.reshape(resolution, fh, resolution, fw).swapaxes(1, 2).reshape(resolution, resolution, -1)
    return blocks.max(axis=-1).astype(np.int8)


def sector_of(bearing_deg: float) -> int | None:
    """Which exploration sector a bearing (degrees, left positive) falls in, or None."""
    for i, (lo, hi) in enumerate(EXPLORE_SECTORS_DEG):
        if lo <= bearing_deg < hi or (i == len(EXPLORE_SECTORS_DEG) - 1 and bearing_deg == hi):
            return i
    return None


def exploration_label(d_agent: Sequence[float], d_frontier: Sequence[float]) -> float:
    """max(max_o (d_a,o - d_f,o) / 5, 0) over the objects given (those not found yet); 0 for none. Objects
    with an unknown distance on either side (inf, NaN) are left out."""
    best = 0.0
    for a, f in zip(d_agent, d_frontier, strict=True):
        if math.isfinite(a) and math.isfinite(f):
            best = max(best, (a - f) / EXPLORE_SCALE_M)
    return best


@dataclass
class FrameSet:
    """Frames of one or more shards, concatenated, with the metas of their shards."""

    arrays: dict[str, np.ndarray]
    metas: list[dict]

    def __len__(self) -> int:
        return int(next(iter(self.arrays.values())).shape[0])

    @property
    def resolution(self) -> int:
        return int(self.arrays["rgb"].shape[1])

    @property
    def k(self) -> int:
        return int(self.metas[0]["k"])


def write_shard(path: Path, arrays: dict[str, np.ndarray], meta: dict) -> None:
    """Write atomically (a crash leaves no half shard: the collector redoes the episode)."""
    missing = [a for a in ARRAYS if a not in arrays]
    if missing:
        raise ValueError(f"a frames shard needs {missing}")
    tmp = path.with_name(path.name + ".tmp.npz")
    np.savez_compressed(tmp, meta=np.array(json.dumps(meta)), **{a: arrays[a] for a in ARRAYS})
    tmp.replace(path)


COLLECT_AGAIN = "delete it and run `mjhot collect` again"


def read_meta(path: Path) -> dict:
    return _meta_of(path, read_npz(path, COLLECT_AGAIN, ["meta"]))


def _meta_of(path: Path, arrays: dict) -> dict:
    try:
        meta = json.loads(str(arrays["meta"]))
    except (KeyError, json.JSONDecodeError) as e:
        raise ValueError(f"{path} is not a readable frames shard (its meta: {e}): {COLLECT_AGAIN}") from None
    if not isinstance(meta, dict):
        raise ValueError(f"{path} is not a readable frames shard (its meta is no JSON object): {COLLECT_AGAIN}")
    return meta


def _check_meta(path: Path, meta: dict) -> None:
    version = meta.get("schema_version")
    if version != SCHEMA_VERSION:
        raise ValueError(
            f"{path} is a frames shard of schema {version}, this code reads schema {SCHEMA_VERSION}: "
            "collect it again with `mjhot collect`"
        )


def shard_paths(folder: str | Path) -> list[Path]:
    folder = Path(folder)
    if not folder.is_dir():
        raise FileNotFoundError(f"no frames folder {folder}: make it with `mjhot collect --out {folder}`")
    paths = sorted(folder.glob(SHARD_GLOB))
    if not paths:
        raise FileNotFoundError(f"{folder} holds no {SHARD_GLOB} shards: make them with `mjhot collect --out {folder}`")
    return paths


def load_frames(folders: str | Path | Iterable[str | Path], keys: Sequence[str] = ARRAYS) -> FrameSet:
    """All shards of ``folders`` (sorted by name), the arrays ``keys`` concatenated. A shard of another
    schema, another K or another resolution than the first is an error naming it."""
    if isinstance(folders, str | Path):
        folders = [folders]
    parts: dict[str, list[np.ndarray]] = {k: [] for k in keys}
    metas: list[dict] = []
    shape: tuple | None = None
    for folder in folders:
        for path in shard_paths(folder):
            try:  # no pickled objects (`policies.learned.safe.read_npz`); each array read once
                arrays = read_npz(path, COLLECT_AGAIN, ["meta", *keys])
            except CorruptFileError as e:
                raise CorruptFileError(str(e).replace("numpy archive", "frames shard", 1)) from None
            meta = _meta_of(path, arrays)
            _check_meta(path, meta)
            arrays = {k: arrays[k] for k in keys}
            images = [a for k, a in arrays.items() if k in ("rgb", "depth", "mask")]
            this = (images[0].shape[1] if images else None, int(meta["k"]))
            if shape is None:
                shape = this
            elif this != shape:
                raise ValueError(
                    f"{path} has resolution {this[0]} and K = {this[1]}, the first shard {shape[0]} and "
                    f"{shape[1]}: train on frames collected with the same settings"
                )
            for k in keys:
                parts[k].append(arrays[k])
            metas.append(meta)
    return FrameSet({k: np.concatenate(v) for k, v in parts.items()}, metas)


@dataclass
class TrueView:
    """What the simulator says the current frame shows of the K + 2 objects (the labels' ground truth)."""

    mask: np.ndarray  # (H, W) int8 object index of each pixel, -1 none
    visible_px: np.ndarray  # (K + 2,) pixels of each object
    distance: np.ndarray  # (K + 2,) m from the base centre to each object's centre
    closeness: np.ndarray  # (K + 2,) max(1 - d / 5, 0) of each object shown, 0 for the others
    pose: np.ndarray  # true (x, y, yaw)
    where: np.ndarray  # (K + 2, 3) where each object is drawn


def true_view(task, physics, k: int) -> TrueView:
    """The segmentation render of the robot's camera in a Long-HOT ``task``: which objects it shows (at least
    `MIN_VISIBLE_PX` pixels, not held) and their closeness labels (section 4.1: max(1 - d / 5, 0) within 5 m)."""
    seg = task.robot.camera.segment(physics)
    mask = np.full(seg.shape, -1, dtype=np.int8)
    for i, g in enumerate(task.prop_geom_ids(physics)):
        mask[seg == g] = i
    visible = np.bincount(mask[mask >= 0].ravel(), minlength=k + 2)
    pose = np.asarray(task.robot.true_pose(physics), dtype=np.float64)
    where = task.prop_positions(physics)
    shown = where[:, 2] > -1.0  # held props wait below the floor
    dist = np.hypot(where[:, 0] - pose[0], where[:, 1] - pose[1])
    closeness = np.where(
        shown & (visible >= MIN_VISIBLE_PX) & (dist < CLOSENESS_RANGE_M), 1.0 - dist / CLOSENESS_RANGE_M, 0.0
    )
    return TrueView(mask, visible, dist, closeness, pose, where)
