"""Task levels of Table 1: geodesic goal-range and object spacing, in metres."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Level:
    name: str
    goal_range: tuple[float, float]  # objects, container and start lie this far (geodesic) from the goal
    obj_dist_min: float  # every object at least this far from every other object
    obj_dist_max: float  # and within this of at least one other


LEVELS: dict[str, Level] = {
    "default": Level("default", (2.0, 15.0), 2.0, 10.0),
    "hard": Level("hard", (5.0, 20.0), 5.0, 20.0),
    "harder": Level("harder", (5.0, 30.0), 5.0, 30.0),
}

K_RANGE = (1, 8)
DEFAULT_K = 4


def get_level(name: str) -> Level:
    if name not in LEVELS:
        raise ValueError(f"unknown level {name!r}: accepted levels are {', '.join(LEVELS)} (Table 1)")
    return LEVELS[name]


def check_k(k: object) -> int:
    if isinstance(k, bool) or not isinstance(k, int) or not K_RANGE[0] <= k <= K_RANGE[1]:
        raise ValueError(f"K (number of target objects) must be an integer in {K_RANGE[0]}..{K_RANGE[1]}, got {k!r}")
    return k
