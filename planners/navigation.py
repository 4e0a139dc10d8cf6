"""`Navigator`: the one loop that drives the robot to a point goal on an occupancy map.

Plan, follow, count stuck steps, escape, wiggle, step straight at it: the oracle, PointNav and HTP's
low-level controller all drive with it, and differ only in their map (`FixedMap`: a ground-truth grid
that never changes; `EgoMapView`: the agent's own `planners.EgoMap`, planned on optimistically) and in a few
knobs (`NavigatorConfig`).

Per call (`Navigator.act`):

* within ``tolerance`` of the goal it returns None (the caller acts: picks, drops, or is done);
* it replans when it has no path, when the robot drifted off the path or was blocked, when the goal moved by
  more than ``goal_moved``, every ``replan_every`` steps, and when the map shows an obstacle within the
  clearance the path was planned with (a changing map only). A plan tries inflation margins over the body
  radius widest first (discrete 30-degree headings wander off a path that hugs corners; a tight door still
  gets the narrow margin), on each of the map's planning windows in turn, and, for a goal it cannot reach
  (inside an obstacle, or walled off), points pulled back toward the robot by ``pullback`` metres;
* after ``stuck_limit`` blocked FORWARDs (a FORWARD that moved the robot resets the count; turns do not)
  it turns to the most open heading on the map and steps into it (`escape_moves`);
* when no plan comes back (e.g. the robot is wedged inside an inflated margin) it wiggles: a random turn or
  step, and retries;
* at the end of a path that stops short of the goal it steps straight at the goal.

The caller says whether the last FORWARD was blocked (`BumpSensor` tells from odometry: the caller's, as
other modules may drive too, and a bump also marks the agent's map), and passes its step index ``t``: a gap
means another module drove in between, and the loop starts afresh.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, fields
from typing import Any, Protocol

import numpy as np

from mjhot.geometry import bearing
from mjhot.grid import OCCUPIED, OccupancyGrid
from mjhot.robot import RADIUS
from planners.astar import GridAStar
from planners.egomap import EgoMap
from planners.follower import FORWARD, TURN_LEFT, TURN_RIGHT, FollowerConfig, PathFollower
from planners.path import Path, PathPlanner

PLANNER_NAMES = ("astar", "ompl")


def escape_moves(
    grid: OccupancyGrid, pose: np.ndarray, robot_radius: float = RADIUS, turn_deg: float = FollowerConfig.turn_deg
) -> list[int]:
    """After repeated blocked moves: turn to the heading (a whole number of ``turn_deg`` turns away) with the
    longest free run (up to 1 m) on ``grid`` inflated by the body radius (unknown cells count as free), then
    two steps forward. Ties go to the smallest turn, left before right."""
    inflated = grid.inflate(robot_radius)
    half = max(1, round(180.0 / turn_deg))
    order = [0, *[s * n for n in range(1, half + 1) for s in (1, -1)][: 2 * half - 1]]
    best, best_turns = -1.0, 0
    for turns in order:
        yaw = pose[2] + turns * math.radians(turn_deg)
        run = 0.0
        for d in np.arange(0.1, 1.0, 0.05):
            if inflated.value_at((pose[0] + d * math.cos(yaw), pose[1] + d * math.sin(yaw))) == OCCUPIED:
                break
            run = d
        if run > best + 1e-9:
            best, best_turns = run, turns
    move = TURN_LEFT if best_turns > 0 else TURN_RIGHT
    return [move] * abs(best_turns) + [FORWARD, FORWARD]


class BumpSensor:
    """Odometry as a bump sensor: whether the last FORWARD moved the robot less than ``min_progress`` m."""

    def __init__(self, min_progress: float = 0.05) -> None:
        self.min_progress = float(min_progress)
        self.reset()

    def reset(self) -> None:
        self._action: int | None = None
        self._pose: np.ndarray | None = None

    def check(self, pose: np.ndarray) -> bool:
        """Call once per step with the new pose, before `record`-ing the step's action."""
        if self._action != FORWARD or self._pose is None:
            return False
        return float(np.hypot(*(np.asarray(pose[:2]) - self._pose[:2]))) < self.min_progress

    def record(self, action: int, pose: np.ndarray) -> None:
        """The action sent from ``pose``."""
        self._action = int(action)
        self._pose = np.asarray(pose, dtype=np.float64).copy()

    @property
    def last_pose(self) -> np.ndarray | None:
        """The pose the last action was sent from."""
        return self._pose


