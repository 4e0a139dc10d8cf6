"""The low-level navigation controller: a point goal on the agent's own map -> FORWARD / TURN actions.

A planner (`planners.GridAStar` by default, `planners.OMPLPlanner` RRT-Connect with ``planner="ompl"``)
plans optimistically (unknown cells free) on a window of the map around the robot and the goal (then, if
that fails, on the window around the whole explored part), trying inflation margins over the robot radius
widest first (discrete 30 degree headings wander off a path that hugs corners; a tight door still gets the
narrow margin). `planners.PathFollower` follows the path. It replans when the goal moves by more than
``goal_moved``, when the robot drifts off the path or a FORWARD did not move it, when the map shows an
obstacle within the planned clearance of the next 3 m of the path, and every ``replan_every`` steps. After
three blocked moves in a row it turns to the most open heading on the map and steps into it. A goal the
planner cannot reach (inside an obstacle, or walled off) is retried at points pulled back toward the
robot, since object goals are only approached to within a metre or so.
"""

from __future__ import annotations

import math

import numpy as np

from mjhot.robot import RADIUS
from planners import GridAStar
from planners.follower import FollowerConfig, PathFollower, escape_moves
from planners.path import Path, PathPlanner
from policies.htp.modules import FORWARD, TURN_LEFT, TURN_RIGHT, Module, StepContext

PLANNER_NAMES = ("astar", "ompl")


def bearing_to(pose: np.ndarray, xy: np.ndarray | tuple[float, float]) -> float:
    """Angle (rad, left positive) from the robot's heading to the point ``xy``."""
    a = math.atan2(xy[1] - pose[1], xy[0] - pose[0]) - pose[2]
    return (a + math.pi) % (2 * math.pi) - math.pi


def _cells(box: tuple[int, int, int, int]) -> int:
    return max(box[2] - box[0], 0) * max(box[3] - box[1], 0)


