"""What both modes of `mjhot collect` share (`policies.learned.collect`: exploring agents play episodes;
`policies.learned.poses`: poses sampled in the episodes' scenes): their settings, the one function that turns a
render into a labelled frame, the shards' meta, and the checks of the dataset and of the shards' folder."""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from mjhot.episodes.dataset import EpisodeDataset, load_dataset
from policies.htp.config import HTPConfig
from policies.htp.perception import ColourSegmenter, closeness_of
from policies.learned.frames import SCHEMA_VERSION, TrueView, downsample_mask, frame_input, read_meta
from policies.learned.safe import UnsafeFileError
from policies.learned.training.base import check_houses

POSE_PREFIX = "frames-poses-"  # pose-sampled shards; episode shards are frames-<episode id>.npz


@dataclass(frozen=True)
class CollectSettings:
    """``--mode episodes``: exploring agents play the dataset's episodes (module docstring)."""

    dataset: str
    frames: int  # the budget over all episodes
    every: int  # keep every n-th step's frame
    resolution: int  # of the stored frames (the networks' input)
    random_share: float  # share of the episodes the random walk plays
    seed: int
    episodes: int | None = None  # only the dataset's first N episodes

    def per_episode(self, dataset_episodes: int) -> int:
        """Frames each episode may keep: the budget spread evenly over the episodes collected."""
        n = dataset_episodes if self.episodes is None else min(self.episodes, dataset_episodes)
        return max(1, math.ceil(self.frames / n))


@dataclass(frozen=True)
class PoseSettings:
    """``--mode poses``: poses sampled in the scenes of the dataset's episodes (`policies.learned.poses`)."""

    dataset: str
    frames: int  # the budget over all houses
    resolution: int = 128
    object_share: float = 0.5  # share of the poses aimed at an object within 5 m in sight
    seed: int = 0
    houses: int | None = None  # only the dataset's first N houses
    sensors: str = "paper"  # the robot's noise preset: "paper" (noiseless) or "noisy" (the depth noise shows)
    chunk: int = 256  # frames per shard at most

    def per_house(self, dataset_houses: int) -> int:
        """Frames each house gets: the budget spread evenly over the houses collected."""
        n = dataset_houses if self.houses is None else min(self.houses, dataset_houses)
        return max(1, math.ceil(self.frames / n))


def colour_module(k: int, camera) -> ColourSegmenter:
    """HTP's colour module with HTP's own thresholds, for the ``colour_closeness`` comparison labels."""
    cfg = HTPConfig()
    return ColourSegmenter(k, camera, cfg.hue_tol, cfg.sat_tol, cfg.value_frac, cfg.min_pixels, cfg.max_depth)


def frame_row(
    view: TrueView,
    rgb: np.ndarray,
    depth: np.ndarray,
    odom: np.ndarray,
    colour: ColourSegmenter,
    resolution: int,
    explore: np.ndarray,
    has_frontier: np.ndarray,
    step: int,
) -> dict[str, np.ndarray]:
    """One frame's arrays (`policies.learned.frames.ARRAYS`): the robot's RGB-D at ``resolution``, the labels of
    ``view`` (`true_view` of the same physics state), the colour module's closeness, the given exploration
    labels. Both modes build their frames here, so their labels are the same functions of the same renders.

    :param view: `true_view` of the state ``rgb`` and ``depth`` were rendered in.
    :param rgb: the robot's full-resolution RGB.
    :param depth: its depth observation (m), noisy where the sensors are.
    :param odom: the pose the colour module places its detections with (odometry; the true pose for a lone pose).
    :param colour: `colour_module` of the task's K.
    :param resolution: the stored frames' side.
    :param explore: (3,) the sectors' exploration labels.
    :param has_frontier: (3,) whether each sector has a frontier.
    :param step: the episode's step, or the pose's index in its scene.
    """
    k = len(view.closeness) - 2
    colour_c = np.zeros(k + 2, dtype=np.float32)
    for obj, det in colour.detect(rgb, depth, odom).items():
        colour_c[obj] = closeness_of(det.distance)
    small_rgb, small_depth = frame_input(rgb, depth, resolution)
    return {
        "rgb": small_rgb,
        "depth": small_depth,
        "mask": downsample_mask(view.mask, resolution),
        "closeness": view.closeness.astype(np.float32),
        "distance": view.distance.astype(np.float32),
        "visible_px": view.visible_px.astype(np.int32),
        "explore": np.asarray(explore, dtype=np.float32),
        "explore_frontier": np.asarray(has_frontier, dtype=bool),
        "colour_closeness": colour_c,
        "pose": view.pose,
        "step": np.int32(step),
    }


def scene_meta(ds: EpisodeDataset, ep, info, settings, code: dict) -> dict:
    """What every shard's meta says of where its frames come from (both modes)."""
    cfg = HTPConfig()
    return {
        "schema_version": SCHEMA_VERSION,
        "episode_id": ep.episode_id,
        "house": {"size": ep.house_size, "seed": ep.house_seed},
        "split": ds.split,
        "dataset": ds.name,
        "generator_version": ds.generator_version,
        "settings": asdict(settings),
        "camera": asdict(info.camera),
        "visuals": info.visuals,
        "sensors": info.sensors,
        "k": ep.k,
        "objects": [*(f"target_{i}" for i in range(ep.k)), "container", "goal"],
        "colour_module": {"hue_tol": cfg.hue_tol, "sat_tol": cfg.sat_tol, "value_frac": cfg.value_frac},
        "code": code,
    }


def check_dataset(settings) -> EpisodeDataset:
    """The dataset ``settings`` names, refused where it is of the test split or its houses are not of its split
    (learned modules train and are checked on train and val houses only)."""
    if settings.frames < 1:
        raise ValueError(f"--frames must be >= 1, got {settings.frames}")
    if not 8 <= settings.resolution <= 256:
        raise ValueError(f"--resolution must be 8..256 pixels, got {settings.resolution}")
    ds = load_dataset(settings.dataset)
    if ds.split == "test":
        raise ValueError(
            f"dataset {ds.name!r} is of the test split: learned modules train and are checked on train and val "
            "houses only (e.g. --dataset train_mini, val_mini)"
        )
    check_houses(ds, None, "mjhot collect")  # the frames' split is the dataset's: its houses must be of it
    return ds


def same_settings(path: Path, settings) -> bool:
    """Whether the shard at ``path`` was collected with ``settings`` (a resume skips it); an unreadable one is
    not, a pickled one is refused (`UnsafeFileError`)."""
    try:
        return read_meta(path).get("settings") == asdict(settings)
    except UnsafeFileError:
        raise
    except (OSError, ValueError, KeyError):
        return False


def check_folder_mode(out: Path, mode: str) -> None:
    """A folder holds the shards of one mode (its manifest describes them): refuse the other mode's."""
    other = [p for p in out.glob("frames-*.npz") if p.name.startswith(POSE_PREFIX) != (mode == "poses")]
    if other:
        raise ValueError(
            f"{out} holds shards of the other collection mode ({other[0].name}): use another --out for --mode {mode}"
        )