class NavMap(Protocol):
    """What the loop plans on: the windows to try, the grid to scan for an escape, and whether the map now
    blocks a path planned earlier."""

    def planning_grids(self, pose: np.ndarray, goal: np.ndarray) -> list[OccupancyGrid]: ...

    def escape_grid(self, pose: np.ndarray) -> OccupancyGrid: ...

    def path_blocked(self, path: Path, pose: np.ndarray, radius: float) -> bool: ...


class FixedMap:
    """A grid that does not change (the house's ground truth): plan on all of it; a plan stays valid."""

    def __init__(self, grid: OccupancyGrid) -> None:
        self.grid = grid

    def planning_grids(self, pose: np.ndarray, goal: np.ndarray) -> list[OccupancyGrid]:
        return [self.grid]

    def escape_grid(self, pose: np.ndarray) -> OccupancyGrid:
        return self.grid

    def path_blocked(self, path: Path, pose: np.ndarray, radius: float) -> bool:
        return False


class EgoMapView:
    """The agent's own map, which grows and changes every step. A plan runs first on a window of
    ``local_pad`` m around the robot and the goal (most goals are a few metres off, and a plan's cost grows
    with the window's cells), then on the window that holds every explored cell, the robot and the goal,
    padded by ``plan_pad``: outside the explored box everything is unknown, which an optimistic planner
    counts free, so a route that exists on the whole map exists in that window. ``check_ahead`` bounds the
    5 cm path points re-checked against the map (None: the whole rest of the path). The three come from
    the `NavigatorConfig` (`Navigator.ego_view`)."""

    def __init__(self, egomap: EgoMap, local_pad: float, plan_pad: float, check_ahead: int | None) -> None:
        self.egomap = egomap
        self.local_pad = float(local_pad)
        self.plan_pad = float(plan_pad)
        self.check_ahead = check_ahead

    def planning_grids(self, pose: np.ndarray, goal: np.ndarray) -> list[OccupancyGrid]:
        m = self.egomap
        ends = np.array([pose[:2], goal])
        boxes = [m.box_around(ends, self.local_pad, explored=False), m.box_around(ends, self.plan_pad)]
        if _cells(boxes[0]) >= 0.7 * _cells(boxes[1]):
            boxes = boxes[1:]
        return [m.window(b).copy() for b in boxes]  # planners cache on content: copies keep updates out

    def escape_grid(self, pose: np.ndarray) -> OccupancyGrid:
        return self.egomap.window(self.egomap.box_around(np.array([pose[:2]]), 1.5, explored=False))

    def path_blocked(self, path: Path, pose: np.ndarray, radius: float) -> bool:
        return self.egomap.path_blocked(path, pose, radius, self.check_ahead)


def _cells(box: tuple[int, int, int, int]) -> int:
    return max(box[2] - box[0], 0) * max(box[3] - box[1], 0)


