"""How a house looks: the ``"flat"`` materials every house shares, or ``"realistic"`` per-room surfaces and
light.

``"realistic"`` changes nothing a robot can touch (geometry, occupancy, the grid and the episodes are the
same); it changes the MJCF's textures and materials:

- walls: per room, paint with a fine mottle or a striped wallpaper; floors keep their wood, tile and carpet
  textures; fabrics get a weave, metals a brushed gradient;
- light: each room has its own lamp colour (a colour temperature between warm 2700 K and cool 6500 K) and
  brightness, applied to every surface of the room (walls take the room on their low side), so the same
  paint reads differently from room to room; the props carry the light of the room they stand in
  (`room_light_at`), and lose the glow the flat look gives them.

All of it comes from the house seed (its own random stream), so a seed gives the same images everywhere.
MuJoCo multiplies a material's texture by its rgba, so the room light is a per-room copy of each material
with the rgba scaled; there are no extra light sources, whose number a renderer limits and whose cost a CPU
renderer pays per pixel.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING

import numpy as np

from mjhot.house.materials import ALL_MATERIALS, TEXTURES, Material, Texture

if TYPE_CHECKING:
    from mjhot.house.house import House

FLAT, REALISTIC = "flat", "realistic"
VISUALS = (FLAT, REALISTIC)
# The look every environment gets unless told otherwise: the benchmark's. "flat" is kept for speed and for tests
# that need the glow-painted props of the paper-era world.
DEFAULT_VISUALS = REALISTIC
_APPEARANCE_STREAM = 0xA9_9EA7  # the house rng stream of the look (independent of layout and furniture)
TEMPERATURE_K = (2700.0, 6500.0)
BRIGHTNESS = (0.72, 1.08)


def check_visuals(visuals: str) -> str:
    if visuals not in VISUALS:
        raise ValueError(f"unknown visuals {visuals!r}: use one of {', '.join(map(repr, VISUALS))}")
    return visuals


def kelvin_rgb(kelvin: float) -> np.ndarray:
    """The colour of a black body at ``kelvin`` (1000-40000 K) as RGB in [0, 1], white-balanced so 6500 K
    is neutral (Tanner Helland's fit to Mitchell Charity's table)."""

    def raw(k: float) -> np.ndarray:
        t = k / 100.0
        r = 255.0 if t <= 66 else 329.698727446 * (t - 60) ** -0.1332047592
        g = 99.4708025861 * math.log(t) - 161.1195681661 if t <= 66 else 288.1221695283 * (t - 60) ** -0.0755148492
        b = 255.0 if t >= 66 else (0.0 if t <= 19 else 138.5177312231 * math.log(t - 10) - 305.0447927307)
        return np.clip(np.array([r, g, b]) / 255.0, 0.0, 1.0)

    if not 1000 <= kelvin <= 40000:
        raise ValueError(f"colour temperature must be in 1000..40000 K, got {kelvin!r}")
    return np.clip(raw(kelvin) / raw(6500.0), 0.0, 1.0)


@dataclass(frozen=True)
class RoomLight:
    kelvin: float
    brightness: float

    @property
    def rgb(self) -> np.ndarray:
        """What the light multiplies surface colours by: half the black body's tint (a camera's white
        balance takes out the rest), times the brightness."""
        tint = 1.0 - 0.5 * (1.0 - kelvin_rgb(self.kelvin))
        return np.clip(tint * self.brightness, 0.0, 1.2)


def room_lights(house: House) -> list[RoomLight]:
    """One light per room, from the house seed."""
    rng = np.random.default_rng([house.seed, _APPEARANCE_STREAM])
    out = []
    for _ in house.plan.rooms:
        kelvin = float(rng.uniform(*TEMPERATURE_K))
        out.append(RoomLight(round(kelvin), round(float(rng.uniform(*BRIGHTNESS)), 3)))
    return out


def room_light_at(house: House, lights: list[RoomLight], x: float, y: float) -> np.ndarray:
    """The light colour of the room holding (x, y) (neutral outside every room)."""
    room = house.room_at(x, y)
    return lights[room.index].rgb if room is not None else np.ones(3)


# Extra textures of the realistic look.
REALISTIC_TEXTURES: tuple[Texture, ...] = (
    Texture("paint_mottle", "flat", (1.0, 1.0, 1.0), (1.0, 1.0, 1.0), "random", (0.9, 0.9, 0.9), 0.12, 256),
    Texture("wallpaper_stripe", "checker", (1.0, 1.0, 1.0), (0.84, 0.84, 0.84), "none", size=256),
    Texture("wallpaper_damask", "checker", (1.0, 1.0, 1.0), (0.9, 0.9, 0.9), "cross", (0.78, 0.78, 0.78), size=256),
    Texture("fabric_weave", "checker", (1.0, 1.0, 1.0), (0.86, 0.86, 0.86), "random", (0.75, 0.75, 0.75), 0.2, 64),
    Texture("metal_brushed", "gradient", (1.0, 1.0, 1.0), (0.72, 0.72, 0.74), "random", (0.85, 0.85, 0.85), 0.3, 128),
)
_WALL_FINISHES = (("paint_mottle", (3.0, 3.0)), ("wallpaper_stripe", (8.0, 8.0)), ("wallpaper_damask", (5.0, 5.0)))


def _family_texture(m: Material) -> tuple[str | None, tuple[float, float]]:
    if m.name.startswith("fabric_") or m.name.startswith("rug_"):
        return "fabric_weave", (8.0, 8.0)
    if m.name.startswith("metal_"):
        return "metal_brushed", (1.0, 1.0)
    return m.texture, m.texrepeat


@dataclass(frozen=True)
class Look:
    """What the emitter writes for a house: the textures, the materials, and each solid's material name."""

    textures: tuple[Texture, ...]
    materials: tuple[Material, ...]
    solid_materials: tuple[str, ...]
    lights: tuple[RoomLight, ...] = ()


def house_look(house: House, visuals: str = FLAT) -> Look:
    """The textures and materials of ``house`` under ``visuals`` (see the module docstring)."""
    check_visuals(visuals)
    if visuals == FLAT:
        return Look(TEXTURES, ALL_MATERIALS, tuple(s.material for s in house.solids))
    lights = room_lights(house)
    rng = np.random.default_rng([house.seed, _APPEARANCE_STREAM, 1])
    finishes = [_WALL_FINISHES[int(rng.integers(len(_WALL_FINISHES)))] for _ in house.plan.rooms]
    base = {m.name: m for m in ALL_MATERIALS}
    made: dict[str, Material] = {}
    names: list[str] = []
    for s in house.solids:
        room = house.room_at(s.pos[0], s.pos[1]) if s.label not in ("ceiling", "corner") else None
        m = base[s.material]
        if room is None:
            names.append(m.name)
            made.setdefault(m.name, m)
            continue
        name = f"{m.name}.r{room.index}"
        if name not in made:
            light = lights[room.index].rgb
            if m.name.startswith("wall_"):
                texture, repeat = finishes[room.index]
            else:
                texture, repeat = _family_texture(m)
            rgba = (*np.clip(np.asarray(m.rgba[:3]) * light, 0.0, 1.0).round(4), m.rgba[3])
            made[name] = replace(m, name=name, rgba=tuple(float(v) for v in rgba), texture=texture, texrepeat=repeat)
        names.append(name)
    return Look(TEXTURES + REALISTIC_TEXTURES, tuple(made.values()), tuple(names), tuple(lights))
