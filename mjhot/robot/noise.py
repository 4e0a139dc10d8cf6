"""Noise models of the robot's sensors and moves, and the named presets a run picks them by.

The paper's simulator (Habitat, as Long-HOT used it) has noiseless depth, exact moves and exact odometry,
and its appendix A.4 names that as its limitation. Three models, each off by default:

* `DepthNoise`: what a structured-light depth camera does to a perfect depth image -- a multiplicative
  error whose spread grows with distance, pixels that return nothing (0.0 marks missing depth), more of
  them far away and along depth edges, and no returns beyond the sensor's range;
* `OdometryNoise` (`mjhot.robot.odometry`): per-move Gaussian errors plus per-episode systematic ones;
* `ActuationNoise`: the realised FORWARD and TURN vary around their nominal 0.25 m and 30 degrees, as the
  PyRobot LoCoBot model Habitat uses for noisy actions.

`SensorNoise` bundles the three under a name; `SENSOR_PRESETS` holds ``"paper"`` (all noiseless, the
default: the paper's setting) and ``"noisy"`` (values from the literature, see each field below), and
`sensor_noise` turns a preset name, a bundle or its dict form into a bundle. Every draw comes from the
generators the robot derives from the task's random state at the start of an episode
(`mjhot.robot.entity.DiffDriveRobot.begin_episode`), so a seed repeats the noise exactly.

This module imports numpy only, so the command line can list the presets cheaply.
"""

from __future__ import annotations

import math
import numbers
from dataclasses import asdict, dataclass, field, fields
from typing import Any

import numpy as np

from mjhot.robot.odometry import OdometryNoise

__all__ = [
    "SENSOR_PRESETS",
    "ActuationNoise",
    "DepthNoise",
    "OdometryNoise",
    "SensorNoise",
    "sensor_noise",
]

# PyRobot's truncation: every sampled error stays within 3 standard deviations of its mean.
TRUNCATE_SIGMA = 3.0
# ... and a move always goes at least this fraction of its nominal size in its own direction (PyRobot's
# truncation at -0.95 of the commanded amount), so a FORWARD never backs up and a TURN never turns the other way.
MIN_MOVE_FRACTION = 0.05


def _check(obj: object, *, signed: tuple[str, ...] = (), probabilities: tuple[str, ...] = ()) -> None:
    """Every field finite; >= 0 unless ``signed``; in [0, 1] if a probability. Errors name the field."""
    cls = type(obj).__name__
    for f in fields(obj):  # type: ignore[arg-type]
        value = getattr(obj, f.name)
        if value is None and f.default is None:
            continue
        if isinstance(value, bool) or not isinstance(value, numbers.Real) or not math.isfinite(value):
            raise ValueError(f"{cls}.{f.name} must be a finite number, got {value!r}")
        if f.name not in signed and value < 0:
            raise ValueError(f"{cls}.{f.name} must be >= 0, got {value!r}")
        if f.name in probabilities and value > 1:
            raise ValueError(f"{cls}.{f.name} is a probability and must be in [0, 1], got {value!r}")


