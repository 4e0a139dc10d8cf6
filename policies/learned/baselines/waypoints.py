"""OracleMap-Waypoints (paper appendix B.2): a recurrent policy over the OracleMap (Occ+Obj) maps, the hand
state and the goal state that picks a waypoint and a high-level action; a planner drives there.

An action is one of M = 100 waypoint bins (a 10 x 10 grid of 0.5 m cells over the 5 m x 5 m square
centred on the robot, heading up, in the frame of the egocentric maps) times {PICKUP, DROP}: action
``high * M + bin``, bin ``row * 10 + col`` (row 0 farthest ahead, col 0 farthest left). `WaypointDriver`
drives to the bin's centre with `planners.Navigator` on the ground-truth grid (grid A*; the house comes
from the privileged `EnvInfo`, as the oracle's does) and fires the high-level action on arrival. The
waypoint is re-chosen every ``t_k`` environment steps, arrived or not. B.2 asks for a prediction range
beyond what the robot can travel in ``t_k`` steps, so that far bins mean "go there" without a PICKUP or
DROP inside the window: with the 0.25 m FORWARD, ``t_k = 8`` covers at most 2 m, less than the 2.5 m
half-width of the square (`check_t_k`).

`WaypointEnv` is Long-HOT as this policy sees it, one Gymnasium step per waypoint (the task's rewards summed
over the steps it drove; the episode's own step limit counts environment steps), for sb3-contrib's
`RecurrentPPO` (`mjhot train oraclemap-waypoints`). `OracleMapWaypointsAgent` runs a trained policy in the
benchmark through the same driver.
"""

from __future__ import annotations

import math
from typing import Any, ClassVar

import dm_env
import gymnasium as gym
import numpy as np

from mjhot.agents import EnvInfo, env_info
from mjhot.env import make_longhot_env
from mjhot.gym import _camera, _longhot_info
from mjhot.tasks.longhot import LongHOTConfig
from planners.navigation import BumpSensor, FixedMap, Navigator, NavigatorConfig
from policies.learned.baselines.flat import FlatAgent, policy_observation
from policies.learned.baselines.specs import baseline, observation_space
from policies.privileged import GroundTruthHouse

NAME = "oraclemap-waypoints"
SIDE = 10  # bins per side of the square: M = SIDE ** 2 = 100
RANGE_M = 5.0  # the square's side (m)
BINS = SIDE * SIDE
HIGH_LEVEL = ("PICKUP", "DROP")
T_K = 8  # environment steps per waypoint (see the module docstring)
# Within this of the waypoint's centre the high-level action fires: a bin's half-diagonal (0.354 m) and a
# little more, so the four bins around the robot act where it stands, and a 0.25 m FORWARD cannot step over
# the circle it must enter.
ARRIVED_M = 0.36


def check_t_k(t_k: int, forward_m: float) -> None:
    """B.2's rule: the prediction range (the square's half-width) exceeds what ``t_k`` steps can travel."""
    if not (isinstance(t_k, int) and t_k >= 1):
        raise ValueError(f"t_k must be a positive number of environment steps, got {t_k!r}")
    if t_k * forward_m >= RANGE_M / 2:
        raise ValueError(
            f"t_k = {t_k} steps of {forward_m} m reach {t_k * forward_m:.2f} m, not less than the waypoint range's "
            f"half-width {RANGE_M / 2} m (appendix B.2): choose t_k below {RANGE_M / 2 / forward_m:.0f}"
        )


def decode(action: int) -> tuple[int, int, int]:
    """(row, col, high-level index) of a waypoint action."""
    action = int(action)
    if not 0 <= action < BINS * len(HIGH_LEVEL):
        raise ValueError(f"waypoint action {action} outside 0..{BINS * len(HIGH_LEVEL) - 1}")
    high, b = divmod(action, BINS)
    row, col = divmod(b, SIDE)
    return row, col, high


def waypoint_xy(pose: np.ndarray, action: int) -> np.ndarray:
    """The world (x, y) of the bin centre of ``action`` seen from ``pose`` (x, y, yaw)."""
    row, col, _ = decode(action)
    cell = RANGE_M / SIDE
    ahead, left = ((SIDE - 1) / 2 - row) * cell, ((SIDE - 1) / 2 - col) * cell
    c, s = math.cos(pose[2]), math.sin(pose[2])
    return np.array([pose[0] + c * ahead - s * left, pose[1] + s * ahead + c * left])


