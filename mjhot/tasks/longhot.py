"""`LongHOT`: the long-horizon object transport task as a dm_control composer Task over one house.

Actions 0 FORWARD, 1 TURN_LEFT, 2 TURN_RIGHT, 3 PICKUP, 4 DROP. The rules live in `mjhot.tasks.rules`;
this class binds them to the robot, the props and the observations, and computes the reward of appendix
eq. (1). A task holds the episodes of one house; `mjhot.env.make_longhot_env` switches houses.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
from dm_control.composer.observation import observable
from dm_env import specs

from mjhot.episodes.episode import Episode, check_scene
from mjhot.episodes.levels import get_level
from mjhot.grid import OCCUPIED
from mjhot.house import House
from mjhot.house.appearance import DEFAULT_VISUALS, check_visuals
from mjhot.metrics import EpisodeMetrics, episode_metrics
from mjhot.robot import DiffDriveRobot, Move
from mjhot.tasks.base import HouseTask
from mjhot.tasks.rules import (
    CAPACITY,
    LINE_OF_SIGHT,
    PICK_RADIUS,
    Outcome,
    TransportState,
    Where,
    check_reach_rule,
)
from mjhot.tasks.scene import PropScene, object_shape, sees_object

# The robot's moves (0 FORWARD, 1 TURN_LEFT, 2 TURN_RIGHT), then the task's own two actions.
PICKUP, DROP = len(Move), len(Move) + 1
ACTION_NAMES = (*(m.name for m in Move), "PICKUP", "DROP")
NUM_ACTIONS = len(ACTION_NAMES)


@dataclass(frozen=True)
class RewardWeights:
    """Appendix eq. (1). The paper gives no values; these follow MultiON's scale (slack -0.01, +3 a goal)."""

    success: float = 10.0  # all K delivered
    pick: float = 1.0  # a target object picked for the first time
    goal: float = 3.0  # per object delivered
    d2o: float = 1.0  # x decrease of geodesic distance to the closest object on the floor
    d2g: float = 1.0  # x max decrease of an object's geodesic distance to the goal
    collision: float = -0.05
    slack: float = -0.01  # every step


@dataclass(frozen=True)
class LongHOTConfig:
    max_steps: int = 2500  # T
    pick_radius: float = PICK_RADIUS  # R
    capacity: int = CAPACITY
    reach: str = LINE_OF_SIGHT  # "line_of_sight": within R and in sight; "distance": the paper's rule
    visuals: str = DEFAULT_VISUALS  # the house's look: "flat" or "realistic" (mjhot.house.appearance)
    distractors: bool = True  # place each episode's distractors (False: the same episodes without them)
    wrong_pickup_terminates: bool = False  # appendix A.2
    reward: RewardWeights = field(default_factory=RewardWeights)
    reward_shaping: bool = True  # the geodesic terms (d2o, d2g); evaluation can switch them off
    privileged: bool = False  # oracle observations: true pose, objects, house id, ground-truth maps
    oracle_map_size_m: float = 10.0
    oracle_map_cells: int = 64

    def __post_init__(self) -> None:
        if not (isinstance(self.max_steps, int) and self.max_steps > 0):
            raise ValueError(f"max_steps must be a positive integer, got {self.max_steps!r}")
        if not self.pick_radius > 0:
            raise ValueError(f"pick_radius must be > 0 m, got {self.pick_radius!r}")
        if not (isinstance(self.capacity, int) and self.capacity >= 1):
            raise ValueError(f"capacity must be a positive integer, got {self.capacity!r}")
        check_reach_rule(self.reach)
        check_visuals(self.visuals)
        if not (isinstance(self.oracle_map_cells, int) and 8 <= self.oracle_map_cells <= 256):
            raise ValueError(f"oracle_map_cells must be an integer in 8..256, got {self.oracle_map_cells!r}")


def _where_code(w: Where) -> float:
    return {Where.FLOOR: 0.0, Where.HELD: 1.0, Where.DELIVERED: 2.0}[w]


