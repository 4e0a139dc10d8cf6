"""`PointNavAgent`: drive to a point goal with a planner and the path follower (HTP's low-level controller).

Two modes:

``"ground_truth"``
    Plans on the house's ground-truth occupancy grid, regenerated from ``privileged/house`` like
    `policies.oracle.OracleAgent` (so it needs the task's privileged observations). An upper bound on
    what planning can do, and a check of the world: every episode should be solvable this way.
``"mapping"``
    Builds its own map as it goes (`EgoMap`: ``robot/depth`` + ``robot/pose`` -> `planners.DepthMapper`)
    and plans *optimistically*, unknown cells counted free. The map is a fixed square of
    ``map_size_m`` (100 m) centred on the start pose, whose origin is snapped to the cell lattice; it
    never reads the house. Each plan runs on the window of the map that holds every explored cell, the
    robot and the goal, plus ``plan_pad`` (2 m): outside the explored box everything is unknown (free),
    so a route that exists on the whole map exists in that window, at a fraction of the cost.
    It replans when the map shows an obstacle on the rest of the path (a path point within the radius
    it was planned with of a mapped obstacle), when the robot drifts off the path, when a FORWARD did not
    move it (then the cells in front of it are marked occupied: a bump sensor made of odometry, for
    obstacles the camera cannot see, e.g. low ones right in front of it), and every ``replan_every``
    steps.

Both plan with several inflation margins over the 0.18 m robot radius, widest first (0.12, 0.06, 0.0, as
the oracle: discrete 30-degree headings wander off a path that hugs corners), follow with
`planners.PathFollower`, and after three blocked moves in a row turn to the most open heading on their
map and step into it. Both read the pose from odometry (``robot/pose``, noiseless by default; the
ground-truth mode too, so it drifts off its map when odometry is noisy), and take the goal from the first
step's ``pointgoal`` (distance, bearing) from that pose, which puts it in the odometry frame.

``planner="ompl"`` uses `planners.OMPLPlanner` (its roadmap planner on the fixed ground-truth grid; RRT-
Connect in mapping mode, where the map changes every step and a roadmap would be rebuilt per plan), with
its A* fallback.
"""

from __future__ import annotations

import math

import dm_env
import numpy as np

from mjhot.grid import OccupancyGrid
from mjhot.house import House
from mjhot.robot import RADIUS, CameraConfig
from planners import GridAStar
from planners.egomap import EgoMap
from planners.follower import FORWARD, TURN_LEFT, TURN_RIGHT, FollowerConfig, PathFollower, escape_moves
from planners.path import Path, PathPlanner
from policies.privileged import GroundTruthHouse

MODES = ("ground_truth", "mapping")
PLANNER_NAMES = ("astar", "ompl")


