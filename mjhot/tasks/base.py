"""`HouseTask`: what every mjhot task shares -- one house arena, the robot attached to it with its camera
and odometry observables on, one composer control step per discrete move, and task observables split
into plain ones and privileged ones (off unless asked for, for oracle agents)."""

from __future__ import annotations

import numpy as np
from dm_control import composer
from dm_control.composer.observation import observable

from mjhot.arena import HouseArena
from mjhot.house import House
from mjhot.house.spec import SIZE_CLASSES
from mjhot.robot import DiffDriveRobot

PHYSICS_TIMESTEP = 0.01


def house_key(house: House) -> np.ndarray:
    """``[seed, index of the size class in sorted(SIZE_CLASSES)]``: what ``privileged/house`` reports, from
    which an oracle agent regenerates the house (and its ground-truth grid) itself."""
    return np.array([house.seed, sorted(SIZE_CLASSES).index(house.size_class)], dtype=np.int64)


class HouseTask(composer.Task):
    """Base of Roam, LongHOT and PointNav. ``substeps`` > 1 only for continuous control: a discrete move is
    a closed-loop controller that runs inside the single substep's ``before_substep``."""

    def __init__(self, house: House, robot: DiffDriveRobot | None = None, substeps: int = 1) -> None:
        self._house = house
        self._arena = HouseArena(house)
        self._robot = robot or DiffDriveRobot()
        self._arena.attach(self._robot)
        for name in ("rgb", "depth", "pose"):
            getattr(self._robot.observables, name).enabled = True
        self.set_timesteps(control_timestep=PHYSICS_TIMESTEP * substeps, physics_timestep=PHYSICS_TIMESTEP)
        self._task_observables: dict = {}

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
    def task_observables(self) -> dict:
        return self._task_observables

    def _set_observables(self, plain: dict, privileged: dict, privileged_on: bool) -> None:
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
            value.enabled = privileged_on
        self._task_observables = {**plain, **privileged}
