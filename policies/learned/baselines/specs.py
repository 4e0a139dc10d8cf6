"""What each of the paper's flat end-to-end baselines (section 5, appendix B.1 and B.2) observes and chooses
from: NoMap (RGB-D, the hand and goal state, the previous action), OracleMap (Occ) and (Occ+Obj) (the same and
the ground-truth maps), OracleMap-Waypoints (the maps, the hand and goal state alone, waypoint actions). The
networks over these observations are `policies.learned.networks.flat`; the envs and agents
`policies.learned.baselines.flat` and `policies.learned.baselines.waypoints`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from gymnasium import spaces

OCCUPANCY, OBJECTS = "privileged/occupancy_map", "privileged/object_map"
IMAGE_KEYS = ("robot/rgb", "robot/depth")
STATE_KEYS = ("hand_state", "goal_state")
BASE_KEYS = (*IMAGE_KEYS, *STATE_KEYS, "prev_action")


@dataclass(frozen=True)
class Baseline:
    """What a flat baseline observes (the base keys, or only the hand and goal state without ``images``,
    and the ground-truth maps it adds) and how many actions it chooses from."""

    name: str
    label: str
    maps: tuple[str, ...] = ()
    images: bool = True  # RGB-D and the previous action (OracleMap-Waypoints: neither)
    actions: int = 5  # FORWARD, TURN_LEFT, TURN_RIGHT, PICKUP, DROP

    @property
    def keys(self) -> tuple[str, ...]:
        return (BASE_KEYS if self.images else STATE_KEYS) + self.maps

    @property
    def privileged(self) -> bool:
        return bool(self.maps)


BASELINES: dict[str, Baseline] = {
    b.name: b
    for b in (
        Baseline("nomap", "NoMap"),
        Baseline("oraclemap-occ", "OracleMap (Occ)", (OCCUPANCY,)),
        Baseline("oraclemap-occobj", "OracleMap (Occ+Obj)", (OCCUPANCY, OBJECTS)),
        # M = 100 waypoint bins x {PICKUP, DROP} (`policies.learned.baselines.waypoints`).
        Baseline("oraclemap-waypoints", "OracleMap-Waypoints", (OCCUPANCY, OBJECTS), images=False, actions=200),
    )
}


def baseline(name: str) -> Baseline:
    if name not in BASELINES:
        raise ValueError(f"unknown flat baseline {name!r}: choose from {sorted(BASELINES)}")
    return BASELINES[name]


def observation_space(
    k: int, resolution: int, maps: tuple[str, ...] = (), cells: int = 64, images: bool = True
) -> spaces.Dict:
    """The observation space a flat baseline's env gives (`make_baseline_env`), from plain arguments."""
    d: dict[str, spaces.Space] = {
        "goal_state": spaces.Box(0.0, 1.0, (k,), np.float32),
        "hand_state": spaces.Box(0.0, 1.0, (k + 1,), np.float32),
    }
    if images:
        d["prev_action"] = spaces.Box(-1, 4, (1,), np.int32)
        d["robot/depth"] = spaces.Box(0, 255, (1, resolution, resolution), np.uint8)
        d["robot/rgb"] = spaces.Box(0, 255, (3, resolution, resolution), np.uint8)
    d.update({m: spaces.Box(0, 255, (cells, cells), np.uint8) for m in maps})
    return spaces.Dict(d)