class WaypointDriver:
    """Drives one waypoint action at a time: the navigation loop toward the bin's centre on the ground-truth
    grid, the high-level action on arrival, at most ``t_k`` environment steps (see the module docstring)."""

    def __init__(self, t_k: int = T_K, seed: int = 0) -> None:
        self.t_k = int(t_k)
        # A waypoint may fall inside furniture or a wall: the loop pulls such goals back toward the robot.
        base = {"unknown_is_free": False, "replan_every": 0}
        self._nav = Navigator(NavigatorConfig.of("WaypointDriver", base, {}), seed)
        self._bumps = BumpSensor()
        self._house = GroundTruthHouse("OracleMap-Waypoints", "LongHOTConfig(privileged=True)")
        self.info: EnvInfo | None = None
        self.reset()

    def seed(self, seed: int) -> None:
        self._nav.seed(seed)

    def configure(self, info: EnvInfo) -> None:
        if info.capacity is None:
            raise ValueError("OracleMap-Waypoints plays Long-HOT: this environment has no PICKUP / DROP")
        check_t_k(self.t_k, info.forward_m)
        self.info = info
        self._nav.set_moves(info.forward_m, info.turn_deg)
        self._high = tuple(info.action(name) for name in HIGH_LEVEL)

    def reset(self) -> None:
        self._nav.reset()
        self._bumps.reset()
        self._t = 0
        self._left = 0
        self._target: np.ndarray | None = None
        self._action = -1

    @property
    def active(self) -> bool:
        """Whether the current waypoint has steps left (False: choose the next one)."""
        return self._left > 0

    def begin(self, action: int, time_step: dm_env.TimeStep) -> None:
        """Start waypoint ``action`` from the robot's pose in ``time_step``."""
        pose = np.asarray(time_step.observation["privileged/pose"], dtype=np.float64)
        self._target, self._action, self._left = waypoint_xy(pose, action), int(action), self.t_k

    def next(self, time_step: dm_env.TimeStep) -> int | None:
        """The environment action for this step, or None when the waypoint is done (choose another)."""
        if not self.active:
            return None
        if self.info is None:
            raise RuntimeError("WaypointDriver.configure(env_info) must come before driving")
        obs = time_step.observation
        house = self._house(self.info, obs)
        pose = np.asarray(obs["privileged/pose"], dtype=np.float64)
        bumped = self._bumps.check(pose)
        action = self._nav.act(FixedMap(house.grid), pose, self._target, self._t, bumped, tolerance=ARRIVED_M)
        self._left -= 1
        if action is None:  # arrived: the high-level action, and this waypoint is done
            action, self._left = self._high[decode(self._action)[2]], 0
        self._bumps.record(action, pose)
        self._t += 1
        return int(action)


class WaypointEnv(gym.Env):
    """Long-HOT over a dataset with one step per waypoint (module docstring). ``config``: `LongHOTConfig`
    fields (``privileged`` is forced on); ``camera``: the robot's camera (the policy reads no images: a small
    one keeps rendering cheap)."""

    metadata: ClassVar[dict] = {"render_modes": []}

    def __init__(
        self,
        dataset: Any = "train_mini",
        seed: int = 0,
        order: str = "random",
        t_k: int = T_K,
        camera: dict | None = None,
        **config: Any,
    ) -> None:
        self.spec = baseline(NAME)
        cfg = LongHOTConfig(**{**config, "privileged": True})
        cam = _camera(camera or {"width": 16, "height": 16})
        self._env = make_longhot_env(dataset, config=cfg, camera=cam, seed=seed, order=order)
        spec = self._env.observation_spec()
        k = int(spec["goal_state"].shape[0])
        self.observation_space = observation_space(k, 0, self.spec.maps, cfg.oracle_map_cells, images=False)
        self.action_space = gym.spaces.Discrete(self.spec.actions)
        self.driver = WaypointDriver(t_k, seed)
        self._last: dm_env.TimeStep | None = None

    @property
    def dm_env(self) -> dm_env.Environment:
        return self._env

    def _obs(self) -> dict[str, np.ndarray]:
        assert self._last is not None
        return policy_observation(self.spec, self._last.observation, self.observation_space)

    def _info(self) -> dict:
        return _longhot_info(self._env)

    def reset(self, *, seed: int | None = None, options: dict | None = None) -> tuple[dict, dict]:
        super().reset(seed=seed)
        self._last = self._env.reset()
        self.driver.configure(env_info(self._env))
        self.driver.reset()
        return self._obs(), self._info()

    def step(self, action: Any) -> tuple[dict, float, bool, bool, dict]:
        if self._last is None or self._last.last():
            raise RuntimeError("WaypointEnv.step after the episode ended: call reset()")
        self.driver.begin(int(np.asarray(action).reshape(())), self._last)
        reward, steps = 0.0, 0
        while not self._last.last():
            a = self.driver.next(self._last)
            if a is None:
                break
            self._last = self._env.step(a)
            reward += float(self._last.reward or 0.0)
            steps += 1
        terminated = self._last.last() and self._last.discount == 0.0
        truncated = self._last.last() and not terminated
        return self._obs(), reward, bool(terminated), bool(truncated), {**self._info(), "env_steps": steps}

    def close(self) -> None:
        self._env.close()


class OracleMapWaypointsAgent(FlatAgent):
    """A trained OracleMap-Waypoints policy in the benchmark: a new waypoint whenever the last one is done
    (``t_k`` from the policy's training settings), the LSTM state carried from waypoint to waypoint."""

    BASELINE = NAME

    def __init__(self, checkpoint: str | None = None, deterministic: bool = False, seed: int = 0) -> None:
        super().__init__(checkpoint, deterministic, seed)
        self.driver = WaypointDriver(int(self.card.get("settings", {}).get("t_k", T_K)), seed)

    def seed(self, seed: int) -> None:
        super().seed(seed)
        self.driver.seed(seed)

    def configure(self, info: EnvInfo) -> None:
        super().configure(info)
        self.driver.configure(info)

    def reset(self) -> None:
        super().reset()
        if hasattr(self, "driver"):  # FlatAgent.__init__ resets before the driver (its t_k is on the card) exists
            self.driver.reset()

    def __call__(self, time_step: dm_env.TimeStep) -> int:
        action = self.driver.next(time_step)
        if action is None:
            waypoint = super().__call__(time_step)
            self.driver.begin(waypoint, time_step)
            action = self.driver.next(time_step)
        assert action is not None  # a fresh waypoint always has a step
        return action
