"""Distractors: props in colours near the target palette, so a colour threshold alone misfires.

Each is a cylinder, box or sphere standing on reachable floor, painted a target palette colour turned by
``hue_distance`` degrees round the hue circle (either way), with saturation and value jittered a little.
They cannot be picked, carry no reward and stand anywhere a robot can reach, at least 0.6 m from the
episode's start, goal, container, objects and each other. Part of the episode spec: a dataset lists them.
"""

from __future__ import annotations

import colorsys
import math
from dataclasses import dataclass

import numpy as np

from mjhot.episodes.errors import DatasetError
from mjhot.palette import TARGET_PALETTE

SHAPES = ("cylinder", "box", "sphere")
MIN_GAP = 0.6  # m from every other episode point
DEFAULT_HUE_DISTANCE = 20.0  # degrees: under the palette's 30-degree spacing, over a detector's usual band


@dataclass(frozen=True)
class Distractor:
    xy: tuple[float, float]
    shape: str  # "cylinder" | "box" | "sphere"
    radius: float  # m: cylinder and sphere radius, half the box side
    height: float  # m (a sphere's is its diameter)
    rgb: tuple[float, float, float]

    def to_json(self) -> dict:
        r = lambda v: round(float(v), 4)  # noqa: E731
        return {
            "xy": [r(self.xy[0]), r(self.xy[1])],
            "shape": self.shape,
            "radius": r(self.radius),
            "height": r(self.height),
            "rgb": [r(c) for c in self.rgb],
        }

    @classmethod
    def from_json(cls, rec: object, where: str) -> Distractor:
        if not isinstance(rec, dict):
            raise DatasetError(f"{where}: expected an object, got {type(rec).__name__}")
        try:
            shape = rec["shape"]
            if shape not in SHAPES:
                raise DatasetError(f"{where}: shape {shape!r} is not one of {', '.join(SHAPES)}")
            x, y = (float(v) for v in rec["xy"])
            radius, height = float(rec["radius"]), float(rec["height"])
            rgb = tuple(float(v) for v in rec["rgb"])
        except KeyError as e:
            raise DatasetError(f"{where}: missing field {e.args[0]!r}") from None
        except (TypeError, ValueError) as e:
            raise DatasetError(f"{where}: {e}") from None
        if not (math.isfinite(x) and math.isfinite(y)) or not (0 < radius <= 1 and 0 < height <= 2):
            raise DatasetError(f"{where}: needs finite xy, 0 < radius <= 1 m and 0 < height <= 2 m")
        if len(rgb) != 3 or not all(0.0 <= c <= 1.0 for c in rgb):
            raise DatasetError(f"{where}: rgb must be three numbers in [0, 1], got {rec['rgb']!r}")
        return cls((x, y), shape, radius, height, rgb)  # type: ignore[arg-type]


def near_palette_colour(
    rgb: tuple[float, float, float], hue_distance: float, rng: np.random.Generator
) -> tuple[float, float, float]:
    """``rgb`` turned ``hue_distance`` degrees either way round the hue circle, saturation and value
    jittered by up to 10 %."""
    h, s, v = colorsys.rgb_to_hsv(*rgb)
    h = (h + (1 if rng.uniform() < 0.5 else -1) * hue_distance / 360.0) % 1.0
    s = float(np.clip(s * rng.uniform(0.9, 1.1), 0.0, 1.0))
    v = float(np.clip(v * rng.uniform(0.9, 1.1), 0.0, 1.0))
    return tuple(round(c, 4) for c in colorsys.hsv_to_rgb(h, s, v))  # type: ignore[return-value]


def sample_distractors(
    house,
    taken: list[tuple[float, float]],
    n: int,
    rng: np.random.Generator,
    hue_distance: float = DEFAULT_HUE_DISTANCE,
    palette: tuple[tuple[float, float, float], ...] | None = None,
) -> tuple[Distractor, ...]:
    """``n`` distractors on reachable floor of ``house``, at least `MIN_GAP` from ``taken`` and each other."""
    if not (isinstance(n, int) and 0 <= n <= 32):
        raise ValueError(f"distractors must be an integer in 0..32, got {n!r}")
    if not 0.0 <= hue_distance <= 180.0:
        raise ValueError(f"hue_distance must be in 0..180 degrees, got {hue_distance!r}")
    if palette is None:
        palette = tuple(rgb for _, rgb in TARGET_PALETTE)
    points = [np.asarray(p, dtype=float) for p in taken]
    out: list[Distractor] = []
    for _ in range(50 * max(n, 1)):
        if len(out) == n:
            break
        xy = house.sample_reachable(rng, 1)[0]
        if any(np.hypot(*(xy - p)) < MIN_GAP for p in points):
            continue
        shape = SHAPES[int(rng.integers(len(SHAPES)))]
        radius = round(float(rng.uniform(0.08, 0.2)), 4)
        height = round(2 * radius if shape == "sphere" else float(rng.uniform(0.25, 0.7)), 4)
        base = palette[int(rng.integers(len(palette)))]
        rgb = near_palette_colour(base, hue_distance, rng)
        out.append(Distractor((round(float(xy[0]), 4), round(float(xy[1]), 4)), shape, radius, height, rgb))
        points.append(xy)
    if len(out) < n:
        raise ValueError(f"house {house.size_class}/{house.seed}: no room for {n} distractors {MIN_GAP} m apart")
    return tuple(out)
