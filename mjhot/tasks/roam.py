"""`Roam`: the robot drives around a house. The world as a dm_env environment before any task rules."""

from __future__ import annotations

import math

import numpy as np
from dm_env import specs

from mjhot.house import House
from mjhot.house.appearance import DEFAULT_VISUALS
from mjhot.robot import DiffDriveRobot, Move
from mjhot.tasks.base import HouseTask

WHEEL_SPEED_LIMIT = 12.0  # rad/s, continuous mode
VELOCITY_CONTROL_SUBSTEPS = 10


class Roam(HouseTask):
    """Discrete moves (0 FORWARD, 1 TURN_LEFT, 2 TURN_RIGHT) or wheel velocities, from a random start.

    A discrete move is a closed-loop controller that runs until it settles, stalls or times out, so its
    length in physics substeps varies; composer sees one control step per move (control timestep = physics
    timestep, one substep, in whose ``before_substep`` the move runs).
    """

    def __init__(
        self,
        house: House,
        robot: DiffDriveRobot | None = None,
        *,
        action_mode: str = "discrete",
        max_steps: int = 500,
        start: tuple[float, float, float] | None = None,
        visuals: str = DEFAULT_VISUALS,
    ) -> None:
        if action_mode not in ("discrete", "wheel_velocity"):
            raise ValueError(f"action_mode must be 'discrete' or 'wheel_velocity', got {action_mode!r}")
        if not (isinstance(max_steps, int) and max_steps > 0):
            raise ValueError(f"max_steps must be a positive integer, got {max_steps!r}")
        substeps = 1 if action_mode == "discrete" else VELOCITY_CONTROL_SUBSTEPS
        super().__init__(house, robot, substeps, visuals=visuals)
        self._action_mode = action_mode
        self._max_steps = max_steps
        self._start = start
        if start is not None and not house.is_reachable(np.asarray(start[:2])):
            raise ValueError(f"start {start} is not in the reachable free space of the house")

    @property
    def max_steps(self) -> int:
        return self._max_steps

    @property
    def action_names(self) -> tuple[str, ...]:
        """The discrete moves, or the two wheel velocities (rad/s) of continuous control."""
        return super().action_names if self._action_mode == "discrete" else ("LEFT_WHEEL", "RIGHT_WHEEL")

    def action_spec(self, physics):
        if self._action_mode == "discrete":
            return specs.DiscreteArray(num_values=len(Move), name="move")
        return specs.BoundedArray((2,), np.float64, -WHEEL_SPEED_LIMIT, WHEEL_SPEED_LIMIT, name="wheel_velocity")

    def initialize_episode(self, physics, random_state: np.random.RandomState) -> None:
        rng = np.random.default_rng(random_state.randint(2**31))
        if self._start is not None:
            x, y, yaw = self._start
        else:
            (x, y), yaw = self._house.sample_reachable(rng)[0], float(rng.uniform(-math.pi, math.pi))
        self._start_episode(physics, random_state, (x, y, yaw))

    def before_step(self, physics, action, random_state) -> None:
        if self._action_mode == "wheel_velocity":
            action = np.asarray(action, dtype=np.float64)
            if action.shape != (2,):
                raise ValueError(f"wheel_velocity action must have shape (2,), got {action.shape}")
            left, right = np.clip(action, -WHEEL_SPEED_LIMIT, WHEEL_SPEED_LIMIT)
            self._robot.set_wheel_velocity(physics, left, right)

    def before_substep(self, physics, action, random_state) -> None:
        self._collided = False
        if self._action_mode == "discrete":
            self._collided = bool(self._robot.execute(physics, action).collided)

    def after_step(self, physics, random_state) -> None:
        self._record_step(physics, self._collided)

    def get_reward(self, physics) -> float:
        return 0.0

    def get_discount(self, physics) -> float:
        return 1.0

    def should_terminate_episode(self, physics) -> bool:
        return self._steps >= self._max_steps
