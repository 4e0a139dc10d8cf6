"""The differential-drive robot: MJCF entity, closed-loop discrete moves, odometry."""

from mjhot.robot.drive import DriveParams, Move, MoveResult
from mjhot.robot.entity import RADIUS, CameraConfig, DiffDriveRobot
from mjhot.robot.odometry import Odometry, OdometryNoise

__all__ = [
    "RADIUS",
    "CameraConfig",
    "DiffDriveRobot",
    "DriveParams",
    "Move",
    "MoveResult",
    "Odometry",
    "OdometryNoise",
]
