"""The named textures and materials every house shares, and per-room palettes drawn from them.

MuJoCo's builtin textures (checker with edge marks for tiles, speckled flats for wood and carpet) keep the
house free of image files; per-room choices make rooms tell apart in RGB.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Texture:
    name: str
    builtin: str
    rgb1: tuple[float, float, float]
    rgb2: tuple[float, float, float]
    mark: str = "none"
    markrgb: tuple[float, float, float] = (0.0, 0.0, 0.0)
    random: float = 0.0
    size: int = 128


@dataclass(frozen=True)
class Material:
    name: str
    rgba: tuple[float, float, float, float] = (1.0, 1.0, 1.0, 1.0)
    texture: str | None = None
    texrepeat: tuple[float, float] = (1.0, 1.0)
    specular: float = 0.1
    shininess: float = 0.2
    emission: float = 0.0


TEXTURES: tuple[Texture, ...] = (
    Texture("wood_oak", "checker", (0.62, 0.45, 0.29), (0.58, 0.41, 0.26), "random", (0.48, 0.33, 0.2), 0.08),
    Texture("wood_walnut", "checker", (0.38, 0.25, 0.16), (0.34, 0.22, 0.14), "random", (0.27, 0.17, 0.1), 0.08),
    Texture("wood_ash", "checker", (0.78, 0.68, 0.54), (0.74, 0.64, 0.5), "random", (0.65, 0.55, 0.42), 0.06),
    Texture("tile_white", "checker", (0.88, 0.88, 0.86), (0.84, 0.84, 0.82), "edge", (0.6, 0.6, 0.6)),
    Texture("tile_slate", "checker", (0.35, 0.37, 0.4), (0.31, 0.33, 0.36), "edge", (0.2, 0.2, 0.22)),
    Texture("tile_terracotta", "checker", (0.7, 0.38, 0.25), (0.66, 0.35, 0.23), "edge", (0.85, 0.8, 0.72)),
    Texture("carpet_grey", "flat", (0.5, 0.5, 0.52), (0.5, 0.5, 0.52), "random", (0.42, 0.42, 0.44), 0.25),
    Texture("carpet_blue", "flat", (0.3, 0.36, 0.5), (0.3, 0.36, 0.5), "random", (0.24, 0.29, 0.42), 0.25),
    Texture("carpet_beige", "flat", (0.72, 0.66, 0.55), (0.72, 0.66, 0.55), "random", (0.64, 0.58, 0.48), 0.25),
    Texture("concrete", "flat", (0.6, 0.6, 0.58), (0.6, 0.6, 0.58), "random", (0.52, 0.52, 0.5), 0.15),
)

FLOOR_MATERIALS: tuple[Material, ...] = (
    Material("floor_oak", texture="wood_oak", texrepeat=(0.6, 4.0)),
    Material("floor_walnut", texture="wood_walnut", texrepeat=(0.6, 4.0)),
    Material("floor_ash", texture="wood_ash", texrepeat=(0.6, 4.0)),
    Material("floor_tile_white", texture="tile_white", texrepeat=(1.6, 1.6), specular=0.4, shininess=0.5),
    Material("floor_tile_slate", texture="tile_slate", texrepeat=(1.6, 1.6), specular=0.3),
    Material("floor_tile_terracotta", texture="tile_terracotta", texrepeat=(2.5, 2.5)),
    Material("floor_carpet_grey", texture="carpet_grey", texrepeat=(4.0, 4.0), specular=0.0),
    Material("floor_carpet_blue", texture="carpet_blue", texrepeat=(4.0, 4.0), specular=0.0),
    Material("floor_carpet_beige", texture="carpet_beige", texrepeat=(4.0, 4.0), specular=0.0),
    Material("floor_concrete", texture="concrete", texrepeat=(2.0, 2.0)),
)

# Floors each room kind draws from (indices into FLOOR_MATERIALS by name).
FLOORS_BY_KIND: dict[str, tuple[str, ...]] = {
    "living": ("floor_oak", "floor_walnut", "floor_ash", "floor_carpet_beige"),
    "bedroom": ("floor_carpet_grey", "floor_carpet_blue", "floor_carpet_beige", "floor_oak", "floor_ash"),
    "kitchen": ("floor_tile_white", "floor_tile_slate", "floor_tile_terracotta"),
    "dining": ("floor_oak", "floor_walnut", "floor_tile_terracotta"),
    "bathroom": ("floor_tile_white", "floor_tile_slate"),
    "office": ("floor_carpet_grey", "floor_carpet_blue", "floor_ash"),
    "meeting": ("floor_carpet_blue", "floor_carpet_grey", "floor_walnut"),
    "storage": ("floor_concrete",),
    "lounge": ("floor_oak", "floor_walnut", "floor_carpet_beige"),
    "lab": ("floor_tile_white", "floor_concrete"),
    "corridor": ("floor_concrete", "floor_tile_slate", "floor_ash", "floor_carpet_grey"),
}

WALL_MATERIALS: tuple[Material, ...] = tuple(
    Material(f"wall_{name}", rgba=(*rgb, 1.0), specular=0.05, shininess=0.1)
    for name, rgb in (
        ("white", (0.92, 0.91, 0.88)),
        ("cream", (0.93, 0.88, 0.76)),
        ("sage", (0.69, 0.76, 0.66)),
        ("sky", (0.7, 0.8, 0.88)),
        ("grey", (0.72, 0.73, 0.75)),
        ("peach", (0.93, 0.78, 0.68)),
        ("lavender", (0.78, 0.74, 0.86)),
        ("mint", (0.72, 0.88, 0.8)),
        ("sand", (0.84, 0.76, 0.62)),
        ("slate", (0.52, 0.57, 0.63)),
        ("rose", (0.88, 0.7, 0.72)),
        ("olive", (0.62, 0.63, 0.47)),
    )
)

FURNITURE_MATERIALS: tuple[Material, ...] = (
    Material("wood_light", texture="wood_ash", texrepeat=(2.0, 2.0)),
    Material("wood_medium", texture="wood_oak", texrepeat=(2.0, 2.0)),
    Material("wood_dark", texture="wood_walnut", texrepeat=(2.0, 2.0)),
    Material("fabric_charcoal", rgba=(0.25, 0.26, 0.28, 1.0), specular=0.0),
    Material("fabric_navy", rgba=(0.16, 0.22, 0.38, 1.0), specular=0.0),
    Material("fabric_mustard", rgba=(0.78, 0.6, 0.2, 1.0), specular=0.0),
    Material("fabric_teal", rgba=(0.15, 0.45, 0.45, 1.0), specular=0.0),
    Material("fabric_rust", rgba=(0.62, 0.3, 0.2, 1.0), specular=0.0),
    Material("fabric_oat", rgba=(0.8, 0.75, 0.66, 1.0), specular=0.0),
    Material("linen_white", rgba=(0.94, 0.94, 0.92, 1.0), specular=0.0),
    Material("metal_steel", rgba=(0.7, 0.72, 0.74, 1.0), specular=0.8, shininess=0.8),
    Material("metal_black", rgba=(0.12, 0.12, 0.13, 1.0), specular=0.5, shininess=0.6),
    Material("plastic_white", rgba=(0.9, 0.9, 0.9, 1.0), specular=0.3),
    Material("ceramic_white", rgba=(0.96, 0.96, 0.96, 1.0), specular=0.6, shininess=0.7),
    Material("screen_black", rgba=(0.03, 0.03, 0.04, 1.0), specular=0.9, shininess=0.9),
    Material("plant_green", rgba=(0.22, 0.5, 0.2, 1.0), specular=0.1),
    Material("plant_dark", rgba=(0.12, 0.35, 0.16, 1.0), specular=0.1),
    Material("pot_terracotta", rgba=(0.72, 0.4, 0.26, 1.0)),
    Material("cardboard", rgba=(0.66, 0.5, 0.33, 1.0), specular=0.0),
    Material("rug_red", rgba=(0.55, 0.18, 0.16, 1.0), specular=0.0),
    Material("rug_blue", rgba=(0.2, 0.3, 0.5, 1.0), specular=0.0),
    Material("rug_sand", rgba=(0.8, 0.7, 0.5, 1.0), specular=0.0),
    Material("book_mix", rgba=(0.5, 0.2, 0.25, 1.0)),
    Material("art_blue", rgba=(0.2, 0.4, 0.7, 1.0)),
    Material("art_orange", rgba=(0.9, 0.5, 0.2, 1.0)),
    Material("art_green", rgba=(0.3, 0.6, 0.4, 1.0)),
)

SHELL_MATERIALS: tuple[Material, ...] = (
    Material("ceiling", rgba=(0.95, 0.95, 0.94, 1.0), specular=0.0, emission=0.4),
    Material("lamp", rgba=(1.0, 0.97, 0.88, 1.0), emission=1.0),
    Material("exterior", rgba=(0.55, 0.55, 0.56, 1.0)),
    Material("trim", rgba=(0.95, 0.95, 0.93, 1.0), specular=0.2),
)

ALL_MATERIALS: tuple[Material, ...] = FLOOR_MATERIALS + WALL_MATERIALS + FURNITURE_MATERIALS + SHELL_MATERIALS
MATERIAL_NAMES = frozenset(m.name for m in ALL_MATERIALS)

FABRICS = ("fabric_charcoal", "fabric_navy", "fabric_mustard", "fabric_teal", "fabric_rust", "fabric_oat")
WOODS = ("wood_light", "wood_medium", "wood_dark")
RUGS = ("rug_red", "rug_blue", "rug_sand")
ART = ("art_blue", "art_orange", "art_green")


def room_palette(kind: str, rng: np.random.Generator) -> tuple[str, str]:
    """(floor material, wall material) for a room of ``kind``."""
    floors = FLOORS_BY_KIND.get(kind, FLOORS_BY_KIND["office"])
    floor = floors[int(rng.integers(len(floors)))]
    wall = WALL_MATERIALS[int(rng.integers(len(WALL_MATERIALS)))].name
    return floor, wall
