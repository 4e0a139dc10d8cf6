"""Factories for composer environments set up the way mjhot tasks expect."""

from __future__ import annotations

import numpy as np
from dm_control import composer

from mjhot.house import House, generate_house
from mjhot.robot import CameraConfig, DiffDriveRobot, OdometryNoise


def make_environment(task: composer.Task, seed: int | np.random.RandomState = 0) -> composer.Environment:
    """A composer Environment over ``task``: the house compiles once, observations carry no buffer axis."""
    random_state = seed if isinstance(seed, np.random.RandomState) else np.random.RandomState(int(seed))
    return composer.Environment(
        task,
        random_state=random_state,
        recompile_mjcf_every_episode=False,
        strip_singleton_obs_buffer_dim=True,
    )


def make_roam_env(
    seed: int = 0,
    size: str = "medium",
    *,
    house: House | None = None,
    camera: CameraConfig | None = None,
    odometry_noise: OdometryNoise | None = None,
    action_mode: str = "discrete",
    max_steps: int = 500,
) -> composer.Environment:
    """The robot roaming house ``seed`` of ``size`` (or a given ``house``); see `mjhot.tasks.roam.Roam`."""
    from mjhot.tasks.roam import Roam

    house = house or generate_house(seed, size)
    robot = DiffDriveRobot(camera=camera, odometry_noise=odometry_noise)
    return make_environment(Roam(house, robot, action_mode=action_mode, max_steps=max_steps), seed)
