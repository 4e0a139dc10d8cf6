"""The Long-HOT pick and drop rules on plain positions, with no simulator (docs/design.md, the task rules).

PICKUP takes the closest pickable object within R of the robot that the hand may take: a target object if
fewer than ``capacity`` are held or the container is held; the container only if the hand is empty.
DROP releases everything: near the goal (within R) held targets are delivered and the container is put
down beside the robot; elsewhere everything lands on free floor next to the robot and is pickable again.

"Within R" is one of two reach rules (`REACH_RULES`): ``"line_of_sight"`` (the default: within R and seen
from the robot's camera height, so nothing is picked or delivered through a wall) and ``"distance"`` (the
paper's plain distance rule). The rules here take the sight test as a callable, so they stay free of the
simulator; `mjhot.tasks.longhot` binds it to MuJoCo rays.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from enum import Enum

import numpy as np

PICK_RADIUS = 1.5
CAPACITY = 2
LINE_OF_SIGHT, DISTANCE = "line_of_sight", "distance"
REACH_RULES = (LINE_OF_SIGHT, DISTANCE)

# Whether the robot standing at the first point sees the item (index, or None for the goal) at the second.
SightTest = Callable[[tuple[float, float], tuple[float, float], int | None], bool]


def check_reach_rule(reach: str) -> str:
    if reach not in REACH_RULES:
        raise ValueError(f"unknown reach rule {reach!r}: use one of {', '.join(map(repr, REACH_RULES))}")
    return reach


class Where(Enum):
    FLOOR = "floor"
    HELD = "held"
    DELIVERED = "delivered"


@dataclass
class Item:
    """A target object (``index`` 0..K-1) or the container (``index`` K)."""

    index: int
    is_container: bool
    xy: tuple[float, float]
    where: Where = Where.FLOOR
    ever_picked: bool = False


@dataclass(frozen=True)
class Outcome:
    """What a PICKUP or DROP did, for `info` and for rewards."""

    action: str  # "pickup" | "drop"
    ok: bool
    message: str
    picked: int | None = None  # item index
    first_pick: bool = False
    delivered: tuple[int, ...] = ()
    dropped: tuple[int, ...] = ()
    wrong_pickup: bool = False  # PICKUP with no pickable object within R (appendix A.2)
    unseen: tuple[int, ...] = ()  # items (or the goal, as -1) within R but out of sight


@dataclass
class TransportState:
    """Where every target object and the container are, and the rules that move them."""

    items: list[Item]
    goal: tuple[float, float]
    radius: float = PICK_RADIUS
    capacity: int = CAPACITY
    history: list[Outcome] = field(default_factory=list)
    sees: SightTest | None = None  # None: the distance rule; else within R also needs sees(...) true

    @classmethod
    def new(
        cls,
        objects: Sequence[tuple[float, float]],
        container: tuple[float, float] | None,
        goal: tuple[float, float],
        radius: float = PICK_RADIUS,
        capacity: int = CAPACITY,
        sees: SightTest | None = None,
    ) -> TransportState:
        items = [Item(i, False, (float(x), float(y))) for i, (x, y) in enumerate(objects)]
        if container is not None:
            items.append(Item(len(objects), True, (float(container[0]), float(container[1]))))
        return cls(items, (float(goal[0]), float(goal[1])), radius, capacity, sees=sees)

    # -- views --------------------------------------------------------------------------------------
    @property
    def targets(self) -> list[Item]:
        return [it for it in self.items if not it.is_container]

    @property
    def container(self) -> Item | None:
        return next((it for it in self.items if it.is_container), None)

    @property
    def k(self) -> int:
        return len(self.targets)

    def held(self) -> list[Item]:
        return [it for it in self.items if it.where is Where.HELD]

    def holding_container(self) -> bool:
        c = self.container
        return c is not None and c.where is Where.HELD

    def hand_state(self) -> np.ndarray:
        """K+1 flags: each target held, then the container held (zero when there is none)."""
        out = np.zeros(self.k + 1, dtype=np.float32)
        for it in self.items:
            if it.where is Where.HELD:
                out[it.index] = 1.0
        return out

    def goal_state(self) -> np.ndarray:
        return np.array([it.where is Where.DELIVERED for it in self.targets], dtype=np.float32)

    def delivered_count(self) -> int:
        return int(sum(it.where is Where.DELIVERED for it in self.targets))

    def success(self) -> bool:
        return self.delivered_count() == self.k

    def positions(self, robot_xy: tuple[float, float]) -> list[tuple[float, float]]:
        """Where each item is now; held items travel with the robot."""
        return [robot_xy if it.where is Where.HELD else it.xy for it in self.items]

    # -- rules --------------------------------------------------------------------------------------
    def _may_take(self, it: Item) -> bool:
        held = self.held()
        if it.is_container:
            return not held
        n_targets = sum(not h.is_container for h in held)
        return self.holding_container() or n_targets < self.capacity

    def _seen(self, robot_xy: tuple[float, float], xy: tuple[float, float], index: int | None) -> bool:
        return self.sees is None or bool(self.sees(robot_xy, xy, index))

    def pickup(self, robot_xy: tuple[float, float]) -> Outcome:
        rx, ry = robot_xy
        near = [
            (float(np.hypot(it.xy[0] - rx, it.xy[1] - ry)), it.index, it)
            for it in self.items
            if it.where is Where.FLOOR and np.hypot(it.xy[0] - rx, it.xy[1] - ry) <= self.radius
        ]
        seen = [self._seen(robot_xy, it.xy, i) for _, i, it in near]
        in_reach = [t for t, s in zip(near, seen, strict=True) if s]
        unseen = tuple(i for (_, i, _), s in zip(near, seen, strict=True) if not s)
        if not in_reach:
            why = f"nothing pickable within {self.radius} m"
            if unseen:
                why += f" in sight ({len(unseen)} within reach behind an obstacle)"
            out = Outcome("pickup", False, why, wrong_pickup=True, unseen=unseen)
        else:
            allowed = sorted((d, i, it) for d, i, it in in_reach if self._may_take(it))
            if not allowed:
                nearest = min(in_reach, key=lambda t: (t[0], t[1]))[2]
                why = "container needs empty hands" if nearest.is_container else f"hands full ({self.capacity} objects)"
                out = Outcome("pickup", False, f"cannot take what is in reach: {why}")
            else:
                _, _, it = allowed[0]
                first = not it.ever_picked and not it.is_container
                it.where, it.ever_picked = Where.HELD, True
                name = "container" if it.is_container else f"object {it.index}"
                out = Outcome("pickup", True, f"picked {name}", picked=it.index, first_pick=first)
        self.history.append(out)
        return out

    def drop(
        self,
        robot_xy: tuple[float, float],
        free_spots: Callable[[int], list[tuple[float, float]]],
    ) -> Outcome:
        """``free_spots(n)`` gives ``n`` free floor points next to the robot for what is put down."""
        held = self.held()
        if not held:
            out = Outcome("drop", False, "nothing held")
            self.history.append(out)
            return out
        rx, ry = robot_xy
        near_goal = np.hypot(self.goal[0] - rx, self.goal[1] - ry) <= self.radius
        at_goal = near_goal and self._seen(robot_xy, self.goal, None)
        delivered = []
        if at_goal:
            for it in held:
                if not it.is_container:
                    it.where, it.xy = Where.DELIVERED, self.goal
                    delivered.append(it.index)
        rest = [it for it in held if it.where is Where.HELD]
        spots = free_spots(len(rest)) if rest else []
        for it, spot in zip(rest, spots, strict=True):
            it.where, it.xy = Where.FLOOR, (float(spot[0]), float(spot[1]))
        if at_goal:
            message = f"delivered {len(delivered)}"
        elif near_goal:
            message = "dropped within reach of the goal but out of its sight"
        else:
            message = "dropped away from the goal"
        unseen = (-1,) if near_goal and not at_goal else ()
        out = Outcome(
            "drop", True, message, delivered=tuple(delivered), dropped=tuple(it.index for it in rest), unseen=unseen
        )
        self.history.append(out)
        return out
