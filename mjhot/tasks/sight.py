"""Line of sight for the Long-HOT reach rule: can the robot, from its camera height, see a prop?

MuJoCo rays (`mujoco.mj_ray`) from the eye -- above the robot's base centre at the camera's mount height,
so the test does not depend on where the robot faces -- to a few points on the prop: the middle and the top
of its axis and the two rims facing the robot, at half height. The prop is in sight when any ray reaches its
point before a wall or a piece of furniture (the house's solid geom group; floors, rugs, lamps and the
robot's own shell do not block). Seeing part of an object is enough, as it is for a camera.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

from mjhot.house.solids import GROUP_SOLID

_SOLID_ONLY = np.array([1 if g == GROUP_SOLID else 0 for g in range(mujoco.mjNGROUP)], dtype=np.uint8)
_END_SLACK = 1e-3  # a hit this close to the aimed point (as a fraction of the ray) is the point itself


def prop_points(eye_xy: tuple[float, float], xy: tuple[float, float], radius: float, height: float) -> np.ndarray:
    """(4, 3) points of a vertical cylinder standing at ``xy``: axis at half and 95 % height, and the two
    rims at half height, perpendicular to the line from ``eye_xy``."""
    dx, dy = xy[0] - eye_xy[0], xy[1] - eye_xy[1]
    n = math.hypot(dx, dy)
    px, py = (-dy / n, dx / n) if n > 1e-9 else (1.0, 0.0)
    rim = 0.8 * radius
    return np.array(
        [
            (xy[0], xy[1], 0.5 * height),
            (xy[0], xy[1], 0.95 * height),
            (xy[0] + rim * px, xy[1] + rim * py, 0.5 * height),
            (xy[0] - rim * px, xy[1] - rim * py, 0.5 * height),
        ]
    )


def sees_any(model: mujoco.MjModel, data: mujoco.MjData, eye: np.ndarray, points: np.ndarray) -> bool:
    """Whether a ray from ``eye`` reaches at least one of ``points`` with no solid geom before it."""
    geom = np.zeros(1, dtype=np.int32)
    eye = np.asarray(eye, dtype=np.float64)
    for p in np.asarray(points, dtype=np.float64):
        # mj_ray's distance is in units of the direction vector: with vec = p - eye, 1.0 is the point.
        hit = mujoco.mj_ray(model, data, eye, p - eye, _SOLID_ONLY, 1, -1, geom)
        if hit < 0 or hit >= 1.0 - _END_SLACK:
            return True
    return False