class PlannerController(Module):
    def __init__(
        self,
        planner: str = "astar",
        margins: tuple[float, ...] = (0.12, 0.06, 0.0),
        replan_every: int = 20,
        plan_pad: float = 2.0,
        goal_moved: float = 0.5,
        lookahead: float = 0.4,
        snap_radius: float = 0.4,
        local_pad: float = 4.0,
        seed: int = 0,
    ) -> None:
        super().__init__(seed)
        if planner not in PLANNER_NAMES:
            raise ValueError(f"planner must be one of {PLANNER_NAMES}, got {planner!r}")
        if not margins or any(m < 0 for m in margins):
            raise ValueError(f"margins must be a non-empty tuple of non-negative metres, got {margins!r}")
        self.name = planner
        self.margins = tuple(float(m) for m in margins)
        self.replan_every = int(replan_every)
        self.plan_pad = float(plan_pad)
        self.local_pad = float(local_pad)
        self.goal_moved = float(goal_moved)
        self._planners = self._make_planners(planner, snap_radius, seed)
        self._follower = PathFollower(FollowerConfig(lookahead=lookahead))
        self.stats = {"plans": 0, "no_path": 0, "escapes": 0, "replans_map": 0}
        self.reset()

    def _make_planners(self, planner: str, snap: float, seed: int) -> list[PathPlanner]:
        if planner == "astar":
            return [GridAStar(RADIUS + m, unknown_is_free=True, snap_radius=snap) for m in self.margins]
        from planners.ompl_planner import OMPLPlanner, set_ompl_log_level

        set_ompl_log_level("error")
        return [
            OMPLPlanner("rrt_connect", robot_radius=RADIUS + m, unknown_is_free=True, time_budget=0.3, seed=seed)
            for m in self.margins
        ]

    def reset(self) -> None:
        self._follower.set_path(None)
        self._goal: np.ndarray | None = None
        self._margin = 0.0
        self._stuck = 0
        self._escape: list[int] = []
        self._last_t = -10
        self._last_plan_t = -(10**9)
        self.no_path = False
        self.subgoal: np.ndarray | None = None

    @property
    def path(self) -> Path | None:
        return self._follower.path

    # -- planning -----------------------------------------------------------------------------------
    def _plan(self, ctx: StepContext, goal: np.ndarray) -> Path | None:
        """Plan to ``goal``, or to points pulled back toward the robot if it cannot be reached. Each goal is
        tried first on a window of ``local_pad`` m around the robot and the goal (most goals are a few metres
        off, and a plan's cost grows with the window's cells), then on the whole explored window."""
        m = ctx.map
        pose = ctx.pose
        ends = np.array([pose[:2], goal])
        boxes = [m.box_around(ends, self.local_pad, explored=False), m.box_around(ends, self.plan_pad)]
        if _cells(boxes[0]) >= 0.7 * _cells(boxes[1]):
            boxes = boxes[1:]
        grids = [m.window(b).copy() for b in boxes]  # planners cache on content: copies keep updates out
        self._last_plan_t = ctx.t
        self.stats["plans"] += 1
        d = float(np.hypot(*(goal - pose[:2])))
        candidates = [goal] + [pose[:2] + (goal - pose[:2]) * (1 - b / d) for b in (0.3, 0.6) if d > b + 0.3]
        for target in candidates:
            for grid in grids:
                for margin, planner in zip(self.margins, self._planners, strict=True):
                    path = planner.plan(grid, pose[:2], target)
                    if path is not None:
                        self._margin = margin
                        return path
                    reason = planner.last_failure.reason.value if planner.last_failure else ""
                    if reason.startswith("start"):
                        break  # the start is wedged: a narrower margin might free it, another goal will not
        self.stats["no_path"] += 1
        return None

    # -- acting -------------------------------------------------------------------------------------
    def act(self, ctx: StepContext, goal: np.ndarray, tolerance: float = 0.3) -> int | None:
        goal = np.asarray(goal, dtype=np.float64)
        pose = ctx.pose
        self.no_path = False
        self.subgoal = goal
        if ctx.t != self._last_t + 1:  # another module moved the robot since our last call
            self._follower.set_path(None)
            self._escape = []
            self._stuck = 0
        self._last_t = ctx.t
        if float(np.hypot(*(goal - pose[:2]))) <= tolerance:
            return None
        self._stuck = self._stuck + 1 if ctx.bumped else 0
        if self._escape:
            return self._escape.pop(0)
        pose_t = (float(pose[0]), float(pose[1]), float(pose[2]))
        replan = self._goal is None or float(np.hypot(*(goal - self._goal))) > self.goal_moved
        replan = replan or self._follower.needs_replan(pose_t) or ctx.bumped
        replan = replan or (self.replan_every > 0 and ctx.t - self._last_plan_t >= self.replan_every)
        path = self._follower.path
        if not replan and path is not None and ctx.map.path_blocked(path, pose, RADIUS + self._margin, 60):
            self.stats["replans_map"] += 1
            replan = True
        if replan:
            if ctx.bumped and self._stuck >= 3:
                self._stuck = 0
                self.stats["escapes"] += 1
                self._follower.set_path(None)
                self._goal = None
                view = ctx.map.window(ctx.map.box_around(np.array([pose[:2]]), 1.5, explored=False))
                self._escape = escape_moves(view, pose)
                return self._escape.pop(0)
            path = self._plan(ctx, goal)
            self._goal = goal
            if path is None:
                self.no_path = True
                self._follower.set_path(None)
                return int(self.rng.choice([TURN_LEFT, TURN_RIGHT, FORWARD]))
            self._follower.set_path(path)
        action = self._follower.next_action(pose_t)
        if action is None:  # at the path's end but not within tolerance: step straight at the goal
            b = bearing_to(pose, goal)
            if abs(b) > math.radians(16):
                return TURN_LEFT if b > 0 else TURN_RIGHT
            return FORWARD
        return action
