"""Perception frames: the network input made from an RGB-D frame, the label definitions, and the shard files
`policies.learned.collect` writes and the trainers read.

A shard, ``frames-<name>.npz`` (numpy, compressed), holds N frames of one scene: one episode's
(``--mode episodes``: the frames an exploring agent saw, ``frames-<episode_id>.npz``) or a chunk of at most
``--chunk`` poses sampled in one episode's scene (``--mode poses``: ``frames-poses-<episode_id>-<c>.npz``):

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
``step``            (N,) i32          episodes: the step of the episode the frame was taken at; poses: the
                                      pose's index in its scene (chunk c holds poses c * chunk onwards)
==================  ================  ==========================================================================

and ``meta``, a JSON string: `SCHEMA_VERSION`, ``mode`` ("episodes" or "poses"), ``frames`` (N, so a
stream knows its length from the metas alone), ``explore_labels`` (False for pose-sampled frames: a lone pose
has no map of its own, so their ``explore`` is 0 and ``explore_frontier`` False everywhere, and the
exploration CNN must not learn from them), the episode dataset's name and generator version, the collector's
settings, the camera, the sensors, the code version. The labels are those of the paper's section 4.1.

Format. Shards stay numpy ``.npz`` (zip, deflate): no dependency beyond numpy, loaded with
``allow_pickle=False`` (`policies.learned.safe.read_npz`: a shard never runs code), written whole to a
temporary name and renamed (a crash leaves no half shard, and a rerun resumes shard by shard), and the
shard is the chunk: a pose-sampled shard holds at most ``--chunk`` frames, an episode's at most its steps
over ``--every``, so `FrameStream` reads a data set larger than memory one shard (or a few, to shuffle) at a
time. HDF5 or zarr would add chunks inside a file, which nothing here needs (frames are read whole, in
shuffled shard order), at the cost of a new dependency and, for HDF5, files a crash mid-append can corrupt.

Schema 2 (this code) added ``mode``, ``frames``, ``explore_labels`` and the pose-sampled shards; a schema-1
shard (episodes only, the same arrays) still reads, as an episode shard with exploration labels. Any other
schema is refused with a `SchemaVersionError`.
"""

from __future__ import annotations

import json
import math
import zipfile
from collections.abc import Iterable, Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np

from mjhot.tasks.scene import object_shape
from policies.learned.safe import CorruptFileError, read_npz

# The paper's closeness label max(1 - d / 5, 0) (section 4.1): objects farther than this (m), or out of view,
# score 0. The labels here and HTP's colour closeness (`policies.htp.perception`) both read it.
CLOSENESS_RANGE_M = 5.0
SCHEMA_VERSION = 2
# The schemas this code reads: 1 has the same arrays, from episodes only (its meta lacks mode and frames).
READABLE_SCHEMAS = (1, 2)
MODES = ("episodes", "poses")
SHARD_GLOB = "frames-*.npz"
SHARD_DEFLATE_LEVEL = 1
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


class SchemaVersionError(ValueError):
    """A frames shard of a schema this code does not read (`READABLE_SCHEMAS`): collect it again."""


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
    """Write a shard atomically (a crash leaves no half shard: the collector redoes it); its meta gets the
    frame count under ``frames`` (and ``mode`` "episodes" where the caller names none).

    :param path: the shard's file, ``frames-*.npz``.
    :param arrays: every array of `ARRAYS`, all with the same number of frames.
    :param meta: plain JSON data; ``schema_version`` is the caller's (the collector writes `SCHEMA_VERSION`).
    """
    missing = [a for a in ARRAYS if a not in arrays]
    if missing:
        raise ValueError(f"a frames shard needs {missing}")
    counts = {a: int(np.shape(arrays[a])[0]) for a in ARRAYS}
    if len(set(counts.values())) != 1:
        raise ValueError(f"a frames shard's arrays hold as many frames each, got {counts}")
    meta = {"mode": "episodes", **meta, "frames": counts["step"]}
    tmp = path.with_name(path.name + ".tmp.npz")
    # What np.savez_compressed writes (a zip of .npy members, deflated), at deflate level 1: a third of the
    # time of its default level for files a fifth larger, and no object arrays (allow_pickle=False).
    with zipfile.ZipFile(tmp, "w", compression=zipfile.ZIP_DEFLATED, compresslevel=SHARD_DEFLATE_LEVEL) as z:
        for name, value in [("meta", np.array(json.dumps(meta))), *((a, arrays[a]) for a in ARRAYS)]:
            with z.open(f"{name}.npy", "w", force_zip64=True) as f:
                np.lib.format.write_array(f, np.asanyarray(value), allow_pickle=False)
    tmp.replace(path)