@dataclass(frozen=True)
class DepthNoise:
    """A structured-light depth camera's errors on a perfect planar depth image (metres).

    Each return at depth ``d`` becomes ``d * (1 + e)``, ``e`` Gaussian with std ``relative_std +
    relative_std_per_m * d`` (truncated at 3 std), so the absolute error grows with ``d**2``, as the axial
    noise of a Kinect-type sensor does. A return goes missing (0.0) with probability ``dropout +
    dropout_per_m * d``, plus ``edge_dropout`` where the pixel lies on a depth edge: a jump of more than
    ``edge_threshold`` (relative) to one of its four neighbours, where such sensors lose returns to the
    projector's shadow and mixed pixels. Returns at or beyond ``max_range`` (m; None: no limit) are missing.
    Pixels at the far plane (no return in the perfect image) are left as they are, unless beyond
    ``max_range``.
    """

    relative_std: float = 0.0
    relative_std_per_m: float = 0.0
    dropout: float = 0.0
    dropout_per_m: float = 0.0
    edge_dropout: float = 0.0
    edge_threshold: float = 0.1
    max_range: float | None = None

    def __post_init__(self) -> None:
        _check(self, probabilities=("dropout", "edge_dropout"))
        if self.edge_threshold <= 0:
            raise ValueError(f"DepthNoise.edge_threshold must be > 0, got {self.edge_threshold!r}")
        if self.max_range is not None and self.max_range <= 0:
            raise ValueError(f"DepthNoise.max_range must be > 0 (or None: no limit), got {self.max_range!r}")

    @property
    def noiseless(self) -> bool:
        return (
            self.relative_std == 0
            and self.relative_std_per_m == 0
            and self.dropout == 0
            and self.dropout_per_m == 0
            and self.edge_dropout == 0
            and self.max_range is None
        )

    def apply(self, depth: np.ndarray, rng: np.random.Generator, far: float = math.inf) -> np.ndarray:
        """``depth`` with this noise, drawn from ``rng``; ``far``: the far plane (pixels there saw nothing).
        Returns ``depth`` itself when noiseless, else a new array of its dtype."""
        if self.noiseless:
            return depth
        d = np.asarray(depth, dtype=np.float64)
        ret = np.isfinite(d) & (d > 0.0) & (d < far)
        out = d.copy()
        if self.relative_std > 0 or self.relative_std_per_m > 0:
            std = self.relative_std + self.relative_std_per_m * d
            e = np.clip(rng.standard_normal(d.shape), -TRUNCATE_SIGMA, TRUNCATE_SIGMA) * std
            out = np.where(ret, np.maximum(d * (1.0 + e), 0.0), out)
        if self.dropout > 0 or self.dropout_per_m > 0 or self.edge_dropout > 0:
            p = self.dropout + self.dropout_per_m * np.where(ret, d, 0.0)
            if self.edge_dropout > 0:
                p = p + self.edge_dropout * depth_edges(d, self.edge_threshold)
            out = np.where(ret & (rng.random(d.shape) < p), 0.0, out)
        if self.max_range is not None:
            out = np.where(np.isfinite(d) & (d >= self.max_range), 0.0, out)
        return out.astype(np.asarray(depth).dtype, copy=False)


def depth_edges(depth: np.ndarray, threshold: float) -> np.ndarray:
    """Pixels whose depth differs from one of their four neighbours by more than ``threshold`` relative to
    the nearer of the two (both must be returns: finite and > 0)."""
    d = np.asarray(depth, dtype=np.float64)
    ok = np.isfinite(d) & (d > 0.0)
    edge = np.zeros(d.shape, dtype=bool)
    for axis in (0, 1):
        a = d.take(range(d.shape[axis] - 1), axis=axis)
        b = d.take(range(1, d.shape[axis]), axis=axis)
        both = ok.take(range(d.shape[axis] - 1), axis=axis) & ok.take(range(1, d.shape[axis]), axis=axis)
        with np.errstate(invalid="ignore", divide="ignore"):
            jump = both & (np.abs(a - b) > threshold * np.minimum(a, b))
        lo = [slice(None)] * 2
        hi = [slice(None)] * 2
        lo[axis], hi[axis] = slice(0, -1), slice(1, None)
        edge[tuple(lo)] |= jump
        edge[tuple(hi)] |= jump
    return edge


