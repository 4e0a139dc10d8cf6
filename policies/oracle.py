"""`OracleAgent`: the reference trajectory on the ground-truth map, through the discrete actions.

It picks the container first, then the closest remaining object (geodesic, from where it is), then drops
everything at the goal -- the order of G_ref (appendix B.4) -- and drives there with `planners.Navigator`
on the ground-truth grid (grid A*). It reads only observations, the privileged ones included (true pose,
object states), and the house's `HouseSpec` the privileged environment hands over in its `EnvInfo`, from
which it regenerates the ground-truth grid: the upper bound, and a check that every episode can be solved
in the simulated world.

Under the line-of-sight reach rule it acts only where the ground-truth grid shows a clear line to the
target, and an action the rules refused (the target still where it was) sends it closer: within 0.4 m, then
0.2 m, of that target.
"""

from __future__ import annotations

from typing import Any

import dm_env
import numpy as np

from mjhot.agents import AgentBase, EnvInfo
from mjhot.geodesic import GeodesicCache
from mjhot.house import House
from mjhot.tasks.rules import LINE_OF_SIGHT
from planners.navigation import BumpSensor, FixedMap, Navigator, NavigatorConfig
from policies.privileged import GroundTruthHouse

FLOOR, HELD, DELIVERED = 0.0, 1.0, 2.0
CLOSER = (0.4, 0.2)  # metres: the approach after the first and second refused PICKUP or DROP at a target


class OracleAgent(AgentBase):
    requires_privileged = True

    def __init__(self, approach: float = 0.9, seed: int = 0, **navigator: Any) -> None:
        self.approach = float(approach)  # act within this of the target (less than the rules' R)
        # The ground-truth grid never changes: no periodic replans, endpoints snap by the body radius, no
        # pulled-back goals (every episode point is reachable). ``navigator``: other `NavigatorConfig` options.
        base = {"unknown_is_free": False, "snap_radius": None, "pullback": (), "replan_every": 0}
        self._nav = Navigator(NavigatorConfig.of("OracleAgent", base, navigator), seed)
        self._bumps = BumpSensor()
        self._ground_truth = GroundTruthHouse("OracleAgent", "LongHOTConfig(privileged=True)")
        self._geodesics: GeodesicCache | None = None
        self.reset()

    def seed(self, seed: int) -> None:
        """Re-seed the wiggle used when no path comes back (evaluation seeds each episode)."""
        self._nav.seed(seed)

    def configure(self, info: EnvInfo) -> None:
        if info.capacity is None:
            raise ValueError(
                "OracleAgent plays Long-HOT: the environment's EnvInfo has no capacity (not a transport task)"
            )
        assert info.pick_radius is not None
        if self.approach >= info.pick_radius:
            raise ValueError(
                f"OracleAgent(approach={self.approach}) would act beyond this environment's pick radius "
                f"R = {info.pick_radius} m: pass an approach below it"
            )
        super().configure(info)
        self._nav.set_moves(info.forward_m, info.turn_deg)
        self._pickup, self._drop = info.action("PICKUP"), info.action("DROP")

    def reset(self) -> None:
        self._nav.reset()
        self._bumps.reset()
        self._t = 0
        self._refused: dict[int, int] = {}  # item index (K+1: the goal) -> refused actions there
        self._acted: tuple[int, np.ndarray] | None = None  # (index, every "where") at the last PICKUP/DROP

    def _house_for(self, info: EnvInfo, obs: dict) -> House:
        house = self._ground_truth(info, obs)
        if self._geodesics is None or self._geodesics.grid is not house.grid:
            self._geodesics = GeodesicCache(house.grid, house.reachable)
        return house

    def _choose(self, pose: np.ndarray, objs: np.ndarray, capacity: int) -> tuple[str, int, np.ndarray]:
        """What to go for next: ("container" | "object" | "goal", index, position)."""
        k = len(objs) - 2
        where = objs[:, 2]
        held = [i for i in range(k) if where[i] == HELD]
        floor = [i for i in range(k) if where[i] == FLOOR]
        container_held = where[k] == HELD
        if where[k] == FLOOR and not held and floor:
            return "container", k, objs[k, :2]
        if floor and (container_held or len(held) < capacity):
            assert self._geodesics is not None
            d = [self._geodesics.field(tuple(objs[i, :2])).at_nearest(tuple(pose[:2])) for i in floor]
            i = floor[int(np.argmin(d))]
            return "object", i, objs[i, :2]
        return "goal", k + 1, objs[k + 1, :2]

    def _note_refusal(self, objs: np.ndarray) -> None:
        """Count the last PICKUP or DROP as refused (out of sight, though within R) when it changed nothing:
        the next approach to that target comes closer, up to the last of `CLOSER`."""
        if self._acted is None:
            return
        index, before = self._acted
        self._acted = None
        k = len(objs) - 2
        if index == k + 1:  # a DROP at the goal delivers what was held, unless the rules refused it
            refused = not ((before[:k] == HELD) & (objs[:k, 2] == DELIVERED)).any()
        else:  # a PICKUP that changed nothing (taking another item in reach is no refusal)
            refused = bool(np.array_equal(objs[:, 2], before))
        if refused:
            self._refused[index] = min(self._refused.get(index, 0) + 1, len(CLOSER))

    def __call__(self, time_step: dm_env.TimeStep) -> int:
        if time_step.first():
            self.reset()
        info = self.require_info()
        assert info.capacity is not None
        obs = time_step.observation
        house = self._house_for(info, obs)
        pose = np.asarray(obs["privileged/pose"], dtype=np.float64)
        objs = np.asarray(obs["privileged/objects"], dtype=np.float64)
        self._note_refusal(objs)
        kind, index, target = self._choose(pose, objs, info.capacity)
        refused = self._refused.get(index, 0)
        tolerance = self.approach if refused == 0 else CLOSER[refused - 1]
        bumped = self._bumps.check(pose)
        grid = FixedMap(house.grid)
        action = self._nav.act(grid, pose, target, self._t, bumped, tolerance=tolerance)
        if action is None and info.reach == LINE_OF_SIGHT and not house.grid.clear_line(pose[:2], target):
            # Within R but a wall or furniture stands between: come closer before acting.
            self._refused[index] = max(refused, 1)
            action = self._nav.act(grid, pose, target, self._t, bumped, tolerance=CLOSER[0])
        if action is None:  # within reach
            action = self._drop if kind == "goal" else self._pickup
            self._acted = (index, objs[:, 2].copy())
        self._bumps.record(action, pose)
        self._t += 1
        return int(action)
