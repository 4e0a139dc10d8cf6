"""`ObjectNav`: drive to one object of a Long-HOT scene (paper section 4.1, the sub-task HTP's object-nav
policy is trained on).

The world is a Long-HOT episode's scene as it stands at the start (`mjhot.tasks.scene.PropScene`): the K
targets, the container, the goal marker and the distractors, under the same look. The robot starts 1-5 m
(geodesic) from one of those K + 2 objects and is told which by ``objectgoal``, a one-hot vector over them
(targets, container, goal: the order of HTP's closeness vectors). Actions are the robot's moves: 0 FORWARD
0.25 m, 1 TURN_LEFT 30 deg, 2 TURN_RIGHT 30 deg.

**Success** (d_th of eq. (2)) is where the act that follows would succeed: the base centre within the
Long-HOT pick radius R (1.5 m, `mjhot.tasks.rules.PICK_RADIUS`) of the object's centre and, under the
default line-of-sight reach rule, the object in sight from the camera height. HTP hands control to
object-nav and fires PICKUP (DROP at the goal) once its closeness passes F_O^th, which maps to just inside
R; object-nav succeeding where the act would succeed is that hand-over. The episode ends there, or after
``max_steps``.

Reward (`ObjectNavReward`, eq. (2) with MultiON's scale): ``success`` (+3.0, MultiON's per-object bonus) on
the step that succeeds, ``slack`` (-0.01) every step, ``progress`` x the decrease of the geodesic distance to
the object (m), and ``collision`` (-0.01) for a move that touched an obstacle (eq. (2) names the term;
MultiON has none, so it is kept small). Discount 0 on a success, 1 otherwise (the step limit truncates).

Episodes are data (`ObjectNavEpisode`: the scene, the object, a start pose, the geodesic start-object
distance). `sample_objectnav_episodes(house, scenes, n, seed)` draws them: a scene, an object, then a start
among reachable cell centres whose geodesic distance to the object lies in [``min_distance``,
``max_distance``] and whose straight-line distance is over R (no episode starts solved), with a uniform yaw
(``starts="any"``). ``starts="in_view"`` draws the starts HTP hands over from: the object in line of sight
from the camera height (the reach rule's rays, walls and furniture blocking) and the yaw within
``view_half_angle`` of the bearing to it, so it is in the picture. Pick-drop passes control to object-nav
once the target is in view with a high closeness, or after turning to the node-direction that saw it
(`policies.htp.pickdrop`); ``"any"`` also asks for a search, which that hand-over does not.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import mujoco
import numpy as np
from dm_control.composer.observation import observable

from mjhot.env import make_episodes_env
from mjhot.episodes.dataset import EpisodeDataset, load_dataset
from mjhot.episodes.episode import Episode, check_scene
from mjhot.geodesic import distance_field
from mjhot.house import House, generate_house
from mjhot.house.appearance import DEFAULT_VISUALS, FLAT, check_visuals
from mjhot.house.spec import SIZE_CLASSES
from mjhot.robot import CameraConfig, DiffDriveRobot, sensor_noise
from mjhot.tasks.reach import ReachTask
from mjhot.tasks.rules import LINE_OF_SIGHT, PICK_RADIUS, check_reach_rule
from mjhot.tasks.scene import PropScene, object_shape, sees_object
from mjhot.tasks.sight import prop_points, sees_any

MAX_SAMPLING_TRIES = 200
STARTS = ("any", "in_view")  # how an episode's start relates to its object (module docstring)
# The camera's half field of view is 45 deg; 35 keeps a prop's body, not only its centre, in the picture.
VIEW_HALF_ANGLE = 35.0


def bearing(pose: Sequence[float], xy: Sequence[float]) -> float:
    """The direction of ``xy`` from ``pose`` (x, y, yaw) relative to its heading, radians in [-pi, pi]."""
    return math.remainder(math.atan2(xy[1] - pose[1], xy[0] - pose[0]) - pose[2], 2 * math.pi)


def object_xy(scene: Episode, index: int) -> tuple[float, float]:
    """Where object ``index`` of ``scene`` stands at the start: a target (0..K-1), the container (K), the goal (K+1)."""
    k = scene.k
    if not 0 <= index <= k + 1:
        raise ValueError(
            f"object index {index} is out of range for K = {k}: 0..{k - 1} targets, {k} container, {k + 1} goal"
        )
    xy = scene.objects[index] if index < k else scene.container if index == k else scene.goal
    return float(xy[0]), float(xy[1])


def object_name(index: int, k: int) -> str:
    return f"target {index}" if index < k else "container" if index == k else "goal"


@dataclass(frozen=True)
class ObjectNavEpisode:
    """One object-navigation episode: a Long-HOT scene, the object to reach, a start pose, and the geodesic
    start-object distance (SPL's shortest path)."""

    episode_id: str
    scene: Episode
    target: int  # object index: 0..K-1 targets, K container, K+1 goal
    start: tuple[float, float, float]  # x, y, yaw (m, m, rad)
    geodesic_distance: float

    @property
    def house_seed(self) -> int:
        return self.scene.house_seed

    @property
    def house_size(self) -> str:
        return self.scene.house_size

    @property
    def k(self) -> int:
        return self.scene.k

    @property
    def target_xy(self) -> tuple[float, float]:
        return object_xy(self.scene, self.target)

    def to_json(self) -> dict:
        r = lambda v: round(float(v), 4)  # noqa: E731
        return {
            "episode_id": self.episode_id,
            "scene": self.scene.to_json(),
            "target": int(self.target),
            "start": [r(v) for v in self.start],
            "geodesic_distance": r(self.geodesic_distance),
        }

    @classmethod
    def from_json(cls, rec: dict) -> ObjectNavEpisode:
        try:
            start = tuple(float(v) for v in rec["start"])
            if len(start) != 3:
                raise ValueError(f"start needs 3 values (x, y, yaw), got {len(start)}")
            scene = Episode.from_json(rec["scene"], where=f"episode {rec.get('episode_id')!r}: scene")
            target = int(rec["target"])
            object_xy(scene, target)  # in range
            return cls(str(rec["episode_id"]), scene, target, start, float(rec["geodesic_distance"]))  # type: ignore[arg-type]
        except (KeyError, TypeError) as e:
            raise ValueError(f"malformed ObjectNav episode record ({e!r}): {str(rec)[:200]}") from None


@dataclass(frozen=True)
class ObjectNavReward:
    """Eq. (2): r_obj on success, r_slack, r_d2o (the decrease of the geodesic distance), r_collision."""

    success: float = 3.0
    slack: float = -0.01
    progress: float = 1.0
    collision: float = -0.01


@dataclass(frozen=True)
class ObjectNavConfig:
    max_steps: int = 500
    success_distance: float = PICK_RADIUS  # d_th: the Long-HOT pick radius R (see the module docstring)
    reach: str = LINE_OF_SIGHT  # "line_of_sight": within d_th and in sight; "distance": within d_th
    reward: ObjectNavReward = field(default_factory=ObjectNavReward)
    visuals: str = DEFAULT_VISUALS
    distractors: bool = True
    privileged: bool = False  # privileged/pose and privileged/house

    def __post_init__(self) -> None:
        if not (isinstance(self.max_steps, int) and self.max_steps > 0):
            raise ValueError(f"max_steps must be a positive integer, got {self.max_steps!r}")
        if not (isinstance(self.success_distance, (int, float)) and self.success_distance > 0):
            raise ValueError(f"success_distance must be > 0 m, got {self.success_distance!r}")
        check_reach_rule(self.reach)
        check_visuals(self.visuals)


@dataclass(frozen=True)
class ObjectNavMetrics:
    episode_id: str
    target: int
    success: bool
    spl: float  # success x geodesic / max(path length, geodesic)
    steps: int
    collisions: int
    path_length: float  # m, the base's true displacements summed
    geodesic_distance: float  # m, start to object
    final_distance: float  # m, geodesic from where the robot ended to the object

    def as_dict(self) -> dict:
        return dict(self.__dict__)


def check_episode(house: House, episode: ObjectNavEpisode) -> None:
    """Raise `ValueError` unless ``episode`` fits ``house`` (its scene, its object, its start)."""
    check_scene(house, episode.scene)
    object_xy(episode.scene, episode.target)
    x, y = episode.start[:2]
    if not (math.isfinite(x) and math.isfinite(y) and bool(house.is_reachable(np.array([x, y])))):
        raise ValueError(
            f"episode {episode.episode_id}: start ({x:.3f}, {y:.3f}) is not in the reachable free space of house "
            f"{house.size_class}/{house.seed}; sample episodes with sample_objectnav_episodes"
        )


def sample_objectnav_episodes(
    house: House,
    scenes: Sequence[Episode],
    n: int,
    seed: int = 0,
    min_distance: float = 1.0,
    max_distance: float = 5.0,
    clear_of: float = PICK_RADIUS,
    prefix: str | None = None,
    starts: str = "any",
    view_half_angle: float = VIEW_HALF_ANGLE,
    eye_height: float | None = None,
) -> list[ObjectNavEpisode]:
    """``n`` episodes over ``scenes`` (Long-HOT episodes of ``house``), a pure function of the arguments
    (see the module docstring). ``clear_of``: the least straight-line start-object distance (the success
    distance, so no episode starts solved). ``starts``: "any" or "in_view" (in line of sight from
    ``eye_height``, default the robot camera's mount height, and within ``view_half_angle`` degrees of the
    heading). Ids read ``{prefix}-{i:03d}``."""
    if not (isinstance(n, int) and n >= 0):
        raise ValueError(f"n must be a non-negative integer, got {n!r}")
    if not 0 <= min_distance < max_distance:
        raise ValueError(f"need 0 <= min_distance < max_distance, got {min_distance}, {max_distance}")
    if starts not in STARTS:
        raise ValueError(f"starts must be one of {STARTS}, got {starts!r}")
    if not 0.0 < view_half_angle <= 180.0:
        raise ValueError(f"view_half_angle must be in (0, 180] degrees, got {view_half_angle!r}")
    if n and not scenes:
        raise ValueError("no scenes to sample ObjectNav episodes from")
    for scene in scenes:
        check_scene(house, scene)
    rng = np.random.default_rng([int(seed), house.seed, sorted(SIZE_CLASSES).index(house.size_class)])
    cells = np.argwhere(house.reachable)
    points = house.grid.cell_to_world(cells)
    prefix = prefix or f"objectnav-{house.size_class}-{house.seed}-s{seed}"
    sight = _HouseSight(house, eye_height) if starts == "in_view" and n else None
    out: list[ObjectNavEpisode] = []
    tries = 0
    while len(out) < n:
        tries += 1
        if tries > MAX_SAMPLING_TRIES + n:
            raise RuntimeError(
                f"could not sample {n} ObjectNav episodes {min_distance}-{max_distance} m from an object in house "
                f"{house.size_class}/{house.seed} ({len(out)} found)"
            )
        scene = scenes[int(rng.integers(len(scenes)))]
        target = int(rng.integers(scene.k + 2))
        goal = object_xy(scene, target)
        d = distance_field(house.grid, house.reachable, goal).distance[cells[:, 0], cells[:, 1]]
        straight = np.hypot(points[:, 0] - goal[0], points[:, 1] - goal[1])
        ring = np.flatnonzero((d >= min_distance) & (d <= max_distance) & (straight > clear_of))
        if ring.size == 0:
            continue
        if sight is None:
            i = int(ring[rng.integers(ring.size)])
            yaw = float(rng.uniform(-math.pi, math.pi))
        else:  # the ring's points in a random order, the first in sight (uniform over those in sight), and
            # a heading with the object within view_half_angle of it
            shape = object_shape(target, scene.k)
            i = next((int(j) for j in rng.permutation(ring) if sight.sees(points[j], goal, shape)), -1)
            if i < 0:
                continue
            off = math.radians(view_half_angle)
            towards = bearing((points[i, 0], points[i, 1], 0.0), goal)
            yaw = float(math.remainder(towards + rng.uniform(-off, off), 2 * math.pi))
        start = (float(points[i, 0]), float(points[i, 1]), yaw)
        out.append(ObjectNavEpisode(f"{prefix}-{len(out):03d}", scene, target, start, float(d[i])))
    return out


class _HouseSight:
    """The reach rule's line-of-sight rays (`mjhot.tasks.sight`) in ``house`` alone, without an episode's
    props (they are not of the solid group that blocks a view): for sampling in-view starts."""

    def __init__(self, house: House, eye_height: float | None = None) -> None:
        self.model = mujoco.MjModel.from_xml_string(house.to_xml(visuals=FLAT))
        self.data = mujoco.MjData(self.model)
        mujoco.mj_forward(self.model, self.data)
        self.eye_height = CameraConfig().mount_height if eye_height is None else float(eye_height)

    def sees(self, point: np.ndarray, xy: tuple[float, float], shape: tuple[float, float]) -> bool:
        """Whether the prop of ``shape`` at ``xy`` is in sight from the eye above ``point`` (x, y)."""
        eye = np.array([point[0], point[1], self.eye_height])
        return sees_any(self.model, self.data, eye, prop_points((float(point[0]), float(point[1])), xy, *shape))


class ObjectNav(ReachTask):
    """Reach one object of a Long-HOT scene; see the module docstring."""

    def __init__(
        self,
        house: House,
        episodes: Sequence[ObjectNavEpisode],
        robot: DiffDriveRobot | None = None,
        config: ObjectNavConfig | None = None,
    ) -> None:
        self._k = self._common_k(episodes, "scenes of the same K")
        super().__init__(house, robot, episodes, config or ObjectNavConfig(), check_episode)
        self._scene = PropScene(self._arena, self._k, [e.scene for e in episodes], distractors=self.config.distractors)
        self._set_observables({"objectgoal": observable.Generic(lambda physics: self.objectgoal())}, {})
        self._reset_episode_state(self._episodes[0])

    # -- structure ----------------------------------------------------------------------------------
    @property
    def k(self) -> int:
        return self._k

    @property
    def scene(self) -> PropScene:
        return self._scene

    @property
    def goal_xy(self) -> tuple[float, float]:
        return self._episode.target_xy

    def rules(self) -> dict:
        return {"pick_radius": self.config.success_distance, "reach": self.config.reach}

    def objectgoal(self) -> np.ndarray:
        """One-hot (K + 2,) of the episode's object: targets, container, goal."""
        out = np.zeros(self._k + 2, dtype=np.float32)
        out[self._episode.target] = 1.0
        return out

    # -- episodes and steps -------------------------------------------------------------------------
    def _place_props(self, physics, episode: ObjectNavEpisode) -> None:
        self._scene.place(physics, episode.scene, self.light_at)

    def _distance_info(self, xy: tuple[float, float]) -> dict[str, float]:
        return {"distance_to_object": self._distance}

    def reached(self, physics, xy: tuple[float, float]) -> bool:
        """Within d_th of the object and, under the line-of-sight rule, with the object in sight."""
        goal = self._episode.target_xy
        if math.hypot(xy[0] - goal[0], xy[1] - goal[1]) > self.config.success_distance:
            return False
        if self.config.reach != LINE_OF_SIGHT:
            return True
        shape = object_shape(self._episode.target, self._k)
        return sees_object(physics, self._robot.camera_config.mount_height, xy, goal, shape)

    def start_view(self, physics) -> tuple[bool, float]:
        """What the robot has of its object at the episode's start: whether it is in sight from the camera
        height (the reach rule's rays) and its bearing from the start heading (degrees)."""
        start, goal = self._episode.start, self._episode.target_xy
        shape = object_shape(self._episode.target, self._k)
        sees = sees_object(physics, self._robot.camera_config.mount_height, start[:2], goal, shape)
        return bool(sees), math.degrees(bearing(start, goal))

    # -- results --------------------------------------------------------------------------------------
    def episode_metrics(self) -> ObjectNavMetrics:
        """The episode's metrics so far (final once it has terminated)."""
        return ObjectNavMetrics(target=int(self._episode.target), **self._reach_metrics())


def objectnav_episodes(
    dataset: str | object = "train_mini", per_house: int = 20, seed: int = 0, **sampling: float
) -> list[ObjectNavEpisode]:
    """ObjectNav episodes over a Long-HOT dataset's scenes (a shipped name, a path or an EpisodeDataset):
    ``per_house`` in each of its houses, grouped by house (`sample_objectnav_episodes` for ``sampling``)."""
    ds = dataset if isinstance(dataset, EpisodeDataset) else load_dataset(dataset)  # type: ignore[arg-type]
    by_house: dict[tuple[str, int], list[Episode]] = {}
    for ep in ds.episodes:
        by_house.setdefault((ep.house_size, ep.house_seed), []).append(ep)
    out: list[ObjectNavEpisode] = []
    for (size, house_seed), scenes in by_house.items():
        house = generate_house(house_seed, size)
        out += sample_objectnav_episodes(house, scenes, per_house, seed=seed, **sampling)
    return out


def make_objectnav_env(
    episodes: Sequence[ObjectNavEpisode],
    *,
    config: ObjectNavConfig | None = None,
    camera=None,
    sensors="paper",
    seed: int = 0,
    order: str = "random",
    keep_houses: int = 1,
):
    """ObjectNav over ``episodes`` (one house: a composer Environment; several: a `HouseSwitchingEnvironment`
    with ``keep_houses`` built houses open at once)."""
    if not episodes:
        raise ValueError("make_objectnav_env needs at least one episode")
    sensors = sensor_noise(sensors)

    def make_task(house: House, eps: list) -> ObjectNav:
        return ObjectNav(house, eps, DiffDriveRobot(camera=camera, sensors=sensors), config)

    return make_episodes_env(list(episodes), make_task, seed=seed, order=order, keep_houses=keep_houses)