@dataclass(frozen=True)
class NavigatorConfig:
    """The knobs the agents differ in (see the module docstring)."""

    planner: str = "astar"  # or "ompl"
    margins: tuple[float, ...] = (0.12, 0.06, 0.0)  # m over the body radius, widest first
    unknown_is_free: bool = True  # plan optimistically through unknown cells (a map built as it goes)
    snap_radius: float | None = 0.4  # how far an endpoint near an obstacle may move (None: the body radius)
    pullback: tuple[float, ...] = (0.3, 0.6)  # m: closer points to try when the goal cannot be reached
    # A start wedged at a margin (closer than body radius + margin to an obstacle, nothing free within the
    # snap radius): True tries the narrower margins (no other goal frees it, so a wedged margin is not tried
    # again that plan). False, as the shipped results were made: the narrower margins are skipped too, so a
    # robot wedged at the widest margin plans nothing until it wiggles free (docs/design.md).
    wedged_tries_narrower: bool = False
    lookahead: float = 0.4  # m along the path for the follower's aim point
    replan_every: int = 20  # steps (0: only when needed)
    goal_moved: float = 0.5  # m
    stuck_limit: int = 3  # blocked FORWARDs before the escape
    straight_deg: float = 16.0  # at a path's end: turn toward the goal while it is off by more than this
    ompl_time_budget: float = 0.3  # s per OMPL query
    # On an agent's own map (`EgoMapView`): the windows planned on, and how much of a path is re-checked.
    local_pad: float = 4.0  # m around the robot and the goal
    plan_pad: float = 2.0  # m around the explored part, the robot and the goal
    check_ahead: int | None = 60  # 5 cm path points (None: the whole rest of the path)

    def __post_init__(self) -> None:
        if self.planner not in PLANNER_NAMES:
            raise ValueError(f"planner must be one of {PLANNER_NAMES}, got {self.planner!r}")
        if not self.margins or any(m < 0 for m in self.margins):
            raise ValueError(f"margins must be a non-empty tuple of non-negative metres, got {self.margins!r}")
        if self.stuck_limit < 1:
            raise ValueError(f"stuck_limit must be >= 1, got {self.stuck_limit}")

    @classmethod
    def of(cls, who: str, base: Mapping[str, Any], overrides: Mapping[str, Any]) -> NavigatorConfig:
        """An agent's configuration: its ``base`` choices, then a user's ``overrides``; an unknown name is an
        error that names ``who`` and the known options."""
        known = {f.name for f in fields(cls)}
        unknown = sorted(set(overrides) - known)
        if unknown:
            raise ValueError(f"{who}: unknown navigation options {unknown}; known: {sorted(known)}")
        values = {**base, **overrides}
        if "margins" in values:
            values["margins"] = tuple(float(m) for m in values["margins"])
        return cls(**values)