class LongHOT(HouseTask):
    """Find K objects in an unknown house, carry at most two (any number in the container), drop at the goal."""

    def __init__(
        self,
        house: House,
        episodes: Sequence[Episode],
        robot: DiffDriveRobot | None = None,
        config: LongHOTConfig | None = None,
    ) -> None:
        self._k = self._common_k(episodes)
        self.config = config or LongHOTConfig()
        super().__init__(house, robot, episodes=episodes, check_episode=self._fits, visuals=self.config.visuals)
        self._scene = PropScene(self._arena, self._k, self._episodes, distractors=self.config.distractors)
        self._make_observables()
        self._reset_episode_state(self._episodes[0])

    def _fits(self, house: House, episode: Episode) -> None:
        check_scene(house, episode)
        if episode.k != self._k:
            raise ValueError(f"episode {episode.episode_id} has K={episode.k}, this task was built for K={self._k}")

    # -- structure ----------------------------------------------------------------------------------
    @property
    def k(self) -> int:
        return self._k

    @property
    def state(self) -> TransportState:
        return self._state

    @property
    def max_steps(self) -> int:
        return self.config.max_steps

    @property
    def action_names(self) -> tuple[str, ...]:
        return ACTION_NAMES

    @property
    def privileged(self) -> bool:
        return self.config.privileged

    @property
    def scene(self) -> PropScene:
        """The props (`mjhot.tasks.scene`): targets, container, goal marker, distractor slots."""
        return self._scene

    def prop_geom_ids(self, physics) -> np.ndarray:
        """(K + 2,) geom ids of the targets, the container and the goal in ``physics`` (a segmentation
        render's ids map to object indices through this)."""
        return self._scene.geom_ids(physics)

    def prop_positions(self, physics) -> np.ndarray:
        """(K + 2, 3) where the targets, the container and the goal are drawn now (a held prop waits below
        the floor, delivered ones stand in a ring around the goal)."""
        return self._scene.positions(physics)

    def rules(self) -> dict:
        return {
            "pick_radius": self.config.pick_radius,
            "capacity": self.config.capacity,
            "reach": self.config.reach,
            "goal_range": self._goal_range(),
        }

    def _goal_range(self) -> tuple[float, float] | None:
        """The goal range of the next episode's level (the one set, else the level all episodes share)."""
        levels = {self._next_episode.level} if self._next_episode is not None else {e.level for e in self._episodes}
        return get_level(levels.pop()).goal_range if len(levels) == 1 else None

    def _make_observables(self) -> None:
        plain = {
            "hand_state": observable.Generic(lambda physics: self._state.hand_state()),
            "goal_state": observable.Generic(lambda physics: self._state.goal_state()),
            "prev_action": observable.Generic(lambda physics: np.array(self._prev_action, dtype=np.int32)),
        }
        privileged = {
            "privileged/objects": observable.Generic(self._objects_observation),
            "privileged/occupancy_map": observable.Generic(lambda physics: self._oracle_maps(physics)[0]),
            "privileged/object_map": observable.Generic(lambda physics: self._oracle_maps(physics)[1]),
        }
        self._set_observables(plain, privileged)

    def action_spec(self, physics):
        return specs.DiscreteArray(num_values=NUM_ACTIONS, name="action")

    # -- episodes -----------------------------------------------------------------------------------
    def _reset_episode_state(self, episode: Episode) -> None:
        sees = self._sees if self.config.reach == LINE_OF_SIGHT else None
        self._state = TransportState.new(
            episode.objects, episode.container, episode.goal, self.config.pick_radius, self.config.capacity, sees
        )
        self._prev_action = -1
        self._terminate = False
        self._reward = 0.0
        self._floor_distance: float | None = None
        self._floor_set: tuple[int, ...] = ()
        self._goal_distances: np.ndarray | None = None
        self._outcome: Outcome | None = None
        self._move = None
        self._physics = None
        self.last_info: dict = {}

    def initialize_episode(self, physics, random_state: np.random.RandomState) -> None:
        episode = self._choose_episode(random_state)
        self._reset_episode_state(episode)
        self._start_episode(physics, random_state, episode.start)
        self._sync_props(physics)
        self._scene.goal.move_to(physics, *episode.goal)
        self._scene.goal.set_light(physics, self.light_at(*episode.goal))
        self._scene.place_distractors(physics, episode, self.light_at)

    # -- props ----------------------------------------------------------------------------------------
    def _sync_props(self, physics) -> None:
        props = [*self._scene.targets, self._scene.container]
        gx, gy = self._state.goal
        delivered = 0
        for it, prop in zip(self._state.items, props, strict=True):
            if it.where is Where.HELD:
                prop.hide(physics)
            elif it.where is Where.DELIVERED:
                # Delivered objects stand in a ring around the goal marker.
                angle = 2 * math.pi * delivered / max(self._k, 1)
                prop.move_to(physics, gx + 0.35 * math.cos(angle), gy + 0.35 * math.sin(angle))
                prop.set_light(physics, self.light_at(gx, gy))
                delivered += 1
            else:
                prop.move_to(physics, *it.xy)
                prop.set_light(physics, self.light_at(*it.xy))

    def _free_spots(self, n: int) -> list[tuple[float, float]]:
        """``n`` reachable floor points around the robot, 0.45-1.0 m away and 0.3 m apart."""
        x, y = self._last_xy
        taken = [it.xy for it in self._state.items if it.where is Where.FLOOR]
        spots: list[tuple[float, float]] = []
        for radius in (0.45, 0.6, 0.8, 1.0):
            for k in range(16):
                a = 2 * math.pi * k / 16
                p = (x + radius * math.cos(a), y + radius * math.sin(a))
                if not bool(self._house.is_reachable(np.asarray(p))):
                    continue
                if any(math.hypot(p[0] - q[0], p[1] - q[1]) < 0.3 for q in [*taken, *spots]):
                    continue
                spots.append(p)
                if len(spots) == n:
                    return spots
        while len(spots) < n:  # nowhere free nearby (a dead end): put them where the robot stands
            spots.append((x, y))
        return spots

    def _sees(self, robot_xy: tuple[float, float], xy: tuple[float, float], index: int | None) -> bool:
        """The line-of-sight test of the reach rule (`mjhot.tasks.sight`), for item ``index`` (None: the goal)
        of this episode, from the robot's camera height."""
        assert self._physics is not None, "a sight test runs only inside a step"
        if index is None:
            shape = object_shape(self._k + 1, self._k)
        else:
            shape = object_shape(self._k if self._state.items[index].is_container else 0, self._k)
        return sees_object(self._physics, self._robot.camera_config.mount_height, robot_xy, xy, shape)

    # -- stepping -----------------------------------------------------------------------------------
    def before_substep(self, physics, action, random_state) -> None:
        try:
            a = int(action)
        except (TypeError, ValueError):
            raise ValueError(f"action must be an integer 0..4 ({', '.join(ACTION_NAMES)}), got {action!r}") from None
        if not 0 <= a < NUM_ACTIONS:
            raise ValueError(f"action must be an integer 0..4 ({', '.join(ACTION_NAMES)}), got {a}")
        self._outcome: Outcome | None = None
        self._move = None
        if a < PICKUP:
            self._move = self._robot.execute(physics, Move(a))
        else:
            x, y, _ = self._robot.true_pose(physics)
            self._last_xy = (x, y)
            self._physics = physics
            try:
                if a == PICKUP:
                    self._outcome = self._state.pickup((x, y))
                else:
                    self._outcome = self._state.drop((x, y), self._free_spots)
            finally:
                self._physics = None
            self._sync_props(physics)
        self._prev_action = a

    def after_step(self, physics, random_state) -> None:
        collided = bool(self._move is not None and self._move.collided)
        x, y = self._record_step(physics, collided)
        outcome = self._outcome
        w = self.config.reward
        terms = {"slack": w.slack, "collision": w.collision if collided else 0.0}
        if outcome is not None and outcome.ok and outcome.first_pick:
            terms["pick"] = w.pick
        if outcome is not None and outcome.delivered:
            terms["goal"] = w.goal * len(outcome.delivered)
        success = self._state.success()
        if success:
            terms["success"] = w.success
        if self.config.reward_shaping:
            terms.update(self._shaping_terms((x, y)))
        self._reward = float(sum(terms.values()))
        wrong = bool(outcome is not None and outcome.wrong_pickup)
        self._terminate = (
            success or self._steps >= self.config.max_steps or (wrong and self.config.wrong_pickup_terminates)
        )
        self.last_info = {
            "step": self._steps,
            "action": ACTION_NAMES[self._prev_action],
            "collided": collided,
            "blocked": bool(self._move is not None and self._move.blocked),
            "substeps": self._move.substeps if self._move is not None else 0,
            "outcome": outcome.message if outcome is not None else "",
            "picked": outcome.picked if outcome is not None and outcome.ok else None,
            "delivered": list(outcome.delivered) if outcome is not None else [],
            "wrong_pickup": wrong,
            "out_of_sight": list(outcome.unseen) if outcome is not None else [],
            "reward_terms": terms,
            "distance_to_closest_object": self._floor_distance,
            "success": success,
        }

    def _shaping_terms(self, xy: tuple[float, float]) -> dict[str, float]:
        """d2o: decrease of the geodesic distance to the closest object on the floor (only while the set of
        floor objects is unchanged, so a pickup is no jump); d2g: the largest decrease of any object's
        geodesic distance to the goal (held objects travel with the robot; delivered ones are at 0)."""
        w = self.config.reward
        items = self._state.targets
        floor = tuple(it.index for it in items if it.where is Where.FLOOR)
        d_floor = min((self._geodesics.field(items[i].xy).at_nearest(xy) for i in floor), default=None)
        goal_field = self._geodesics.field(self._state.goal)
        d_goal = np.array(
            [
                0.0 if it.where is Where.DELIVERED else goal_field.at_nearest(xy if it.where is Where.HELD else it.xy)
                for it in items
            ]
        )
        terms = {}
        if self._floor_distance is not None and d_floor is not None and floor == self._floor_set:
            terms["d2o"] = w.d2o * (self._floor_distance - d_floor)
        if self._goal_distances is not None:
            terms["d2g"] = w.d2g * float(np.max(self._goal_distances - d_goal))
        self._floor_distance, self._floor_set, self._goal_distances = d_floor, floor, d_goal
        return terms

    def get_reward(self, physics) -> float:
        return self._reward

    def get_discount(self, physics) -> float:
        """0 when the episode really ends (success, or a wrong pickup under appendix A.2); 1 at the time limit,
        which truncates rather than terminates."""
        return 0.0 if self._terminate and self._steps < self.config.max_steps else 1.0

    def should_terminate_episode(self, physics) -> bool:
        return self._terminate

    # -- privileged observations --------------------------------------------------------------------
    def _objects_observation(self, physics) -> np.ndarray:
        """(K+2, 3): targets, container, goal as (x, y, where) with where 0 floor, 1 held, 2 delivered."""
        robot_xy = self._robot.true_pose(physics)[:2]
        rows = [
            (*pos, _where_code(it.where))
            for it, pos in zip(self._state.items, self._state.positions(robot_xy), strict=True)
        ]
        rows.append((*self._state.goal, 0.0))
        return np.array(rows, dtype=np.float64)

    def _oracle_maps(self, physics) -> tuple[np.ndarray, np.ndarray]:
        """Egocentric 10 m x 10 m ground truth, heading up: occupancy (1 = obstacle), and object ids
        (0 none, 1..K targets on the floor, K+1 container, K+2 goal), as in the paper's OracleMap baselines."""
        pose = self._robot.true_pose(physics)
        size, cells = self.config.oracle_map_size_m, self.config.oracle_map_cells
        occ = (self._house.grid.crop_egocentric(pose, size, cells, outside=OCCUPIED) == OCCUPIED).astype(np.uint8)
        objs = np.zeros((cells, cells), dtype=np.uint8)
        step = size / cells
        c, s = math.cos(pose[2]), math.sin(pose[2])
        marks = [(it.xy, it.index + 1) for it in self._state.items if it.where is Where.FLOOR]
        marks.append((self._state.goal, self._k + 2))
        for (ox, oy), label in marks:
            dx, dy = ox - pose[0], oy - pose[1]
            ahead, left = c * dx + s * dy, -s * dx + c * dy
            row = int(round((cells - 1) / 2 - ahead / step))
            col = int(round((cells - 1) / 2 - left / step))
            if 0 <= row < cells and 0 <= col < cells:
                objs[max(row - 1, 0) : row + 2, max(col - 1, 0) : col + 2] = label
        return occ, objs

    # -- results --------------------------------------------------------------------------------------
    def episode_metrics(self) -> EpisodeMetrics:
        """The episode's metrics so far (final once it has terminated)."""
        goal_field = self._geodesics.field(self._state.goal)
        ends = [
            0.0
            if it.where is Where.DELIVERED
            else goal_field.at_nearest(self._last_xy if it.where is Where.HELD else it.xy)
            for it in self._state.targets
        ]
        return episode_metrics(
            episode_id=self._episode.episode_id,
            delivered=[it.where is Where.DELIVERED for it in self._state.targets],
            picked=[it.ever_picked for it in self._state.targets],
            path_length=self._path_length,
            reference_path_length=self._episode.reference_path_length,
            start_distances=list(self._episode.object_goal_distances),
            end_distances=ends,
            steps=self._steps,
            collisions=self._collisions,
        )