COLLECT_AGAIN = "delete it and run `mjhot collect` again"


def read_meta(path: Path) -> dict:
    """The meta of shard ``path`` (its other arrays are not read), whatever its schema."""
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
    if version not in READABLE_SCHEMAS:
        raise SchemaVersionError(
            f"{path} is a frames shard of schema {version}, this code reads schemas "
            f"{', '.join(map(str, READABLE_SCHEMAS))}: collect it again with `mjhot collect`"
        )
    mode = meta.get("mode", "episodes")
    if mode not in MODES:
        raise ValueError(f"{path} is a frames shard of unknown mode {mode!r}: {COLLECT_AGAIN}")


def shard_paths(folder: str | Path) -> list[Path]:
    """The shards of ``folder``, sorted by name; a missing or empty folder is an error naming the command."""
    folder = Path(folder)
    if not folder.is_dir():
        raise FileNotFoundError(f"no frames folder {folder}: make it with `mjhot collect --out {folder}`")
    paths = sorted(folder.glob(SHARD_GLOB))
    if not paths:
        raise FileNotFoundError(f"{folder} holds no {SHARD_GLOB} shards: make them with `mjhot collect --out {folder}`")
    return paths


def _folders(folders: str | Path | Iterable[str | Path]) -> list[Path]:
    return [Path(folders)] if isinstance(folders, str | Path) else [Path(f) for f in folders]


@dataclass
class Shard:
    """One shard read: its file, its meta and the arrays asked for."""

    path: Path
    meta: dict
    arrays: dict[str, np.ndarray]

    def __len__(self) -> int:
        return int(self.meta["frames"])


def read_shard(path: Path, keys: Sequence[str] = ARRAYS) -> Shard:
    """Shard ``path``'s arrays ``keys`` (no pickled objects: `policies.learned.safe.read_npz`), its schema
    checked (`SchemaVersionError` for one this code does not read).

    :param path: a ``frames-*.npz`` file.
    :param keys: the arrays to read (each read once, now).
    """
    try:
        arrays = read_npz(path, COLLECT_AGAIN, ["meta", *keys])
    except CorruptFileError as e:
        raise CorruptFileError(str(e).replace("numpy archive", "frames shard", 1)) from None
    meta = _meta_of(path, arrays)
    _check_meta(path, meta)
    arrays = {k: arrays[k] for k in keys}
    if "frames" not in meta:  # schema 1 did not record it
        meta = {**meta, "frames": int(next(iter(arrays.values())).shape[0]) if arrays else _count(path)}
    return Shard(path, meta, arrays)


def _count(path: Path) -> int:
    return int(read_npz(path, COLLECT_AGAIN, ["step"])["step"].shape[0])


