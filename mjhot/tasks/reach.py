"""`ReachTask`: what PointNav and ObjectNav share -- a `HouseTask` that ends when the robot reaches its goal.

Per step: the robot's discrete move (FORWARD / TURN_LEFT / TURN_RIGHT), the geodesic distance to the goal and
its decrease, a reward of ``progress`` x that decrease + ``slack`` + ``collision`` (a move that touched an
obstacle) + ``success`` (on the step that reaches the goal); termination on success (discount 0) or at
``max_steps`` (discount 1: a truncation); SPL = success x geodesic / max(path length, geodesic). A subclass
says what the goal is: `geodesic_to_goal` and `reached`; its ``config`` carries ``max_steps`` and a
``reward`` with the four weights.
"""

from __future__ import annotations

import math

from mjhot.tasks.base import HouseTask


class ReachTask(HouseTask):
    def geodesic_to_goal(self, xy: tuple[float, float]) -> float:
        raise NotImplementedError

    def reached(self, physics, xy: tuple[float, float]) -> bool:
        raise NotImplementedError

    def _reset_reach(self, geodesic_distance: float) -> None:
        self._success = False
        self._collided = False
        self._distance = float(geodesic_distance)
        self._delta = 0.0

    def before_substep(self, physics, action, random_state) -> None:
        self._collided = bool(self._robot.execute(physics, action).collided)

    def _advance(self, physics) -> tuple[float, float]:
        """After a move: the bookkeeping, the distance and its decrease, success. Returns the base's (x, y)."""
        xy = self._record_step(physics, self._collided)
        d = self.geodesic_to_goal(xy)
        self._delta = self._distance - d if math.isfinite(d) and math.isfinite(self._distance) else 0.0
        self._distance = d
        self._success = self.reached(physics, xy)
        return xy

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

    def _spl(self, geodesic_distance: float) -> float:
        g = float(geodesic_distance)
        return float(self._success) * (g / max(self._path_length, g) if g > 0 else 1.0)