class Navigator:
    """Point-goal driving on a `NavMap` into FORWARD / TURN_LEFT / TURN_RIGHT (module docstring).

    ``stats`` counts, over its life: plans, plans that found no path, escapes, replans forced by the map.
    After each `act`: ``no_path`` (the last call found no route), ``subgoal`` (the goal it drove to),
    ``path`` (the path it follows).
    """

    def __init__(self, config: NavigatorConfig | None = None, seed: int = 0) -> None:
        self.config = config or NavigatorConfig()
        self._planners = self._make_planners(seed)
        self._follower = PathFollower(FollowerConfig(lookahead=self.config.lookahead))
        self._turn_deg = self._follower.config.turn_deg
        self.rng = np.random.default_rng(seed)
        self.stats = {"plans": 0, "no_path": 0, "escapes": 0, "replans_map": 0}
        self.reset()

    def _make_planners(self, seed: int) -> list[PathPlanner]:
        cfg = self.config
        if cfg.planner == "astar":
            return [GridAStar(RADIUS + m, cfg.unknown_is_free, cfg.snap_radius) for m in cfg.margins]
        from planners.ompl_planner import OMPLPlanner, set_ompl_log_level

        set_ompl_log_level("error")
        # A roadmap pays off on a grid that stays fixed; a map that changes every step wants a tree per query.
        kind = "rrt_connect" if cfg.unknown_is_free else "prm"
        return [
            OMPLPlanner(
                kind,
                robot_radius=RADIUS + m,
                unknown_is_free=cfg.unknown_is_free,
                time_budget=cfg.ompl_time_budget,
                seed=seed,
            )
            for m in cfg.margins
        ]

    def seed(self, seed: int) -> None:
        """Re-seed the wiggle."""
        self.rng = np.random.default_rng(seed)

    def set_moves(self, forward_m: float, turn_deg: float) -> None:
        """The size of the environment's FORWARD and TURN (an agent passes its `EnvInfo`'s)."""
        self._follower = PathFollower(
            FollowerConfig(step=forward_m, turn_deg=turn_deg, lookahead=self.config.lookahead)
        )
        self._turn_deg = float(turn_deg)

    def reset(self) -> None:
        self._follower.set_path(None)
        self._goal: np.ndarray | None = None
        self._margin = 0.0
        self._stuck = 0
        self._escape: list[int] = []
        self._last_t = -10
        self._last_plan_t = -(10**9)
        self._last_action: int | None = None
        self.no_path = False
        self.subgoal: np.ndarray | None = None

    @property
    def path(self) -> Path | None:
        return self._follower.path

    def ego_view(self, egomap: EgoMap) -> EgoMapView:
        """``egomap`` as this loop plans on it (the windows and re-checks of its configuration)."""
        cfg = self.config
        return EgoMapView(egomap, cfg.local_pad, cfg.plan_pad, cfg.check_ahead)

    # -- planning -----------------------------------------------------------------------------------
    def _plan(self, nav_map: NavMap, pose: np.ndarray, goal: np.ndarray, t: int) -> Path | None:
        self._last_plan_t = t
        self.stats["plans"] += 1
        grids = nav_map.planning_grids(pose, goal)
        d = float(np.hypot(*(goal - pose[:2])))
        candidates = [goal] + [pose[:2] + (goal - pose[:2]) * (1 - b / d) for b in self.config.pullback if d > b + 0.3]
        wedged: set[int] = set()  # margins at which the start is wedged: another goal will not free it
        for target in candidates:
            for grid in grids:
                for i, (margin, planner) in enumerate(zip(self.config.margins, self._planners, strict=True)):
                    if i in wedged:
                        continue
                    path = planner.plan(grid, pose[:2], target)
                    if path is not None:
                        self._margin = margin
                        return path
                    reason = planner.last_failure.reason.value if planner.last_failure else ""
                    if reason.startswith("start"):
                        if not self.config.wedged_tries_narrower:
                            break  # the narrower margins are left untried (see NavigatorConfig)
                        wedged.add(i)
        self.stats["no_path"] += 1
        return None

    # -- acting -------------------------------------------------------------------------------------
    def act(
        self,
        nav_map: NavMap,
        pose: np.ndarray,
        goal: np.ndarray,
        t: int,
        bumped: bool = False,
        tolerance: float = 0.3,
    ) -> int | None:
        """The move toward ``goal`` from ``pose`` at step ``t``, or None within ``tolerance`` of it."""
        goal = np.asarray(goal, dtype=np.float64)
        pose = np.asarray(pose, dtype=np.float64)
        self.no_path = False
        self.subgoal = goal
        if t != self._last_t + 1:  # another module moved the robot since our last call
            self._follower.set_path(None)
            self._escape = []
            self._stuck = 0
            self._last_action = None
        self._last_t = t
        if self._last_action == FORWARD:
            self._stuck = self._stuck + 1 if bumped else 0
        action = self._decide(nav_map, pose, goal, t, bumped, tolerance)
        self._last_action = action
        return action

    def _decide(
        self, nav_map: NavMap, pose: np.ndarray, goal: np.ndarray, t: int, bumped: bool, tolerance: float
    ) -> int | None:
        cfg = self.config
        if float(np.hypot(*(goal - pose[:2]))) <= tolerance:
            self._escape = []  # arrived: whatever was left of an escape is moot
            return None
        if self._escape:  # turning to open space and stepping into it after repeated blocks
            return self._escape.pop(0)
        pose_t = (float(pose[0]), float(pose[1]), float(pose[2]))
        replan = self._goal is None or float(np.hypot(*(goal - self._goal))) > cfg.goal_moved
        replan = replan or self._follower.needs_replan(pose_t) or bumped
        replan = replan or (cfg.replan_every > 0 and t - self._last_plan_t >= cfg.replan_every)
        path = self._follower.path
        if not replan and path is not None and nav_map.path_blocked(path, pose, RADIUS + self._margin):
            self.stats["replans_map"] += 1
            replan = True
        if replan:
            if bumped and self._stuck >= cfg.stuck_limit:
                self._stuck = 0
                self.stats["escapes"] += 1
                self._follower.set_path(None)
                self._goal = None
                self._escape = escape_moves(nav_map.escape_grid(pose), pose, turn_deg=self._turn_deg)
                return self._escape.pop(0)
            path = self._plan(nav_map, pose, goal, t)
            self._goal = goal
            if path is None:  # e.g. wedged inside the inflated margin: wiggle and retry
                self.no_path = True
                self._follower.set_path(None)
                return int(self.rng.choice([TURN_LEFT, TURN_RIGHT, FORWARD]))
            self._follower.set_path(path)
        action = self._follower.next_action(pose_t)
        if action is None:  # at the path's end but not within tolerance: step straight at the goal
            b = bearing(pose, goal)
            if abs(b) > math.radians(cfg.straight_deg):
                return TURN_LEFT if b > 0 else TURN_RIGHT
            return FORWARD
        return action
