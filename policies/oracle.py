"""`OracleAgent`: the reference trajectory on the ground-truth map, through the discrete actions.

It picks the container first, then the closest remaining object (geodesic, from where it is), then drops
everything at the goal -- the order of G_ref (appendix B.4) -- and drives there with grid A* and the path
follower. It reads only observations, the privileged ones included (true pose, object states, the house
id from which it regenerates the ground-truth grid): the upper bound, and a check that every episode can
be solved in the simulated world.
"""

from __future__ import annotations

import math

import dm_env
import numpy as np

from mjhot.geodesic import GeodesicCache
from mjhot.house import House
from planners import GridAStar
from planners.follower import FORWARD, TURN_LEFT, TURN_RIGHT, FollowerConfig, PathFollower
from policies.privileged import GroundTruthHouse

PICKUP, DROP = 3, 4
FLOOR, HELD, DELIVERED = 0.0, 1.0, 2.0


class OracleAgent:
    requires_privileged = True

    def __init__(
        self,
        approach: float = 0.9,
        margins: tuple[float, ...] = (0.12, 0.06, 0.0),
        capacity: int = 2,
        seed: int = 0,
    ) -> None:
        self.approach = approach  # act within this of the target (the rules allow 1.5 m)
        self.capacity = capacity
        # Plan with a wide berth first (discrete 30-degree headings wander off a path that hugs corners) and
        # narrow it only where a passage is too tight for the wide one.
        self._planners = [GridAStar(robot_radius=0.18 + m) for m in margins]
        self._follower = PathFollower(FollowerConfig(lookahead=0.4))
        self._rng = np.random.default_rng(seed)
        self._ground_truth = GroundTruthHouse("OracleAgent", "LongHOTConfig(privileged=True)")
        self._geodesics: GeodesicCache | None = None
        self.reset()

    def seed(self, seed: int) -> None:
        """Re-seed the wiggle used when no path comes back (evaluation seeds each episode)."""
        self._rng = np.random.default_rng(seed)

    def reset(self) -> None:
        self._target: tuple[str, int] | None = None
        self._follower.set_path(None)
        self._stuck = 0
        self._escape: list[int] = []

    def _house_for(self, obs: dict) -> House:
        house = self._ground_truth(obs)
        if self._geodesics is None or self._geodesics.grid is not house.grid:
            self._geodesics = GeodesicCache(house.grid, house.reachable)
        return house

    @staticmethod
    def _escape_moves(house: House, pose: np.ndarray) -> list[int]:
        """Turn to the 30-degree heading with the longest free run on the ground-truth grid, then two steps."""
        grid = house.grid.inflate(0.18)
        best, best_turns = -1.0, 0
        for turns in range(-5, 7):
            yaw = pose[2] + turns * math.radians(30)
            run = 0.0
            for d in np.arange(0.1, 1.0, 0.05):
                if grid.value_at((pose[0] + d * math.cos(yaw), pose[1] + d * math.sin(yaw))) != 0:
                    break
                run = d
            if run > best + 1e-9:
                best, best_turns = run, turns
        move = TURN_LEFT if best_turns > 0 else TURN_RIGHT
        return [move] * abs(best_turns) + [FORWARD, FORWARD]

    def _choose(self, pose: np.ndarray, objs: np.ndarray) -> tuple[str, int, np.ndarray]:
        """What to go for next: ("container" | "object" | "goal", index, position)."""
        k = len(objs) - 2
        where = objs[:, 2]
        held = [i for i in range(k) if where[i] == HELD]
        floor = [i for i in range(k) if where[i] == FLOOR]
        container_held = where[k] == HELD
        if where[k] == FLOOR and not held and floor:
            return "container", k, objs[k, :2]
        if floor and (container_held or len(held) < self.capacity):
            assert self._geodesics is not None
            d = [self._geodesics.field(tuple(objs[i, :2])).at_nearest(tuple(pose[:2])) for i in floor]
            i = floor[int(np.argmin(d))]
            return "object", i, objs[i, :2]
        return "goal", k + 1, objs[k + 1, :2]

    def __call__(self, time_step: dm_env.TimeStep) -> int:
        if time_step.first():
            self.reset()
        obs = time_step.observation
        house = self._house_for(obs)
        pose = np.asarray(obs["privileged/pose"], dtype=np.float64)
        objs = np.asarray(obs["privileged/objects"], dtype=np.float64)
        if self._escape:  # turning to open space and stepping into it after repeated blocks
            return self._escape.pop(0)
        kind, index, target = self._choose(pose, objs)
        if (kind, index) != self._target:
            self._target = (kind, index)
            self._follower.set_path(None)
        if math.hypot(target[0] - pose[0], target[1] - pose[1]) <= self.approach:
            self._follower.set_path(None)
            return DROP if kind == "goal" else PICKUP
        pose_t = (float(pose[0]), float(pose[1]), float(pose[2]))
        if self._follower.needs_replan(pose_t):
            if self._follower.blocked:
                self._stuck += 1
                if self._stuck >= 3:
                    self._stuck = 0
                    self._escape = self._escape_moves(house, pose)
                    return self._escape.pop(0)
            path = next((p for pl in self._planners if (p := pl.plan(house.grid, pose[:2], target)) is not None), None)
            if path is None:  # e.g. the robot is wedged inside the inflated margin: wiggle and retry
                return int(self._rng.choice([TURN_LEFT, TURN_RIGHT, FORWARD]))
            self._follower.set_path(path)
        action = self._follower.next_action(pose_t)
        if action is None:  # at the end of the path but not yet within reach: step straight at it
            bearing = math.atan2(target[1] - pose[1], target[0] - pose[0]) - pose[2]
            bearing = (bearing + math.pi) % (2 * math.pi) - math.pi
            if abs(bearing) > math.radians(16):
                return TURN_LEFT if bearing > 0 else TURN_RIGHT
            return FORWARD
        return action