@dataclass(frozen=True)
class ActuationNoise:
    """How far the realised moves stray from the nominal FORWARD and TURN (PyRobot's model's shape).

    A FORWARD goes ``forward_m + e`` (``e`` in metres: mean ``forward_bias``, std ``forward_std``) and ends
    with its heading changed by a yaw error (degrees, left positive: mean ``forward_yaw_bias``, std
    ``forward_yaw_std``), driving along a line turned by that error, so it also lands off its start line. A
    TURN turns ``turn_deg + e`` in its own direction (``e`` in degrees: mean ``turn_bias``, positive
    overshoots; std ``turn_std``). Errors are Gaussian truncated at 3 std, and a move always goes at least
    5 % of its nominal size. Biases may be negative; stds are >= 0. The moves stay closed-loop (`drive.py`):
    a move that meets an obstacle still stops short.
    """

    forward_bias: float = 0.0
    forward_std: float = 0.0
    forward_yaw_bias: float = 0.0
    forward_yaw_std: float = 0.0
    turn_bias: float = 0.0
    turn_std: float = 0.0

    def __post_init__(self) -> None:
        _check(self, signed=("forward_bias", "forward_yaw_bias", "turn_bias"))

    @property
    def noiseless(self) -> bool:
        return all(getattr(self, f.name) == 0 for f in fields(self))

    def forward(self, forward_m: float, rng: np.random.Generator) -> tuple[float, float]:
        """A FORWARD's realised (distance in m, yaw change in rad), drawn from ``rng``."""
        low = -(1.0 - MIN_MOVE_FRACTION) * forward_m
        distance = forward_m + _truncated_normal(rng, self.forward_bias, self.forward_std, low)
        yaw = _truncated_normal(rng, self.forward_yaw_bias, self.forward_yaw_std)
        return distance, math.radians(yaw)

    def turn(self, turn_rad: float, rng: np.random.Generator) -> float:
        """A TURN's realised size (rad, > 0; the caller gives it the turn's direction), drawn from ``rng``."""
        turn_deg = math.degrees(turn_rad)
        low = -(1.0 - MIN_MOVE_FRACTION) * turn_deg
        return math.radians(turn_deg + _truncated_normal(rng, self.turn_bias, self.turn_std, low))


def _truncated_normal(rng: np.random.Generator, mean: float, std: float, low: float = -math.inf) -> float:
    """A Gaussian draw within ``TRUNCATE_SIGMA`` std of ``mean`` and >= ``low`` (rejection; no draw at all
    when ``std`` is 0)."""
    if std == 0:
        return max(mean, low)
    for _ in range(64):
        z = float(rng.standard_normal())
        value = mean + std * z
        if abs(z) <= TRUNCATE_SIGMA and value >= low:
            return value
    return max(mean, low)  # the allowed interval is (almost) empty: its nearest point


_PARTS = (("depth", DepthNoise), ("odometry", OdometryNoise), ("actuation", ActuationNoise))


@dataclass(frozen=True)
class SensorNoise:
    """The robot's noise models under one ``name`` (what results record): depth, odometry, actuation."""

    name: str
    depth: DepthNoise = field(default_factory=DepthNoise)
    odometry: OdometryNoise = field(default_factory=OdometryNoise)
    actuation: ActuationNoise = field(default_factory=ActuationNoise)

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name:
            raise ValueError(f"SensorNoise.name must be a non-empty string, got {self.name!r}")
        for f, cls in _PARTS:
            if not isinstance(getattr(self, f), cls):
                raise ValueError(f"SensorNoise.{f} must be a {cls.__name__}, got {getattr(self, f)!r}")

    @property
    def noiseless(self) -> bool:
        return self.depth.noiseless and self.odometry.noiseless and self.actuation.noiseless

    def as_dict(self) -> dict[str, Any]:
        """The name and every parameter, as plain JSON values (what manifests and summaries record)."""
        return asdict(self)

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> SensorNoise:
        """The inverse of `as_dict`; unknown keys are errors that name them."""
        known = {"name", *(key for key, _ in _PARTS)}
        extra = set(d) - known
        if extra:
            raise ValueError(f"sensor noise: unknown keys {sorted(extra)} (known: {sorted(known)})")
        parts = {}
        for key, part in _PARTS:
            try:
                parts[key] = part(**d.get(key, {}))
            except TypeError as e:
                raise ValueError(f"sensor noise {key}: {e}") from None
        return cls(name=d.get("name", "custom"), **parts)


