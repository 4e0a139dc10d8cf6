"""`ReachTask`: what PointNav and ObjectNav share -- a `HouseTask` that ends when the robot reaches its goal.

Per step: the robot's discrete move (FORWARD / TURN_LEFT / TURN_RIGHT), the geodesic distance to the goal and
its decrease, a reward of ``progress`` x that decrease + ``slack`` + ``collision`` (a move that touched an
obstacle) + ``success`` (on the step that reaches the goal); termination on success (discount 0) or at
``max_steps`` (discount 1: a truncation); SPL = success x geodesic / max(path length, geodesic). The
episodes carry ``start``, ``geodesic_distance`` and ``episode_id``; the ``config`` carries ``max_steps``,
``privileged``, ``visuals`` and a ``reward`` with the four weights.

A subclass says what the goal is (`goal_xy`, `reached`), what its step info reports of the distance
(`_distance_info`), what else an episode's start puts in place (`_place_props`) and which metrics record
it returns (`episode_metrics`, from `_reach_metrics`).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
from dm_env import specs

from mjhot.house import House
from mjhot.robot import DiffDriveRobot, Move
from mjhot.tasks.base import HouseTask

NUM_ACTIONS = len(Move)  # the robot's moves: 0 FORWARD, 1 TURN_LEFT, 2 TURN_RIGHT


class ReachTask(HouseTask):
    def __init__(
        self,
        house: House,
        robot: DiffDriveRobot | None,
        episodes: Sequence[Any],
        config: Any,
        check_episode: Callable[[House, Any], None],
    ) -> None:
        self._require_episodes(episodes)
        self.config = config
        super().__init__(house, robot, episodes=episodes, check_episode=check_episode, visuals=config.visuals)

    # -- what a subclass says -----------------------------------------------------------------------
    @property
    def goal_xy(self) -> tuple[float, float]:
        """Where the episode's goal stands (x, y)."""
        raise NotImplementedError

    def reached(self, physics, xy: tuple[float, float]) -> bool:
        raise NotImplementedError

    def _distance_info(self, xy: tuple[float, float]) -> dict[str, float]:
        """What a step's info reports of the distance to the goal, the robot's base at ``xy``."""
        raise NotImplementedError

    def _place_props(self, physics, episode: Any) -> None:
        """Put what the episode shows besides the robot in place at its start (nothing by default)."""

    # -- structure ----------------------------------------------------------------------------------
    @property
    def max_steps(self) -> int:
        return self.config.max_steps

    @property
    def privileged(self) -> bool:
        return self.config.privileged

    def action_spec(self, physics):
        return specs.DiscreteArray(num_values=NUM_ACTIONS, name="move")

    def geodesic_to_goal(self, xy: tuple[float, float]) -> float:
        return self._geodesics.field(self.goal_xy).at_nearest(xy)

    # -- episodes -----------------------------------------------------------------------------------
    def _reset_episode_state(self, episode: Any) -> None:
        self._success = False
        self._collided = False
        self._distance = float(episode.geodesic_distance)
        self._delta = 0.0
        self.last_info: dict = {}

    def initialize_episode(self, physics, random_state: np.random.RandomState) -> None:
        episode = self._choose_episode(random_state)
        self._reset_episode_state(episode)
        self._start_episode(physics, random_state, episode.start)
        self._place_props(physics, episode)
        self._distance = self.geodesic_to_goal(self._last_xy)

    # -- stepping -----------------------------------------------------------------------------------
    def before_substep(self, physics, action, random_state) -> None:
        self._collided = bool(self._robot.execute(physics, action).collided)

    def after_step(self, physics, random_state) -> None:
        """The bookkeeping, the distance and its decrease, success, and the step's info."""
        xy = self._record_step(physics, self._collided)
        d = self.geodesic_to_goal(xy)
        self._delta = self._distance - d if math.isfinite(d) and math.isfinite(self._distance) else 0.0
        self._distance = d
        self._success = self.reached(physics, xy)
        move = self._robot.last_move
        self.last_info = {
            "step": self._steps,
            **self._distance_info(xy),
            "success": self._success,
            "collided": self._collided,
            "blocked": bool(move is not None and move.blocked),
            "reward_terms": self.reward_terms(),
        }

    def reward_terms(self) -> dict[str, float]:
        """The last step's reward, term by term."""
        w = self.config.reward
        terms = {"progress": w.progress * self._delta, "slack": w.slack}
        if self._collided and w.collision:
            terms["collision"] = w.collision
        if self._success:
            terms["success"] = w.success
        return terms

    def get_reward(self, physics) -> float:
        return 0.0 if self._steps == 0 else float(sum(self.reward_terms().values()))

    def should_terminate_episode(self, physics) -> bool:
        return self._success or self._steps >= self.config.max_steps

    def get_discount(self, physics) -> float:
        return 0.0 if self._success else 1.0

    @property
    def success(self) -> bool:
        return self._success

    # -- results ------------------------------------------------------------------------------------
    def _reach_metrics(self) -> dict[str, Any]:
        """The metrics every reach task reports, by field name: the episode id, success, SPL, steps,
        collisions, path length, the geodesic start-goal distance and the geodesic distance left."""
        g = float(self._episode.geodesic_distance)
        return {
            "episode_id": self._episode.episode_id,
            "success": self._success,
            "spl": float(self._success) * (g / max(self._path_length, g) if g > 0 else 1.0),
            "steps": self._steps,
            "collisions": self._collisions,
            "path_length": self._path_length,
            "geodesic_distance": g,
            "final_distance": self._distance,
        }
