"""Furniture: a catalogue of pieces built from boxes, cylinders and trimesh meshes, and their placement in
rooms (against walls most of the time, never in front of a door, never cutting a room in two)."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import cv2
import numpy as np

from mjhot.house.floorplan import Door, Room
from mjhot.house.materials import ART, FABRICS, RUGS, WOODS
from mjhot.house.meshes import MeshLibrary
from mjhot.house.solids import GROUP_SOLID, GROUP_VISUAL, MeshAsset, Solid

Rng = np.random.Generator


@dataclass(frozen=True)
class Part:
    """A solid in the local frame of a piece: origin at the footprint centre on the floor, back along +y."""

    kind: str
    pos: tuple[float, float, float]
    size: tuple[float, ...]
    material: str
    yaw: float = 0.0
    mesh: MeshAsset | None = None
    collide: bool = True


def _box(cx: float, cy: float, z0: float, sx: float, sy: float, sz: float, mat: str, collide: bool = True) -> Part:
    return Part("box", (cx, cy, z0 + sz / 2), (sx / 2, sy / 2, sz / 2), mat, collide=collide)


def _cyl(cx: float, cy: float, z0: float, r: float, h: float, mat: str, collide: bool = True) -> Part:
    return Part("cylinder", (cx, cy, z0 + h / 2), (r, h / 2), mat, collide=collide)


def _mesh(asset: MeshAsset, cx: float, cy: float, z0: float, mat: str, collide: bool = True) -> Part:
    return Part("mesh", (cx, cy, z0), (), mat, mesh=asset, collide=collide)


def _pick(options: tuple[str, ...], rng: Rng) -> str:
    return options[int(rng.integers(len(options)))]


# ------------------------------------------------------------------------------------------------------
# The catalogue. Each builder gets the drawn footprint (w along x, d along y) and returns its parts.

Builder = Callable[[float, float, Rng, MeshLibrary], list[Part]]


def _sofa(w: float, d: float, rng: Rng, lib: MeshLibrary) -> list[Part]:
    fab = _pick(FABRICS, rng)
    arm = 0.2
    return [
        _mesh(lib.rounded_box(w - 2 * arm, d - 0.2, 0.44), 0.0, -0.1, 0.0, fab),
        _mesh(lib.rounded_box(w, 0.22, 0.82), 0.0, d / 2 - 0.11, 0.0, fab),
        _mesh(lib.rounded_box(arm, d, 0.62), -w / 2 + arm / 2, 0.0, 0.0, fab),
        _mesh(lib.rounded_box(arm, d, 0.62), w / 2 - arm / 2, 0.0, 0.0, fab),
    ]


def _table(w: float, d: float, height: float, mat: str, leg: float = 0.03) -> list[Part]:
    inset = 0.06
    parts = [_box(0.0, 0.0, height - 0.04, w, d, 0.04, mat)]
    for sx in (-1, 1):
        for sy in (-1, 1):
            parts.append(_cyl(sx * (w / 2 - inset), sy * (d / 2 - inset), 0.0, leg, height - 0.04, mat))
    return parts


def _chair(cx: float, cy: float, facing: float, mat: str, seat: float = 0.44) -> list[Part]:
    """A chair whose back lies on the side opposite ``facing`` (+1: it faces +y)."""
    back_y = cy - facing * (seat / 2 - 0.03)
    return [
        _box(cx, cy, 0.42, seat, seat, 0.05, mat),
        _box(cx, back_y, 0.47, seat, 0.05, 0.45, mat),
        _cyl(cx, cy, 0.0, 0.03, 0.42, "metal_black"),
        _cyl(cx, cy, 0.0, 0.2, 0.03, "metal_black"),
    ]


def _coffee_table(w: float, d: float, rng: Rng, lib: MeshLibrary) -> list[Part]:
    return _table(w, d, 0.42, _pick(WOODS, rng), leg=0.025)


def _tv_stand(w: float, d: float, rng: Rng, lib: MeshLibrary) -> list[Part]:
    tv_w = min(w - 0.2, 1.3)
    return [
        _box(0.0, 0.0, 0.0, w, d, 0.5, _pick(WOODS, rng)),
        _box(0.0, 0.05, 0.5, 0.3, 0.2, 0.04, "metal_black"),
        _box(0.0, 0.05, 0.54, tv_w, 0.05, tv_w * 0.56, "screen_black"),
    ]


def _bookshelf(w: float, d: float, rng: Rng, lib: MeshLibrary) -> list[Part]:
    height = float(rng.uniform(1.4, 2.0))
    wood = _pick(WOODS, rng)
    parts = [_box(0.0, 0.04, 0.0, w, d - 0.08, height, wood)]
    # Book rows sit proud of the carcass front, inside the footprint.
    for z in np.arange(0.3, height - 0.2, 0.38):
        parts.append(_box(0.0, -d / 2 + 0.06, float(z), w - 0.1, 0.08, 0.26, "book_mix", collide=False))
    return parts


def _plant(w: float, d: float, rng: Rng, lib: MeshLibrary) -> list[Part]:
    r = min(w, d) / 2
    pot_h = float(rng.uniform(0.3, 0.45))
    leaf_r = r * float(rng.uniform(0.9, 1.0))
    leaf = _pick(("plant_green", "plant_dark"), rng)
    return [
        _mesh(lib.frustum(r * 0.55, r * 0.7, pot_h), 0.0, 0.0, 0.0, "pot_terracotta"),
        _mesh(lib.blob(leaf_r, float(rng.uniform(1.1, 1.6))), 0.0, 0.0, pot_h + leaf_r, leaf),
    ]


def _floor_lamp(w: float, d: float, rng: Rng, lib: MeshLibrary) -> list[Part]:
    return [
        _cyl(0.0, 0.0, 0.0, w / 2, 0.03, "metal_black"),
        _cyl(0.0, 0.0, 0.03, 0.015, 1.4, "metal_black"),
        _mesh(lib.frustum(0.22, 0.14, 0.26), 0.0, 0.0, 1.35, "linen_white", collide=False),
    ]


def _bed(w: float, d: float, rng: Rng, lib: MeshLibrary) -> list[Part]:
    wood = _pick(WOODS, rng)
    parts = [
        _box(0.0, -0.04, 0.0, w, d - 0.08, 0.38, wood),
        _mesh(lib.rounded_box(w - 0.08, d - 0.2, 0.2, 0.06), 0.0, -0.06, 0.38, "linen_white"),
        _box(0.0, d / 2 - 0.04, 0.0, w, 0.08, 1.05, wood),
        _mesh(lib.rounded_box(w - 0.1, d * 0.6, 0.08, 0.03), 0.0, -d * 0.15, 0.58, _pick(FABRICS, rng)),
    ]
    for sx in (-1, 1) if w > 1.2 else (0,):
        parts.append(_mesh(lib.rounded_box(0.55, 0.35, 0.14, 0.06), sx * w / 4, d / 2 - 0.3, 0.58, "linen_white"))
    return parts


def _cabinet(w: float, d: float, rng: Rng, lib: MeshLibrary, height: float, mat: str | None = None) -> list[Part]:
    mat = mat or _pick(WOODS, rng)
    return [
        _box(0.0, 0.0, 0.0, w, d, height, mat),
        _box(0.0, -d / 2 - 0.005, height * 0.55, min(0.3, w * 0.4), 0.01, 0.03, "metal_steel", collide=False),
    ]


def _nightstand(w: float, d: float, rng: Rng, lib: MeshLibrary) -> list[Part]:
    return _cabinet(w, d, rng, lib, 0.55)


def _wardrobe(w: float, d: float, rng: Rng, lib: MeshLibrary) -> list[Part]:
    return _cabinet(w, d, rng, lib, float(rng.uniform(1.9, 2.2)))


def _sideboard(w: float, d: float, rng: Rng, lib: MeshLibrary) -> list[Part]:
    return _cabinet(w, d, rng, lib, 0.8)


def _filing_cabinet(w: float, d: float, rng: Rng, lib: MeshLibrary) -> list[Part]:
    return _cabinet(w, d, rng, lib, 1.3, _pick(("metal_steel", "plastic_white", "metal_black"), rng))


def _desk_chair(w: float, d: float, rng: Rng, lib: MeshLibrary) -> list[Part]:
    wood = _pick(WOODS, rng)
    desk_d = 0.6
    y_desk = d / 2 - desk_d / 2
    parts = [
        _box(0.0, y_desk, 0.72, w, desk_d, 0.04, wood),
        _box(-w / 2 + 0.03, y_desk, 0.0, 0.05, desk_d, 0.72, wood),
        _box(w / 2 - 0.03, y_desk, 0.0, 0.05, desk_d, 0.72, wood),
    ]
    if rng.uniform() < 0.6:
        parts.append(_box(0.0, y_desk + 0.15, 0.76, 0.55, 0.04, 0.35, "screen_black"))
    parts += _chair(0.0, y_desk - desk_d / 2 - 0.12, +1, _pick(FABRICS, rng))
    return parts


def _dining_set(w: float, d: float, rng: Rng, lib: MeshLibrary) -> list[Part]:
    wood = _pick(WOODS, rng)
    tw, td = w, d - 1.0
    parts = _table(tw, td, 0.75, wood)
    n = max(1, int((tw - 0.2) // 0.6))
    chair_mat = _pick(FABRICS + WOODS, rng)
    for i in range(n):
        cx = -tw / 2 + (i + 0.5) * tw / n
        parts += _chair(cx, -td / 2 - 0.22, +1, chair_mat)
        parts += _chair(cx, td / 2 + 0.22, -1, chair_mat)
    return parts


def _counter(w: float, d: float, rng: Rng, lib: MeshLibrary) -> list[Part]:
    body = _pick(("plastic_white", "wood_light", "wood_dark", "metal_steel"), rng)
    parts = [
        _box(0.0, 0.0, 0.0, w, d, 0.88, body),
        _box(
            0.0,
            0.0,
            0.88,
            w + 0.02,
            d + 0.02,
            0.04,
            _pick(("metal_black", "ceramic_white", "wood_medium"), rng),
        ),
    ]
    if w > 1.4:
        parts.append(_box(w / 4, -0.02, 0.92, 0.5, 0.38, 0.01, "metal_steel", collide=False))
    return parts


def _fridge(w: float, d: float, rng: Rng, lib: MeshLibrary) -> list[Part]:
    return _cabinet(w, d, rng, lib, 1.8, _pick(("metal_steel", "plastic_white"), rng))


def _stove(w: float, d: float, rng: Rng, lib: MeshLibrary) -> list[Part]:
    return [_box(0.0, 0.0, 0.0, w, d, 0.88, "metal_steel"), _box(0.0, 0.0, 0.88, w, d, 0.03, "metal_black")]


def _bathtub(w: float, d: float, rng: Rng, lib: MeshLibrary) -> list[Part]:
    return [
        _mesh(lib.rounded_box(w, d, 0.56, 0.08), 0.0, 0.0, 0.0, "ceramic_white"),
        _box(0.0, 0.0, 0.555, w - 0.2, d - 0.2, 0.01, "metal_steel", collide=False),
    ]


def _toilet(w: float, d: float, rng: Rng, lib: MeshLibrary) -> list[Part]:
    return [
        _mesh(lib.frustum(0.16, 0.2, 0.4, squash=1.35), 0.0, -0.06, 0.0, "ceramic_white"),
        _box(0.0, d / 2 - 0.09, 0.0, w, 0.18, 0.8, "ceramic_white"),
    ]


def _sink_cabinet(w: float, d: float, rng: Rng, lib: MeshLibrary) -> list[Part]:
    return [
        _box(0.0, 0.0, 0.0, w, d, 0.8, _pick((*WOODS, "plastic_white"), rng)),
        _mesh(lib.frustum(0.16, 0.2, 0.08), 0.0, -0.04, 0.8, "ceramic_white", collide=False),
        _box(0.0, d / 2 - 0.01, 1.1, w * 0.8, 0.02, 0.6, "metal_steel", collide=False),
    ]


def _meeting_set(w: float, d: float, rng: Rng, lib: MeshLibrary) -> list[Part]:
    return _dining_set(w, d, rng, lib)


def _shelf_unit(w: float, d: float, rng: Rng, lib: MeshLibrary) -> list[Part]:
    parts = [_box(0.0, 0.0, 0.0, w, d, 2.0, "metal_steel")]
    for z in (0.1, 0.8, 1.5):
        if rng.uniform() < 0.8:
            parts.append(_box(0.0, -0.02, z, w * 0.8, d * 0.8 + 0.03, 0.3, "cardboard", collide=False))
    return parts


def _lab_bench(w: float, d: float, rng: Rng, lib: MeshLibrary) -> list[Part]:
    return [
        _box(0.0, 0.0, 0.0, w, d, 0.9, _pick(("plastic_white", "metal_steel"), rng)),
        _box(0.0, 0.0, 0.9, w, d, 0.03, "metal_black"),
    ]


def _stool(w: float, d: float, rng: Rng, lib: MeshLibrary) -> list[Part]:
    return [
        _cyl(0.0, 0.0, 0.0, w / 2 * 0.8, 0.02, "metal_black"),
        _cyl(0.0, 0.0, 0.02, 0.03, 0.6, "metal_steel"),
        _cyl(0.0, 0.0, 0.62, w / 2, 0.05, _pick(FABRICS, rng)),
    ]


def _bench(w: float, d: float, rng: Rng, lib: MeshLibrary) -> list[Part]:
    return _table(w, d, 0.45, _pick(WOODS, rng), leg=0.03)


def _water_cooler(w: float, d: float, rng: Rng, lib: MeshLibrary) -> list[Part]:
    return [
        _box(0.0, 0.0, 0.0, w, d, 1.0, "plastic_white"),
        _cyl(0.0, 0.0, 1.0, w * 0.4, 0.45, "art_blue", collide=False),
    ]


def _clutter(w: float, d: float, rng: Rng, lib: MeshLibrary) -> list[Part]:
    choice = int(rng.integers(4))
    if choice == 0:
        h = float(rng.uniform(0.25, 0.6))
        return [_box(0.0, 0.0, 0.0, w, d, h, "cardboard")]
    if choice == 1:
        return [
            _cyl(
                0.0,
                0.0,
                0.0,
                min(w, d) / 2,
                float(rng.uniform(0.3, 0.55)),
                _pick(("metal_steel", "plastic_white", "metal_black"), rng),
            )
        ]
    if choice == 2:
        return [_mesh(lib.frustum(min(w, d) / 2 * 0.8, min(w, d) / 2, 0.45), 0.0, 0.0, 0.0, _pick(FABRICS, rng))]
    return _stool(w, d, rng, lib)


@dataclass(frozen=True)
class Item:
    name: str
    width: tuple[float, float]
    depth: tuple[float, float]
    wall: float  # probability of standing against a wall
    build: Builder


CATALOG: dict[str, Item] = {
    it.name: it
    for it in (
        Item("sofa", (1.7, 2.3), (0.85, 0.95), 0.8, _sofa),
        Item("armchair", (0.8, 0.9), (0.8, 0.9), 0.5, _sofa),
        Item("coffee_table", (0.9, 1.2), (0.5, 0.65), 0.0, _coffee_table),
        Item("tv_stand", (1.2, 1.8), (0.4, 0.5), 1.0, _tv_stand),
        Item("bookshelf", (0.7, 1.2), (0.32, 0.4), 1.0, _bookshelf),
        Item("plant", (0.4, 0.6), (0.4, 0.6), 0.7, _plant),
        Item("floor_lamp", (0.3, 0.35), (0.3, 0.35), 0.8, _floor_lamp),
        Item("bed", (1.4, 1.8), (2.0, 2.1), 1.0, _bed),
        Item("single_bed", (0.9, 1.0), (1.95, 2.05), 1.0, _bed),
        Item("nightstand", (0.4, 0.5), (0.38, 0.45), 1.0, _nightstand),
        Item("wardrobe", (1.0, 1.6), (0.55, 0.62), 1.0, _wardrobe),
        Item("desk_chair", (1.0, 1.5), (1.15, 1.25), 1.0, _desk_chair),
        Item("dining_set", (1.2, 2.0), (1.8, 2.0), 0.0, _dining_set),
        Item("sideboard", (1.2, 1.8), (0.42, 0.5), 1.0, _sideboard),
        Item("counter", (1.2, 2.6), (0.6, 0.62), 1.0, _counter),
        Item("fridge", (0.65, 0.75), (0.65, 0.72), 1.0, _fridge),
        Item("stove", (0.6, 0.6), (0.6, 0.62), 1.0, _stove),
        Item("bathtub", (1.5, 1.7), (0.7, 0.8), 1.0, _bathtub),
        Item("toilet", (0.4, 0.42), (0.68, 0.72), 1.0, _toilet),
        Item("sink_cabinet", (0.6, 0.9), (0.45, 0.5), 1.0, _sink_cabinet),
        Item("filing_cabinet", (0.45, 0.9), (0.5, 0.6), 1.0, _filing_cabinet),
        Item("meeting_set", (1.8, 2.8), (2.0, 2.2), 0.0, _meeting_set),
        Item("shelf_unit", (0.9, 1.4), (0.45, 0.55), 1.0, _shelf_unit),
        Item("lab_bench", (1.6, 2.6), (0.7, 0.8), 1.0, _lab_bench),
        Item("stool", (0.35, 0.4), (0.35, 0.4), 0.2, _stool),
        Item("bench", (1.0, 1.6), (0.38, 0.45), 1.0, _bench),
        Item("water_cooler", (0.35, 0.4), (0.35, 0.4), 1.0, _water_cooler),
        Item("clutter", (0.3, 0.5), (0.3, 0.5), 0.5, _clutter),
    )
}

# Room kind -> (item, probability, most copies); items are tried in this order, big ones first.
ROOM_FURNITURE: dict[str, tuple[tuple[str, float, int], ...]] = {
    "living": (
        ("sofa", 1.0, 1),
        ("tv_stand", 0.8, 1),
        ("armchair", 0.7, 2),
        ("coffee_table", 0.8, 1),
        ("bookshelf", 0.5, 1),
        ("plant", 0.8, 2),
        ("floor_lamp", 0.5, 1),
        ("clutter", 0.4, 2),
    ),
    "bedroom": (
        ("bed", 0.7, 1),
        ("single_bed", 0.3, 1),
        ("wardrobe", 0.8, 1),
        ("nightstand", 0.8, 2),
        ("desk_chair", 0.4, 1),
        ("plant", 0.3, 1),
        ("clutter", 0.5, 2),
    ),
    "kitchen": (
        ("counter", 1.0, 2),
        ("fridge", 0.9, 1),
        ("stove", 0.7, 1),
        ("dining_set", 0.5, 1),
        ("clutter", 0.6, 1),
        ("plant", 0.2, 1),
    ),
    "dining": (("dining_set", 1.0, 1), ("sideboard", 0.6, 1), ("plant", 0.6, 2), ("clutter", 0.3, 1)),
    "bathroom": (("bathtub", 0.6, 1), ("toilet", 1.0, 1), ("sink_cabinet", 1.0, 1), ("clutter", 0.4, 1)),
    "office": (
        ("desk_chair", 1.0, 3),
        ("filing_cabinet", 0.6, 2),
        ("bookshelf", 0.5, 1),
        ("plant", 0.6, 1),
        ("clutter", 0.4, 2),
    ),
    "meeting": (("meeting_set", 1.0, 1), ("sideboard", 0.4, 1), ("plant", 0.6, 2)),
    "storage": (("shelf_unit", 1.0, 4), ("clutter", 1.0, 4)),
    "lounge": (
        ("sofa", 0.9, 2),
        ("armchair", 0.8, 3),
        ("coffee_table", 0.7, 1),
        ("plant", 1.0, 3),
        ("water_cooler", 0.5, 1),
        ("bookshelf", 0.4, 1),
    ),
    "lab": (("lab_bench", 1.0, 3), ("stool", 0.8, 3), ("shelf_unit", 0.5, 1), ("clutter", 0.5, 2)),
    "corridor": (("plant", 0.7, 3), ("bench", 0.5, 2), ("water_cooler", 0.3, 1)),
}

CORRIDOR_MAX_DEPTH = 0.5  # corridors only get shallow pieces along their walls


# ------------------------------------------------------------------------------------------------------
# Placement

CELL = 0.1  # resolution of the per-room placement mask (m)
GAP = 0.04  # between a piece and the wall behind it (m)


@dataclass
class _RoomMask:
    """Room interior at CELL resolution: what is taken, and where doors must stay clear."""

    interior: tuple[float, float, float, float]
    taken: np.ndarray
    reserved: np.ndarray
    door_points: list[tuple[int, int]]

    def cells_of(self, poly: np.ndarray) -> np.ndarray:
        x0, y0 = self.interior[0], self.interior[1]
        pix = np.round(((poly - np.array([x0, y0])) / CELL) * 16).astype(np.int32)  # 4 fractional bits
        mask = np.zeros_like(self.taken)
        cv2.fillConvexPoly(mask, pix, 1, lineType=cv2.LINE_8, shift=4)
        return mask.astype(bool)


def _room_mask(room: Room, doors: list[Door], half_wall: float) -> _RoomMask:
    r = room.rect
    x0, y0, x1, y1 = r.x0 + half_wall, r.y0 + half_wall, r.x1 - half_wall, r.y1 - half_wall
    cols, rows = int(round((x1 - x0) / CELL)), int(round((y1 - y0) / CELL))
    taken = np.zeros((rows, cols), np.uint8)
    reserved = np.zeros((rows, cols), bool)
    points = []
    for door in doors:
        lo, hi = door.span[0] - 0.2, door.span[1] + 0.2
        depth = 1.1
        if door.axis == "x":  # wall along x at y = line: the zone reaches into the room along y
            inward = 1.0 if abs(door.line - r.y0) < 1e-6 else -1.0
            ys = sorted((door.line, door.line + inward * (half_wall + depth)))
            zone = (lo, ys[0], hi, ys[1])
            probe = ((door.span[0] + door.span[1]) / 2, door.line + inward * (half_wall + 0.45))
        else:
            inward = 1.0 if abs(door.line - r.x0) < 1e-6 else -1.0
            xs = sorted((door.line, door.line + inward * (half_wall + depth)))
            zone = (xs[0], lo, xs[1], hi)
            probe = (door.line + inward * (half_wall + 0.45), (door.span[0] + door.span[1]) / 2)
        c0 = max(int(np.floor((zone[0] - x0) / CELL)), 0)
        c1 = min(int(np.ceil((zone[2] - x0) / CELL)), cols)
        r0 = max(int(np.floor((zone[1] - y0) / CELL)), 0)
        r1 = min(int(np.ceil((zone[3] - y0) / CELL)), rows)
        reserved[r0:r1, c0:c1] = True
        pc = min(max(int((probe[0] - x0) / CELL), 0), cols - 1)
        pr = min(max(int((probe[1] - y0) / CELL), 0), rows - 1)
        points.append((pr, pc))
    return _RoomMask((x0, y0, x1, y1), taken, reserved, points)


def _keeps_room_connected(mask: _RoomMask, candidate: np.ndarray, clearance: float) -> bool:
    """With ``candidate`` added, every door still reaches the others and most of the floor stays reachable."""
    taken = mask.taken | candidate.astype(np.uint8)
    padded = np.pad(taken, 1, constant_values=1)  # the room's walls
    for pr, pc in mask.door_points:  # doors are openings in those walls
        padded[pr + 1, pc + 1] = 0
    dist = cv2.distanceTransform((1 - padded).astype(np.uint8), cv2.DIST_L2, cv2.DIST_MASK_PRECISE)
    free = dist * CELL > clearance
    for pr, pc in mask.door_points:
        free[pr + 1, pc + 1] = True
    n, labels = cv2.connectedComponents(free.astype(np.uint8), connectivity=8)
    if n <= 1:
        return False
    door_labels = {int(labels[pr + 1, pc + 1]) for pr, pc in mask.door_points}
    if 0 in door_labels or len(door_labels) > 1:
        return False
    main = door_labels.pop() if mask.door_points else int(np.bincount(labels[labels > 0]).argmax())
    return (labels == main).sum() >= 0.8 * free.sum()


def _local_to_world(parts: list[Part], x: float, y: float, yaw: float, label: str) -> list[Solid]:
    c, s = np.cos(yaw), np.sin(yaw)
    out = []
    for p in parts:
        px, py, pz = p.pos
        out.append(
            Solid(
                kind=p.kind,
                pos=(round(x + c * px - s * py, 4), round(y + s * px + c * py, 4), round(pz, 4)),
                size=tuple(round(v, 4) for v in p.size),
                material=p.material,
                yaw=round(float(yaw + p.yaw), 6),
                mesh=p.mesh,
                collide=p.collide,
                group=GROUP_SOLID if p.collide else GROUP_VISUAL,
                label=label,
            )
        )
    return out


def _footprint(x: float, y: float, yaw: float, w: float, d: float) -> np.ndarray:
    c, s = np.cos(yaw), np.sin(yaw)
    local = np.array([[-w / 2, -d / 2], [w / 2, -d / 2], [w / 2, d / 2], [-w / 2, d / 2]])
    return local @ np.array([[c, -s], [s, c]]).T + np.array([x, y])


def furnish_room(
    room: Room,
    doors: list[Door],
    rng: Rng,
    lib: MeshLibrary,
    half_wall: float,
    robot_radius: float,
) -> list[Solid]:
    """Place the room kind's pieces; a piece that cannot be placed after a few tries is left out."""
    mask = _room_mask(room, doors, half_wall)
    x0, y0, x1, y1 = mask.interior
    solids: list[Solid] = []
    clearance = robot_radius + 0.06
    corridor = room.kind == "corridor"
    for name, prob, most in ROOM_FURNITURE.get(room.kind, ()):
        item = CATALOG[name]
        copies = 1 + int(rng.integers(most)) if most > 1 else 1
        scale = 1 if not corridor else max(1, int(max(x1 - x0, y1 - y0) // 8))
        for _ in range(copies * scale):
            if rng.uniform() >= prob:
                continue
            w = float(rng.uniform(*item.width))
            d = float(rng.uniform(*item.depth))
            if corridor and d > CORRIDOR_MAX_DEPTH:
                continue
            for _attempt in range(10):
                if item.wall > 0 and (corridor or rng.uniform() < item.wall):
                    side = int(rng.integers(4))
                    along = (x0, x1) if side in (0, 2) else (y0, y1)
                    if along[1] - along[0] < w + 0.01 or (y1 - y0 if side in (0, 2) else x1 - x0) < d + GAP:
                        continue
                    t = float(rng.uniform(along[0] + w / 2, along[1] - w / 2))
                    # yaw turns the piece's back (+y local) to face the wall on that side.
                    if side == 0:  # wall at y1
                        yaw, x, y = 0.0, t, y1 - GAP - d / 2
                    elif side == 1:  # wall at x0
                        yaw, x, y = np.pi / 2, x0 + GAP + d / 2, t
                    elif side == 2:  # wall at y0
                        yaw, x, y = np.pi, t, y0 + GAP + d / 2
                    else:  # wall at x1
                        yaw, x, y = -np.pi / 2, x1 - GAP - d / 2, t
                else:
                    if corridor:
                        break
                    yaw = float(rng.integers(4)) * np.pi / 2 + float(rng.normal(0.0, 0.08))
                    x, y = rng.uniform(x0, x1), rng.uniform(y0, y1)
                x, y = float(x), float(y)
                poly = _footprint(x, y, yaw, w, d)
                if poly[:, 0].min() < x0 or poly[:, 0].max() > x1 or poly[:, 1].min() < y0 or poly[:, 1].max() > y1:
                    continue
                cells = mask.cells_of(_footprint(x, y, yaw, w + 0.1, d + 0.1))
                if (cells & (mask.taken.astype(bool) | mask.reserved)).any():
                    continue
                if not _keeps_room_connected(mask, cells, clearance):
                    continue
                mask.taken |= cells.astype(np.uint8)
                solids += _local_to_world(item.build(w, d, rng, lib), x, y, yaw, name)
                break
    solids += _decor(room, doors, mask, rng)
    return solids


def _decor(room: Room, doors: list[Door], mask: _RoomMask, rng: Rng) -> list[Solid]:
    """A rug on the floor and a picture on a wall: visual only, the robot drives over and under them."""
    out: list[Solid] = []
    x0, y0, x1, y1 = mask.interior
    if room.kind in ("living", "bedroom", "lounge", "dining") and rng.uniform() < 0.6:
        w, d = min(2.4, (x1 - x0) * 0.6), min(1.7, (y1 - y0) * 0.5)
        cx, cy = (x0 + x1) / 2 + rng.uniform(-0.3, 0.3), (y0 + y1) / 2 + rng.uniform(-0.3, 0.3)
        out.append(
            Solid(
                "box",
                (round(cx, 4), round(cy, 4), 0.003),
                (round(w / 2, 4), round(d / 2, 4), 0.003),
                RUGS[int(rng.integers(len(RUGS)))],
                collide=False,
                group=GROUP_VISUAL,
                label="rug",
            )
        )
    if room.kind != "corridor" and rng.uniform() < 0.5:
        w = float(rng.uniform(0.5, 1.1))
        h = float(rng.uniform(0.4, 0.8))
        mat = ART[int(rng.integers(len(ART)))]
        x = (x0 + x1) / 2 + rng.uniform(-0.3, 0.3) * (x1 - x0)
        over_door = any(
            dr.axis == "x"
            and abs(dr.line - room.rect.y1) < 1e-6
            and dr.span[0] - 0.1 < x + w / 2
            and dr.span[1] + 0.1 > x - w / 2
            for dr in doors
        )
        if over_door:
            return out
        out.append(
            Solid(
                "box",
                (round(x, 4), round(y1 - 0.012, 4), round(1.55, 4)),
                (round(w / 2, 4), 0.01, round(h / 2, 4)),
                mat,
                collide=False,
                group=GROUP_VISUAL,
                label="picture",
            )
        )
    return out