# Habitat Challenge 2020 PointNav's noisy actions: PyRobot's LoCoBot model, "Proportional" controller, with
# noise_multiplier 0.5. PyRobot's table lists means and *variances* (its sampler takes their square root),
# and the multiplier scales the whole draw, so std = 0.5 * sqrt(variance) and mean = 0.5 * mean.
_LOCOBOT_MULTIPLIER = 0.5
_NOISY_ACTUATION = ActuationNoise(
    forward_bias=_LOCOBOT_MULTIPLIER * 0.017,  # linear motion, along-track error: mean 0.017 m, variance 0.007
    forward_std=_LOCOBOT_MULTIPLIER * math.sqrt(0.007),
    forward_yaw_bias=math.degrees(_LOCOBOT_MULTIPLIER * 0.031),  # linear motion, yaw: mean 0.031 rad, var 0.026
    forward_yaw_std=math.degrees(_LOCOBOT_MULTIPLIER * math.sqrt(0.026)),
    turn_bias=math.degrees(_LOCOBOT_MULTIPLIER * 0.043),  # rotational motion, yaw: mean 0.043 rad, var 0.017
    turn_std=math.degrees(_LOCOBOT_MULTIPLIER * math.sqrt(0.017)),
)

# A Kinect-type (structured-light, PrimeSense) camera, the sensor Habitat's Redwood depth noise model
# imitates. Axial noise: Nguyen, Izadi & Lovell (2012) measured std 0.0012 + 0.0019 (d - 0.4)^2 m; d *
# (0.0005 + 0.0017 d) follows it within ~20 % over 0.5-8 m (1 mm at 0.5 m, 4.5 cm at 5 m, 11 cm at 8 m).
# Missing pixels: such sensors lose a percent or so of returns indoors, more with range (the density of
# returns falls with distance, Khoshelham & Elberink 2012) and many along depth edges (the projector's
# shadow); 1 % + 0.5 %/m and half of the edge pixels are round figures of that order, not measurements.
# Range: 10 m, the depth sensor's MAX_DEPTH of the Habitat Challenge 2020 PointNav configuration.
_NOISY_DEPTH = DepthNoise(
    relative_std=0.0005,
    relative_std_per_m=0.0017,
    dropout=0.01,
    dropout_per_m=0.005,
    edge_dropout=0.5,
    edge_threshold=0.1,
    max_range=10.0,
)

# Wheel odometry on a base with 0.26 m track. Systematic errors (Borenstein & Feng 1996, UMBmark): a 0.26 %
# wheel-radius mismatch reads as 0.01 rad of yaw per metre (mismatch / track); a tyre's contact patch a few
# centimetres wide leaves the effective track uncertain by a few percent (2 % on rotations); tyre wear and
# load change the mean radius by about 1 % (distances). Per move: 1 % of the distance and of the rotation,
# 0.005 rad/m of slip, smaller than the systematic part, as UMBmark finds on smooth floors.
_NOISY_ODOMETRY = OdometryNoise(
    translation=0.01,
    rotation=0.01,
    drift=0.005,
    scale=0.01,
    turn_scale=0.02,
    drift_bias=0.01,
)

SENSOR_PRESETS: dict[str, SensorNoise] = {
    "paper": SensorNoise("paper"),
    "noisy": SensorNoise("noisy", depth=_NOISY_DEPTH, odometry=_NOISY_ODOMETRY, actuation=_NOISY_ACTUATION),
}


def sensor_noise(sensors: str | SensorNoise | dict | None = None) -> SensorNoise:
    """The `SensorNoise` a preset name (``"paper"``, ``"noisy"``), a bundle, or its `SensorNoise.as_dict`
    form stands for; None is ``"paper"``."""
    if sensors is None:
        return SENSOR_PRESETS["paper"]
    if isinstance(sensors, dict):
        sensors = SensorNoise.from_dict(sensors)
    if isinstance(sensors, SensorNoise):
        preset = SENSOR_PRESETS.get(sensors.name)
        if preset is not None and preset != sensors:  # results name the preset: its name must mean its values
            raise ValueError(
                f"sensor noise named {sensors.name!r} differs from the preset of that name; give it another name"
            )
        return sensors
    if isinstance(sensors, str):
        try:
            return SENSOR_PRESETS[sensors]
        except KeyError:
            raise ValueError(
                f"unknown sensor preset {sensors!r}: known presets are {', '.join(sorted(SENSOR_PRESETS))}"
            ) from None
    raise ValueError(
        f"sensors must be a preset name ({', '.join(sorted(SENSOR_PRESETS))}) or a SensorNoise, "
        f"got {type(sensors).__name__}"
    )
