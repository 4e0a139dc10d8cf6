"""Odometry: the pose the robot believes it has, integrated from each action's measured motion.

Noiseless by default, in which case it tracks the true pose to floating-point error; with a noise model it
drifts the way wheel odometry does (errors proportional to the motion, never corrected).
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass, fields

import numpy as np

from mjhot.geometry import wrap_angle


@dataclass(frozen=True)
class OdometryNoise:
    """Wheel-odometry errors: zero-mean Gaussian errors per action, scaled by the action's motion, on top of
    systematic errors drawn once per episode.

    Per action: ``translation``, the std of the along/across-track error per metre travelled; ``rotation``,
    the std of the yaw error per radian turned; ``drift``, the std of the yaw error per metre travelled
    (rad/m). Per episode (UMBmark's systematic errors, Borenstein & Feng 1996, which dominate wheel odometry
    on smooth floors, and which a per-move Gaussian cannot make: its errors average out, these accumulate):
    ``scale``, the std of a relative error in every measured distance (the mean wheel radius is off);
    ``turn_scale``, the std of a relative error in every measured rotation (the effective track width is
    off); ``drift_bias``, the std of a yaw error per metre travelled (rad/m; the two wheels' radii differ, so
    a straight move reads as a curve). All are >= 0; all 0 (the default) is noiseless.
    """

    translation: float = 0.0
    rotation: float = 0.0
    drift: float = 0.0
    scale: float = 0.0
    turn_scale: float = 0.0
    drift_bias: float = 0.0

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            ok = isinstance(value, numbers.Real) and not isinstance(value, bool)
            if not (ok and value >= 0 and math.isfinite(value)):
                raise ValueError(f"OdometryNoise.{f.name} must be a finite number >= 0, got {value!r}")

    @property
    def noiseless(self) -> bool:
        return all(getattr(self, f.name) == 0 for f in fields(self))

    @property
    def systematic(self) -> bool:
        """Whether there is a per-episode part to draw (`Odometry.begin_episode`)."""
        return self.scale > 0 or self.turn_scale > 0 or self.drift_bias > 0


def relative(p0: tuple[float, float, float], p1: tuple[float, float, float]) -> tuple[float, float, float]:
    """Motion from pose ``p0`` to ``p1`` in ``p0``'s frame: (forward, left, yaw change)."""
    c, s = math.cos(p0[2]), math.sin(p0[2])
    dx, dy = p1[0] - p0[0], p1[1] - p0[1]
    return (c * dx + s * dy, -s * dx + c * dy, wrap_angle(p1[2] - p0[2]))


def compose(p: tuple[float, float, float], d: tuple[float, float, float]) -> tuple[float, float, float]:
    c, s = math.cos(p[2]), math.sin(p[2])
    yaw = p[2] + d[2]
    return (p[0] + c * d[0] - s * d[1], p[1] + s * d[0] + c * d[1], wrap_angle(yaw))


class Odometry:
    """Integrates true per-action motion, corrupted by ``noise``, from the episode's start pose."""

    def __init__(self, noise: OdometryNoise | None = None) -> None:
        self.noise = noise or OdometryNoise()
        self._estimate = (0.0, 0.0, 0.0)
        self._last_true = (0.0, 0.0, 0.0)
        self._bias = (0.0, 0.0, 0.0)  # this episode's (scale, turn_scale, drift_bias) errors

    @property
    def pose(self) -> tuple[float, float, float]:
        return self._estimate

    @property
    def bias(self) -> tuple[float, float, float]:
        """This episode's systematic errors: (distance scale error, rotation scale error, yaw per metre)."""
        return self._bias

    def begin_episode(self, rng: np.random.Generator) -> None:
        """Draw this episode's systematic errors from ``rng`` (no draw where the noise has none, so a noise
        without them keeps its per-action sequence)."""
        n = self.noise
        if n.systematic:
            self._bias = (
                float(rng.normal(0.0, n.scale)),
                float(rng.normal(0.0, n.turn_scale)),
                float(rng.normal(0.0, n.drift_bias)),
            )
        else:
            self._bias = (0.0, 0.0, 0.0)

    def reset(self, true_pose: tuple[float, float, float]) -> None:
        self._estimate = tuple(float(v) for v in true_pose)  # type: ignore[assignment]
        self._last_true = self._estimate

    def update(self, true_pose: tuple[float, float, float], rng: np.random.Generator | None = None) -> None:
        fwd, left, dyaw = relative(self._last_true, true_pose)
        if not self.noise.noiseless:
            if rng is None:
                raise ValueError("a noisy Odometry needs a random generator for update()")
            dist = math.hypot(fwd, left)
            n = self.noise
            if n.systematic:
                scale, turn_scale, drift_bias = self._bias
                fwd, left = fwd * (1.0 + scale), left * (1.0 + scale)
                dyaw = dyaw * (1.0 + turn_scale) + drift_bias * dist
            fwd += rng.normal(0.0, n.translation * dist) if dist > 0 else 0.0
            left += rng.normal(0.0, n.translation * dist) if dist > 0 else 0.0
            dyaw += rng.normal(0.0, n.rotation * abs(dyaw) + n.drift * dist) if (dyaw or dist) else 0.0
        self._estimate = compose(self._estimate, (fwd, left, dyaw))
        self._last_true = tuple(float(v) for v in true_pose)  # type: ignore[assignment]