class FrameStream:
    """The shards of ``folders`` (sorted by name, folder by folder) as a stream: iterating reads one shard at a
    time, so the memory it holds is one shard's (at most ``--chunk`` frames of a pose-sampled collection)
    however large the data set; `batches` shuffles within a few shards at a time. Every shard must have the
    resolution and K of the first (an error naming the one that differs).

    :param folders: one frames folder or several.
    :param keys: the arrays to read of each shard (`ARRAYS` by default; the trainers read a few).
    """

    def __init__(self, folders: str | Path | Iterable[str | Path], keys: Sequence[str] = ARRAYS) -> None:
        self.keys = tuple(keys)
        self.paths = [p for folder in _folders(folders) for p in shard_paths(folder)]
        self._metas: list[dict] | None = None
        self._shape: tuple | None = None
        self._resolution: int | None = None

    @property
    def metas(self) -> list[dict]:
        """Every shard's meta, read (and schema-checked) without their arrays."""
        if self._metas is None:
            metas = []
            for path in self.paths:
                meta = read_meta(path)
                _check_meta(path, meta)
                metas.append(meta if "frames" in meta else {**meta, "frames": _count(path)})
            self._metas = metas
        return self._metas

    def __len__(self) -> int:
        return sum(int(m["frames"]) for m in self.metas)

    @property
    def k(self) -> int:
        return int(self.metas[0]["k"])

    @property
    def resolution(self) -> int:
        """The frames' side in pixels (the first shard's images, read once; `_checked` holds every other shard
        to it)."""
        if self._resolution is None:
            images = [key for key in ("rgb", "depth", "mask") if key in self.keys] or ["rgb"]
            self._resolution = int(read_shard(self.paths[0], images[:1]).arrays[images[0]].shape[1])
        return self._resolution

    def _checked(self, shard: Shard) -> Shard:
        images = [a for k, a in shard.arrays.items() if k in ("rgb", "depth", "mask")]
        this = (images[0].shape[1] if images else None, int(shard.meta["k"]))
        if self._shape is None:
            self._shape = this
        elif this != self._shape:
            raise ValueError(
                f"{shard.path} has resolution {this[0]} and K = {this[1]}, the first shard {self._shape[0]} and "
                f"{self._shape[1]}: train on frames collected with the same settings"
            )
        return shard

    def __iter__(self) -> Iterator[Shard]:
        return self.shards()

    def shards(self, order: Sequence[int] | None = None) -> Iterator[Shard]:
        """The shards one at a time, in name order or in ``order`` (indices into `paths`).

        :param order: which shards, in what order (None: all, by name).
        """
        for i in range(len(self.paths)) if order is None else order:
            yield self._checked(read_shard(self.paths[i], self.keys))

    def batches(
        self, size: int, rng: np.random.Generator | None = None, buffer: int = 4, drop_last: bool = False
    ) -> Iterator[dict[str, np.ndarray]]:
        """Batches of ``size`` frames (dicts of `keys`), every frame once per pass. With ``rng`` the shards come
        in a random order and the frames of ``buffer`` shards at a time are shuffled together; without, in order.
        The memory held is about twice ``buffer`` shards (the shards read and their shuffled pool).

        :param size: frames per batch (the last one may be smaller unless ``drop_last``).
        :param rng: shuffles shards and frames; None keeps the files' order.
        :param buffer: shards mixed at a time (more: better mixing, more memory).
        :param drop_last: leave out a last batch smaller than ``size``.
        """
        if size < 1 or buffer < 1:
            raise ValueError(f"a batch holds at least one frame and the buffer one shard, got {size} and {buffer}")
        order = rng.permutation(len(self.paths)) if rng is not None else np.arange(len(self.paths))
        carry: dict[str, np.ndarray] | None = None
        for g in range(0, len(order), buffer):
            parts = [s.arrays for s in self.shards([int(i) for i in order[g : g + buffer]])]
            if carry is not None:
                parts.insert(0, carry)
            pool = {k: np.concatenate([p[k] for p in parts]) for k in self.keys}
            del parts
            n = int(pool[self.keys[0]].shape[0])
            idx = rng.permutation(n) if rng is not None else np.arange(n)
            full = n - n % size
            for b in range(0, full, size):
                yield {k: v[idx[b : b + size]] for k, v in pool.items()}
            carry = {k: v[idx[full:]] for k, v in pool.items()} if full < n else None
            del pool  # before the next shards are read: one pool at a time
        if carry is not None and not drop_last:
            yield carry


def load_frames(folders: str | Path | Iterable[str | Path], keys: Sequence[str] = ARRAYS) -> FrameSet:
    """All shards of ``folders`` (sorted by name), the arrays ``keys`` concatenated in memory (`FrameStream`
    reads a data set too large for that). A shard of an unread schema (`SchemaVersionError`), another K or
    another resolution than the first is an error naming it.

    :param folders: one frames folder or several.
    :param keys: the arrays to load.
    """
    parts: dict[str, list[np.ndarray]] = {k: [] for k in keys}
    metas: list[dict] = []
    for shard in FrameStream(folders, keys):
        for k in keys:
            parts[k].append(shard.arrays[k])
        metas.append(shard.meta)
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
    camera = task.robot.camera
    where = task.prop_positions(physics)
    shown = where[:, 2] > -1.0  # held props wait below the floor
    mask = np.full((camera.height, camera.width), -1, dtype=np.int8)
    # The segmentation pass only where an object's bounding sphere reaches into the view: a frame of none
    # has an empty mask without it (the same labels, a render fewer).
    bounds = np.array([math.hypot(*object_shape(i, k)) for i in range(k + 2)])
    if (shown & camera.could_show(physics, where, bounds)).any():
        seg = camera.segment(physics)
        for i, g in enumerate(task.prop_geom_ids(physics)):
            mask[seg == g] = i
    visible = np.bincount(mask[mask >= 0].ravel(), minlength=k + 2)
    pose = np.asarray(task.robot.true_pose(physics), dtype=np.float64)
    dist = np.hypot(where[:, 0] - pose[0], where[:, 1] - pose[1])
    closeness = np.where(
        shown & (visible >= MIN_VISIBLE_PX) & (dist < CLOSENESS_RANGE_M), 1.0 - dist / CLOSENESS_RANGE_M, 0.0
    )
    return TrueView(mask, visible, dist, closeness, pose, where)
