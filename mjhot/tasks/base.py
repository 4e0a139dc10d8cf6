"""`HouseTask`: what every mjhot task shares -- one house arena, the robot attached to it with its camera
and odometry observables on, one composer control step per discrete move, task observables split into
plain ones and privileged ones (off unless asked for, for oracle agents), the episode list with the choice
of the next one, the house's geodesic distance fields, the per-step bookkeeping (steps, collisions, path
length, trajectory, odometry), and the `EnvInfo` an agent is configured with."""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
from dm_control import composer
from dm_control.composer.observation import observable

from mjhot.agents import EnvInfo
from mjhot.arena import HouseArena
from mjhot.geodesic import GeodesicCache
from mjhot.house import House
from mjhot.house.appearance import DEFAULT_VISUALS, REALISTIC, check_visuals, room_light_at, room_lights
from mjhot.house.spec import SIZE_CLASSES
from mjhot.render.culling import RoomCulling
from mjhot.robot import DiffDriveRobot

PHYSICS_TIMESTEP = 0.01
MOVE_NAMES = ("FORWARD", "TURN_LEFT", "TURN_RIGHT")


def house_key(house: House) -> np.ndarray:
    """What ``privileged/house`` reports: ``[seed, index of the size class in sorted(SIZE_CLASSES), rooms,
    length and width in decimetres, grid cell in millimetres]``, the house's identity, so an oracle can check
    that the `HouseSpec` it was configured with (`EnvInfo`) is the house it stands in."""
    s = house.spec
    return np.array(
        [
            s.seed,
            sorted(SIZE_CLASSES).index(s.size),
            s.rooms,
            round(s.length * 10),
            round(s.width * 10),
            round(s.grid_resolution * 1000),
        ],
        dtype=np.int64,
    )