class PointNavAgent:
    """Point-goal navigation by planning and path following; see the module docstring.

    ``requires_privileged`` is True in ground-truth mode (the default) and False in mapping mode.
    ``stats`` counts, over the agent's life: plans, replans forced by the map, bumps, escapes, plans
    that found no path.
    """

    requires_privileged = True

    def __init__(
        self,
        mode: str = "ground_truth",
        planner: str = "astar",
        margins: tuple[float, ...] = (0.12, 0.06, 0.0),
        camera: CameraConfig | None = None,
        map_size_m: float = 100.0,
        max_depth: float = 8.0,
        plan_pad: float = 2.0,
        replan_every: int = 20,
        seed: int = 0,
    ) -> None:
        if mode not in MODES:
            raise ValueError(f"mode must be one of {MODES}, got {mode!r}")
        if planner not in PLANNER_NAMES:
            raise ValueError(f"planner must be one of {PLANNER_NAMES}, got {planner!r}")
        if not margins or any(m < 0 for m in margins):
            raise ValueError(f"margins must be a non-empty tuple of non-negative metres, got {margins!r}")
        self.mode = mode
        self.planner_name = planner
        self.requires_privileged = mode == "ground_truth"
        self.margins = tuple(float(m) for m in margins)
        self.plan_pad = float(plan_pad)
        self.replan_every = int(replan_every)
        mapping = mode == "mapping"
        self._planners: list[PathPlanner] = self._make_planners(planner, mapping, seed)
        self._follower = PathFollower(FollowerConfig(lookahead=0.4))
        self._rng = np.random.default_rng(seed)
        self._camera = camera or CameraConfig()
        self._map = EgoMap(self._camera, size_m=map_size_m, max_depth=max_depth) if mapping else None
        self._ground_truth = GroundTruthHouse("PointNavAgent(mode='ground_truth')", "PointNavConfig(privileged=True)")
        self.stats = {"plans": 0, "replans_map": 0, "bumps": 0, "escapes": 0, "no_path": 0}
        self.reset()

    def _make_planners(self, planner: str, mapping: bool, seed: int) -> list[PathPlanner]:
        if planner == "astar":
            return [GridAStar(robot_radius=RADIUS + m, unknown_is_free=mapping) for m in self.margins]
        from planners.ompl_planner import OMPLPlanner, set_ompl_log_level

        set_ompl_log_level("error")
        kind = "rrt_connect" if mapping else "prm"
        return [
            OMPLPlanner(kind, robot_radius=RADIUS + m, unknown_is_free=mapping, time_budget=0.3, seed=seed)
            for m in self.margins
        ]

    def seed(self, seed: int) -> None:
        """Re-seed the wiggle used when no path comes back."""
        self._rng = np.random.default_rng(seed)

    @property
    def map(self) -> EgoMap | None:
        """The mapping mode's map (None in ground-truth mode)."""
        return self._map

    def reset(self) -> None:
        self._follower.set_path(None)
        self._path_margin = 0.0
        self._stuck = 0
        self._escape: list[int] = []
        self._steps = 0
        self._last_plan_step = 0
        self._goal: np.ndarray | None = None
        self._last_action: int | None = None
        self._last_pose: np.ndarray | None = None

    # -- observations -------------------------------------------------------------------------------
    def _house_for(self, obs: dict) -> House:
        return self._ground_truth(obs)

    @staticmethod
    def goal_from(obs: dict) -> np.ndarray:
        """The goal in the odometry frame, from ``robot/pose`` and ``pointgoal`` (distance, bearing)."""
        pose = np.asarray(obs["robot/pose"], dtype=np.float64)
        dist, bearing = (float(v) for v in np.asarray(obs["pointgoal"], dtype=np.float64)[:2])
        a = pose[2] + bearing
        return np.array([pose[0] + dist * math.cos(a), pose[1] + dist * math.sin(a)])

    # -- planning -----------------------------------------------------------------------------------
    def _planning_grid(self, pose: np.ndarray, goal: np.ndarray) -> OccupancyGrid:
        if self._map is None:
            assert self._ground_truth.house is not None
            return self._ground_truth.house.grid
        m = self._map
        assert m.grid is not None
        pts = [pose[:2], goal]
        if m.explored_box is not None:
            r0, c0, r1, c1 = m.explored_box
            pts += list(m.grid.cell_to_world(np.array([[r0, c0], [r1 - 1, c1 - 1]])))
        view, _ = m.window_around(np.array(pts), self.plan_pad)
        return view.copy()  # planners key caches on content; a copy keeps later map updates out of them

    def _plan(self, pose: np.ndarray, goal: np.ndarray) -> Path | None:
        grid = self._planning_grid(pose, goal)
        self.stats["plans"] += 1
        self._last_plan_step = self._steps
        for margin, planner in zip(self.margins, self._planners, strict=True):
            path = planner.plan(grid, pose[:2], goal)
            if path is not None:
                self._path_margin = margin
                return path
        self.stats["no_path"] += 1
        return None

    # -- acting -------------------------------------------------------------------------------------
    def __call__(self, time_step: dm_env.TimeStep) -> int:
        if time_step.first():
            self.reset()
        obs = time_step.observation
        pose = np.asarray(obs["robot/pose"], dtype=np.float64)
        if self._goal is None:
            self._goal = self.goal_from(obs)
        goal = self._goal
        blocked_forward = (
            self._last_action == FORWARD
            and self._last_pose is not None
            and float(np.hypot(*(pose[:2] - self._last_pose[:2]))) < self._follower.config.blocked_progress
        )
        if self._map is not None:
            if time_step.first() or self._map.grid is None:
                self._map.reset((float(pose[0]), float(pose[1])))
            self._map.integrate(np.asarray(obs["robot/depth"]), pose)
            if blocked_forward:
                self._map.mark_bump(self._last_pose if self._last_pose is not None else pose)
                self.stats["bumps"] += 1
        else:
            self._house_for(obs)
        action = self._act(pose, goal, blocked_forward)
        self._steps += 1
        self._last_action = action
        self._last_pose = pose
        return action

    def _act(self, pose: np.ndarray, goal: np.ndarray, blocked_forward: bool) -> int:
        if blocked_forward:
            self._stuck += 1
        elif self._last_action == FORWARD:
            self._stuck = 0
        if self._escape:  # turning to open space and stepping into it after repeated blocks
            return self._escape.pop(0)
        pose_t = (float(pose[0]), float(pose[1]), float(pose[2]))
        replan = self._follower.needs_replan(pose_t) or blocked_forward
        if not replan and self.replan_every > 0 and self._steps - self._last_plan_step >= self.replan_every:
            replan = True
        path = self._follower.path
        if (
            not replan
            and self._map is not None
            and path is not None
            and self._map.path_blocked(path, pose, RADIUS + self._path_margin)
        ):
            self.stats["replans_map"] += 1
            replan = True
        if replan:
            if blocked_forward and self._stuck >= 3:
                self._stuck = 0
                self.stats["escapes"] += 1
                self._follower.set_path(None)
                self._escape = escape_moves(self._planning_grid(pose, goal), pose)
                return self._escape.pop(0)
            path = self._plan(pose, goal)
            if path is None:  # e.g. wedged inside the inflated margin: wiggle and retry
                self._follower.set_path(None)
                return int(self._rng.choice([TURN_LEFT, TURN_RIGHT, FORWARD]))
            self._follower.set_path(path)
        action = self._follower.next_action(pose_t)
        if action is None:  # at the end of the path but not yet at the goal: step straight at it
            bearing = math.atan2(goal[1] - pose[1], goal[0] - pose[0]) - pose[2]
            bearing = (bearing + math.pi) % (2 * math.pi) - math.pi
            if abs(bearing) > math.radians(16):
                return TURN_LEFT if bearing > 0 else TURN_RIGHT
            return FORWARD
        return action
