"""`PointNav`: drive to a goal coordinate (one of the sub-tasks HTP's modules are built on).

The robot starts at a pose and must bring its base centre within ``success_distance`` (0.5 m) of a goal
point; the episode ends there (no STOP action: reaching the goal is success) or after ``max_steps`` moves.
Actions are the robot's discrete moves: 0 FORWARD 0.25 m, 1 TURN_LEFT 30 deg, 2 TURN_RIGHT 30 deg.

Observations (besides the robot's ``robot/rgb``, ``robot/depth``, ``robot/pose``):

* ``pointgoal`` -- ``[distance, bearing]`` of the goal from the robot's *odometry* pose: metres, and
  radians in ``[-pi, pi)``, positive to the robot's left (counter-clockwise), 0 straight ahead. This is
  Habitat's PointGoal-with-GPS+compass sensor; with noisy odometry it drifts as the pose does.
* ``goal_xy`` -- the goal in world coordinates (the odometry frame starts at the true start pose, so
  ``goal_xy`` and ``robot/pose`` share a frame).
* privileged (``PointNavConfig(privileged=True)``, off by default), for oracle agents only:
  ``privileged/pose`` (true x, y, yaw) and ``privileged/house`` (the house's identity, `house_key`) like
  `LongHOT`'s; the house's full `HouseSpec`, from which an oracle agent regenerates the ground-truth house,
  reaches it through `EnvInfo` (`mjhot.agents`).

Reward (`PointNavReward`, per step): ``progress`` x (decrease of the geodesic distance to the goal, m)
+ ``slack`` (-0.01) + ``collision`` if the move touched an obstacle (0 by default) + ``success`` (+2.5,
Habitat's PointNav value) on the step that reaches the goal. Geodesic distances come from the house's
ground-truth grid (robot's reachable space); the goal's field is computed once per goal cell.

Discount is 0 on the terminal step of a success and 1 otherwise (running out of steps is a truncation).

Episodes are data (`PointNavEpisode`); `sample_pointnav_episodes(house, n, seed)` draws them
reproducibly: the goal uniformly among reachable cell centres, then the start uniformly among reachable
cell centres whose geodesic distance to the goal lies in ``[min_distance, max_distance]``, and a uniform
start yaw. Every episode point must lie in the house's reachable free space: the task rejects others with
an error naming the point.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
from dm_control import composer
from dm_control.composer.observation import observable

from mjhot.env import make_environment
from mjhot.geodesic import UnreachableError, distance_field
from mjhot.geometry import bearing
from mjhot.house import House
from mjhot.house.appearance import DEFAULT_VISUALS
from mjhot.house.spec import SIZE_CLASSES
from mjhot.robot import CameraConfig, DiffDriveRobot, SensorNoise
from mjhot.tasks.reach import ReachTask

SUCCESS_DISTANCE = 0.5
MAX_SAMPLING_TRIES = 200


@dataclass(frozen=True)
class PointNavEpisode:
    """One point-goal episode: the house, a start pose and a goal point, and the geodesic start-goal distance."""

    episode_id: str
    house_seed: int
    house_size: str
    start: tuple[float, float, float]  # x, y, yaw (m, m, rad)
    goal: tuple[float, float]  # x, y (m)
    geodesic_distance: float  # m, through the robot's reachable free space: SPL's shortest path length

    def to_json(self) -> dict:
        r = lambda v: round(float(v), 4)  # noqa: E731
        return {
            "episode_id": self.episode_id,
            "house": {"seed": self.house_seed, "size": self.house_size},
            "start": [r(v) for v in self.start],
            "goal": [r(v) for v in self.goal],
            "geodesic_distance": r(self.geodesic_distance),
        }

    @classmethod
    def from_json(cls, rec: dict) -> PointNavEpisode:
        try:
            start = tuple(float(v) for v in rec["start"])
            goal = tuple(float(v) for v in rec["goal"])
            if len(start) != 3 or len(goal) != 2:
                raise ValueError(f"start needs 3 values and goal 2, got {len(start)} and {len(goal)}")
            size = rec["house"]["size"]
            if size not in SIZE_CLASSES:
                raise ValueError(f"house size {size!r} is not one of {sorted(SIZE_CLASSES)}")
            return cls(
                str(rec["episode_id"]),
                int(rec["house"]["seed"]),
                size,
                start,  # type: ignore[arg-type]
                goal,  # type: ignore[arg-type]
                float(rec["geodesic_distance"]),
            )
        except (KeyError, TypeError) as e:
            raise ValueError(f"malformed PointNav episode record ({e!r}): {rec!r}") from None


@dataclass(frozen=True)
class PointNavReward:
    progress: float = 1.0  # x decrease of the geodesic distance to the goal (m)
    slack: float = -0.01  # every step
    success: float = 2.5  # on reaching the goal (Habitat PointNav's value)
    collision: float = 0.0  # a move that touched an obstacle


@dataclass(frozen=True)
class PointNavConfig:
    max_steps: int = 500
    success_distance: float = SUCCESS_DISTANCE  # m, base centre to goal (Euclidean)
    reward: PointNavReward = field(default_factory=PointNavReward)
    privileged: bool = False  # privileged/pose and privileged/house
    visuals: str = DEFAULT_VISUALS  # the house's look: "flat" or "realistic" (mjhot.house.appearance)

    def __post_init__(self) -> None:
        if not (isinstance(self.max_steps, int) and self.max_steps > 0):
            raise ValueError(f"max_steps must be a positive integer, got {self.max_steps!r}")
        if not (isinstance(self.success_distance, (int, float)) and self.success_distance > 0):
            raise ValueError(f"success_distance must be > 0 m, got {self.success_distance!r}")


@dataclass(frozen=True)
class PointNavMetrics:
    episode_id: str
    success: bool
    spl: float  # success x geodesic / max(path length, geodesic)
    steps: int
    collisions: int
    path_length: float  # m, sum of the base's true per-step displacements
    geodesic_distance: float  # m, start to goal
    final_distance: float  # m, geodesic from where the robot ended to the goal

    def to_json(self) -> dict:
        return {
            "episode_id": self.episode_id,
            "success": self.success,
            "spl": round(self.spl, 4),
            "steps": self.steps,
            "collisions": self.collisions,
            "path_length": round(self.path_length, 3),
            "geodesic_distance": round(self.geodesic_distance, 3),
            "final_distance": round(self.final_distance, 3),
        }


def check_episode(house: House, episode: PointNavEpisode) -> None:
    """Raise `ValueError` (an `UnreachableError` for points) unless ``episode`` fits ``house``."""
    if (episode.house_seed, episode.house_size) != (house.seed, house.size_class):
        raise ValueError(
            f"episode {episode.episode_id} is for house {episode.house_size}/{episode.house_seed}, not "
            f"{house.size_class}/{house.seed}"
        )
    for what, xy in (("start", episode.start[:2]), ("goal", episode.goal)):
        if not all(math.isfinite(v) for v in xy):
            raise ValueError(f"{what} {xy} of episode {episode.episode_id} is not a finite point")
        if not bool(house.is_reachable(np.asarray(xy, dtype=np.float64))):
            raise UnreachableError(
                f"{what} ({xy[0]:.3f}, {xy[1]:.3f}) of episode {episode.episode_id} is not in the robot's reachable "
                f"free space of house {house.size_class}/{house.seed} (inside or within {house.spec.robot_radius} m "
                "of an obstacle, off the map, or in a cut-off pocket); pick a point where house.is_reachable(point) "
                "holds"
            )


def sample_pointnav_episodes(
    house: House,
    n: int,
    seed: int = 0,
    min_distance: float = 2.0,
    max_distance: float = 20.0,
    prefix: str | None = None,
) -> list[PointNavEpisode]:
    """``n`` episodes in ``house``, a pure function of the arguments (see the module docstring).

    Episode ids read ``{prefix}-{i:03d}`` (default prefix ``pointnav-{size}-{house seed}-s{seed}``).
    """
    if not (isinstance(n, int) and n >= 0):
        raise ValueError(f"n must be a non-negative integer, got {n!r}")
    if not 0 <= min_distance < max_distance:
        raise ValueError(f"need 0 <= min_distance < max_distance, got {min_distance}, {max_distance}")
    rng = np.random.default_rng([int(seed), house.seed, sorted(SIZE_CLASSES).index(house.size_class)])
    cells = np.argwhere(house.reachable)
    points = house.grid.cell_to_world(cells)
    prefix = prefix or f"pointnav-{house.size_class}-{house.seed}-s{seed}"
    out: list[PointNavEpisode] = []
    tries = 0
    while len(out) < n:
        tries += 1
        if tries > MAX_SAMPLING_TRIES + n:
            raise RuntimeError(
                f"could not sample {n} PointNav episodes with geodesic distance in [{min_distance}, {max_distance}] m "
                f"in house {house.size_class}/{house.seed} ({len(out)} found)"
            )
        goal = points[rng.integers(len(points))]
        goal_t = (float(goal[0]), float(goal[1]))
        d = distance_field(house.grid, house.reachable, goal_t).distance[cells[:, 0], cells[:, 1]]
        ring = np.flatnonzero((d >= min_distance) & (d <= max_distance))
        if ring.size == 0:
            continue
        i = int(ring[rng.integers(ring.size)])
        yaw = float(rng.uniform(-math.pi, math.pi))
        start = (float(points[i, 0]), float(points[i, 1]), yaw)
        out.append(
            PointNavEpisode(f"{prefix}-{len(out):03d}", house.seed, house.size_class, start, goal_t, float(d[i]))
        )
    return out


class PointNav(ReachTask):
    """Reach a goal coordinate within ``config.success_distance``; see the module docstring."""

    episode_order = "cycle"

    def __init__(
        self,
        house: House,
        episodes: Sequence[PointNavEpisode],
        robot: DiffDriveRobot | None = None,
        config: PointNavConfig | None = None,
    ) -> None:
        super().__init__(house, robot, episodes, config or PointNavConfig(), check_episode)
        self._make_observables()
        self._reset_episode_state(self._episodes[0])

    # -- structure ----------------------------------------------------------------------------------
    @property
    def goal_xy(self) -> tuple[float, float]:
        return self._episode.goal

    def _make_observables(self) -> None:
        plain = {
            "pointgoal": observable.Generic(lambda physics: self.pointgoal(self._robot.odometry.pose)),
            "goal_xy": observable.Generic(lambda physics: np.array(self._episode.goal, dtype=np.float64)),
        }
        self._set_observables(plain, {})

    def pointgoal(self, pose: tuple[float, float, float]) -> np.ndarray:
        """``[distance, bearing]`` of the episode's goal from ``pose`` (bearing positive to the left)."""
        dx, dy = self._episode.goal[0] - pose[0], self._episode.goal[1] - pose[1]
        return np.array([math.hypot(dx, dy), bearing(pose, self._episode.goal)], dtype=np.float64)

    # -- steps --------------------------------------------------------------------------------------
    def _distance_info(self, xy: tuple[float, float]) -> dict[str, float]:
        x, y = xy
        return {
            "distance_to_goal": self._distance,
            "euclidean_distance": math.hypot(x - self._episode.goal[0], y - self._episode.goal[1]),
        }

    def is_success(self, xy: tuple[float, float]) -> bool:
        gx, gy = self._episode.goal
        return math.hypot(xy[0] - gx, xy[1] - gy) <= self.config.success_distance

    def reached(self, physics, xy: tuple[float, float]) -> bool:
        return self.is_success(xy)

    # -- results --------------------------------------------------------------------------------------
    def episode_metrics(self) -> PointNavMetrics:
        """The episode's metrics so far (final once it has terminated)."""
        return PointNavMetrics(**self._reach_metrics())


def make_pointnav_env(
    house: House,
    episodes: Sequence[PointNavEpisode],
    *,
    config: PointNavConfig | None = None,
    camera: CameraConfig | None = None,
    sensors: str | SensorNoise = "paper",
    seed: int = 0,
) -> composer.Environment:
    """PointNav over ``episodes`` of one ``house`` (episodes run in order, cycling); a composer Environment.
    ``sensors``: the robot's noise preset (``"paper"``, noiseless; ``"noisy"``) or a `SensorNoise`."""
    robot = DiffDriveRobot(camera=camera, sensors=sensors)
    return make_environment(PointNav(house, episodes, robot, config), seed)
