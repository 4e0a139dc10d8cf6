"""The differential-drive robot: MJCF entity, closed-loop discrete moves, odometry, noise models.

The names load lazily, so the body's numbers (`mjhot.robot.body`: radius, body band, camera geometry) come
without the simulator.
"""

from importlib import import_module as _import

_LAZY = {
    "BODY_BAND": "mjhot.robot.body",
    "RADIUS": "mjhot.robot.body",
    "CameraConfig": "mjhot.robot.body",
    "ActuationNoise": "mjhot.robot.noise",
    "DepthNoise": "mjhot.robot.noise",
    "DiffDriveRobot": "mjhot.robot.entity",
    "DriveParams": "mjhot.robot.drive",
    "Move": "mjhot.robot.drive",
    "MoveResult": "mjhot.robot.drive",
    "Odometry": "mjhot.robot.odometry",
    "OdometryNoise": "mjhot.robot.odometry",
    "SENSOR_PRESETS": "mjhot.robot.noise",
    "SensorNoise": "mjhot.robot.noise",
    "sensor_noise": "mjhot.robot.noise",
}

__all__ = sorted(_LAZY)


def __getattr__(name: str) -> object:
    if name in _LAZY:
        return getattr(_import(_LAZY[name]), name)
    raise AttributeError(f"module 'mjhot.robot' has no attribute {name!r}")
