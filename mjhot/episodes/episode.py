"""One Long-HOT episode as data: house, level, start pose, goal, container, objects, reference path; and
`check_scene`, whether an episode's points stand in its house's reachable free space."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from mjhot.episodes.distractors import Distractor
from mjhot.episodes.errors import DatasetError
from mjhot.episodes.levels import LEVELS, check_k
from mjhot.house.spec import SIZE_CLASSES

if TYPE_CHECKING:
    from mjhot.house import House

Point = tuple[float, float]


@dataclass(frozen=True)
class Episode:
    episode_id: str
    house_seed: int
    house_size: str
    level: str
    start: tuple[float, float, float]  # x, y, yaw
    goal: Point
    container: Point
    objects: tuple[Point, ...]
    reference_path_length: float  # G_ref, appendix B.4
    reference_order: tuple[int, ...]  # the order G_ref visits the objects in (after the container)
    object_goal_distances: tuple[float, ...]  # geodesic object-to-goal distances at the start
    distractors: tuple[Distractor, ...] = ()  # props near the target palette (mjhot.episodes.distractors)

    @property
    def k(self) -> int:
        return len(self.objects)

    def to_json(self) -> dict:
        r = lambda v: round(float(v), 4)  # noqa: E731 - 0.1 mm is far below the 5 cm grid
        return {
            "episode_id": self.episode_id,
            "house": {"seed": self.house_seed, "size": self.house_size},
            "level": self.level,
            "start": [r(self.start[0]), r(self.start[1]), r(self.start[2])],
            "goal": [r(v) for v in self.goal],
            "container": [r(v) for v in self.container],
            "objects": [[r(x), r(y)] for x, y in self.objects],
            "reference_path_length": r(self.reference_path_length),
            "reference_order": list(self.reference_order),
            "object_goal_distances": [r(d) for d in self.object_goal_distances],
            "distractors": [d.to_json() for d in self.distractors],
        }

    @classmethod
    def from_json(cls, rec: object, where: str = "episode") -> Episode:
        if not isinstance(rec, dict):
            raise DatasetError(f"{where}: expected an object, got {type(rec).__name__}")
        try:
            house = rec["house"]
            size = house["size"]
            if size not in SIZE_CLASSES:
                raise DatasetError(f"{where}: house.size {size!r} is not one of {sorted(SIZE_CLASSES)}")
            level = rec["level"]
            if level not in LEVELS:
                raise DatasetError(f"{where}: level {level!r} is not one of {sorted(LEVELS)}")
            objects = tuple(_point(p, f"{where}.objects[{i}]") for i, p in enumerate(rec["objects"]))
            check_k(len(objects))
            start = tuple(float(v) for v in rec["start"])
            if len(start) != 3 or not all(math.isfinite(v) for v in start):
                raise DatasetError(f"{where}: start must be [x, y, yaw] finite numbers, got {rec['start']!r}")
            order = tuple(int(i) for i in rec["reference_order"])
            if sorted(order) != list(range(len(objects))):
                raise DatasetError(f"{where}: reference_order must be a permutation of the object indices")
            dists = tuple(float(d) for d in rec["object_goal_distances"])
            if len(dists) != len(objects):
                raise DatasetError(f"{where}: object_goal_distances needs one value per object")
            if not all(math.isfinite(d) and d >= 0 for d in dists):
                raise DatasetError(f"{where}: object_goal_distances must be finite distances >= 0 m, got {dists}")
            g_ref = float(rec["reference_path_length"])
            if not (math.isfinite(g_ref) and g_ref > 0):  # SPL divides by it
                raise DatasetError(
                    f"{where}: reference_path_length must be a finite length > 0 m, got {g_ref!r}; regenerate the "
                    "dataset with `mjhot generate`"
                )
            if "distractors" not in rec:  # schema 2: every episode lists them, [] for none
                raise DatasetError(
                    f"{where}: missing field 'distractors' (schema 2 lists each episode's, [] for none); regenerate "
                    "the dataset with `mjhot generate`"
                )
            return cls(
                episode_id=str(rec["episode_id"]),
                house_seed=int(house["seed"]),
                house_size=size,
                level=level,
                start=start,  # type: ignore[arg-type]
                goal=_point(rec["goal"], f"{where}.goal"),
                container=_point(rec["container"], f"{where}.container"),
                objects=objects,
                reference_path_length=g_ref,
                reference_order=order,
                object_goal_distances=dists,
                distractors=tuple(
                    Distractor.from_json(d, f"{where}.distractors[{i}]") for i, d in enumerate(rec["distractors"])
                ),
            )
        except KeyError as e:
            raise DatasetError(f"{where}: missing field {e.args[0]!r}") from None
        except (TypeError, ValueError) as e:
            if isinstance(e, DatasetError):
                raise
            raise DatasetError(f"{where}: {e}") from None


def _point(value: object, where: str) -> Point:
    try:
        x, y = (float(v) for v in value)  # type: ignore[union-attr]
    except (TypeError, ValueError):
        raise DatasetError(f"{where}: expected [x, y], got {value!r}") from None
    if not (math.isfinite(x) and math.isfinite(y)):
        raise DatasetError(f"{where}: coordinates must be finite, got {value!r}")
    return (x, y)


def check_scene(house: House, ep: Episode) -> None:
    """Raise `ValueError` unless ``ep`` is an episode of ``house`` whose start and props all stand in the
    robot's reachable free space."""
    if (ep.house_seed, ep.house_size) != (house.seed, house.size_class):
        raise ValueError(
            f"episode {ep.episode_id} is for house {ep.house_size}/{ep.house_seed}, not {house.size_class}/{house.seed}"
        )
    named = [("start", ep.start[:2]), ("goal", ep.goal), ("container", ep.container)]
    named += [(f"objects[{i}]", o) for i, o in enumerate(ep.objects)]
    for what, pt in named:
        if not bool(house.is_reachable(np.asarray(pt))):
            raise ValueError(
                f"episode {ep.episode_id}: {what} ({pt[0]:.3f}, {pt[1]:.3f}) is not in the reachable free space of "
                f"house {ep.house_size}/{ep.house_seed} (an obstacle or a cut-off pocket); regenerate the dataset "
                "with `mjhot generate`"
            )