class HouseTask(composer.Task):
    """Base of Roam, LongHOT, and PointNav and ObjectNav (through `mjhot.tasks.reach.ReachTask`). ``substeps``
    > 1 only for continuous control: a discrete move is a closed-loop controller that runs inside the single
    substep's ``before_substep``.

    Episodic subclasses pass their ``episodes`` and a ``check_episode`` (raising on an episode that does not
    fit the house), having checked there is one (`_require_episodes`) and, if built for one K, that they
    share it (`_common_k`); ``episode_order`` says which episode a reset starts when none was set with
    `set_next_episode`: ``"random"`` (drawn from the environment's random state, so a seeded reset repeats
    itself) or ``"cycle"`` (in order). Subclasses report their step limit, action names and privileged flag
    through `max_steps`, `action_names` and `privileged`; `env_info` builds the agent's `EnvInfo` from them.
    """

    episode_order = "random"

    def __init__(
        self,
        house: House,
        robot: DiffDriveRobot | None = None,
        substeps: int = 1,
        episodes: Sequence[Any] = (),
        check_episode: Callable[[House, Any], None] | None = None,
        visuals: str = DEFAULT_VISUALS,
    ) -> None:
        self._house = house
        self._visuals = check_visuals(visuals)
        self._room_lights = room_lights(house) if visuals == REALISTIC else None
        self._check_episode = check_episode
        for ep in episodes:
            self._check(ep)
        self._episodes = list(episodes)
        self._next_episode: Any = None
        self._episode_cursor = 0
        self._episode: Any = self._episodes[0] if self._episodes else None
        self._arena = HouseArena(house, visuals=visuals)
        self._geodesics = GeodesicCache(house.grid, house.reachable)
        self._robot = robot or DiffDriveRobot()
        self._arena.attach(self._robot)
        # The camera draws only the rooms it can see (same frames, a cost that does not grow with the house).
        self._robot.camera.culling = RoomCulling(house.plan, house.spec.wall_thickness)
        for name in ("rgb", "depth", "pose"):
            getattr(self._robot.observables, name).enabled = True
        self.set_timesteps(control_timestep=PHYSICS_TIMESTEP * substeps, physics_timestep=PHYSICS_TIMESTEP)
        self._task_observables: dict = {}
        self._clear_bookkeeping((0.0, 0.0))

    # -- structure ----------------------------------------------------------------------------------
    @property
    def root_entity(self) -> HouseArena:
        return self._arena

    @property
    def robot(self) -> DiffDriveRobot:
        return self._robot

    @property
    def house(self) -> House:
        return self._house

    @property
    def geodesics(self) -> GeodesicCache:
        """Geodesic distance fields of this house, computed as asked for and kept (the episodic tasks'
        rewards and metrics, labels, tests)."""
        return self._geodesics

    @property
    def visuals(self) -> str:
        """The house's look: "flat" or "realistic" (`mjhot.house.appearance`)."""
        return self._visuals

    def light_at(self, x: float, y: float) -> np.ndarray | None:
        """The room light at (x, y) under realistic visuals (None under flat: props keep their glow)."""
        if self._room_lights is None:
            return None
        return room_light_at(self._house, self._room_lights, x, y)

    @property
    def task_observables(self) -> dict:
        return self._task_observables

    def _set_observables(self, plain: dict, privileged: dict) -> None:
        """Install task observables; the true pose and the house id join every task's privileged set."""
        key = house_key(self._house)
        privileged = {
            "privileged/pose": observable.Generic(lambda physics: np.array(self._robot.true_pose(physics))),
            "privileged/house": observable.Generic(lambda physics: key.copy()),
            **privileged,
        }
        for value in plain.values():
            value.enabled = True
        for value in privileged.values():
            value.enabled = self.privileged
        self._task_observables = {**plain, **privileged}

    # -- what the agent is told ---------------------------------------------------------------------
    @property
    def max_steps(self) -> int:
        raise NotImplementedError

    @property
    def action_names(self) -> tuple[str, ...]:
        return MOVE_NAMES

    @property
    def privileged(self) -> bool:
        return False

    def rules(self) -> dict[str, Any]:
        """Task rules an agent must know (Long-HOT: ``pick_radius``, ``capacity``); none by default."""
        return {}

    def env_info(self) -> EnvInfo:
        """What this task fixes for the agent (see `mjhot.agents.EnvInfo`)."""
        drive = self._robot.drive_params
        return EnvInfo(
            max_steps=self.max_steps,
            actions=self.action_names,
            forward_m=drive.forward_m,
            turn_deg=math.degrees(drive.turn_rad),
            camera=self._robot.camera_config,
            privileged=self.privileged,
            visuals=self._visuals,
            house=self._house.spec if self.privileged else None,
            sensors=self._robot.sensors.name,
            **self.rules(),
        )

    # -- episodes -----------------------------------------------------------------------------------
    @property
    def episodes(self) -> list:
        return list(self._episodes)

    @property
    def episode(self) -> Any:
        return self._episode

    def _require_episodes(self, episodes: Sequence[Any]) -> None:
        """For an episodic task's constructor: raise `ValueError` unless there is at least one episode."""
        if not episodes:
            raise ValueError(f"{type(self).__name__} needs at least one episode")

    def _common_k(self, episodes: Sequence[Any], what: str = "the same K") -> int:
        """The K (number of target objects) all of ``episodes`` share, for a task built for one K; raise
        `ValueError` if there are none or they differ (``what``: what the message says they need)."""
        self._require_episodes(episodes)
        ks = {ep.k for ep in episodes}
        if len(ks) != 1:
            raise ValueError(f"all episodes of a task need {what}, got {sorted(ks)}")
        return ks.pop()

    def _check(self, episode: Any) -> None:
        if self._check_episode is not None:
            self._check_episode(self._house, episode)

    def set_next_episode(self, episode: Any) -> None:
        """Make the next reset start ``episode`` (an episode of this house, or its id)."""
        if isinstance(episode, str):
            found = next((e for e in self._episodes if e.episode_id == episode), None)
            if found is None:
                raise ValueError(
                    f"no episode {episode!r} in this task (house {self._house.size_class}/{self._house.seed})"
                )
            episode = found
        self._check(episode)
        self._next_episode = episode

    def _choose_episode(self, random_state: np.random.RandomState) -> Any:
        """The episode this reset starts: the one set with `set_next_episode`, else per ``episode_order``."""
        if self._next_episode is not None:
            episode, self._next_episode = self._next_episode, None
        elif self.episode_order == "random":
            episode = self._episodes[int(random_state.randint(len(self._episodes)))]
        else:
            episode = self._episodes[self._episode_cursor % len(self._episodes)]
            self._episode_cursor += 1
        self._episode = episode
        return episode

    # -- per-step bookkeeping -----------------------------------------------------------------------
    def _clear_bookkeeping(self, xy: tuple[float, float]) -> None:
        self._steps = 0
        self._collisions = 0
        self._path_length = 0.0
        self._last_xy = (float(xy[0]), float(xy[1]))
        self.trajectory: list[tuple[float, float]] = [self._last_xy]  # the base's true (x, y) after each step

    def _start_episode(self, physics, random_state: np.random.RandomState, start: Sequence[float]) -> None:
        """Put the robot at ``start`` (x, y, yaw), restart odometry and the step bookkeeping. The robot's
        noise generators come from ``random_state`` (one draw), so a seeded reset repeats its noise."""
        self._robot.begin_episode(random_state)
        x, y, yaw = (float(v) for v in start[:3])
        self._robot.place(physics, x, y, yaw)
        self._clear_bookkeeping((x, y))

    def _record_step(self, physics, collided: bool) -> tuple[float, float]:
        """After a step: count it (and a collision), update odometry, add the true displacement to the path
        length and the trajectory. Returns the base's true (x, y)."""
        self._steps += 1
        self._collisions += int(collided)
        self._robot.update_odometry(physics)
        x, y, _ = self._robot.true_pose(physics)
        self._path_length += math.hypot(x - self._last_xy[0], y - self._last_xy[1])
        self._last_xy = (x, y)
        self.trajectory.append(self._last_xy)
        return self._last_xy

    @property
    def steps(self) -> int:
        return self._steps

    @property
    def collisions(self) -> int:
        return self._collisions

    @property
    def path_length(self) -> float:
        return self._path_length
