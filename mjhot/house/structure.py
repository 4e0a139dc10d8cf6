"""The building shell: walls with door openings and lintels, floors, one ceiling, lamps.

Each wall piece is two half-thickness boxes so its two faces can take the colours of the rooms on each side.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

from mjhot.house.floorplan import EPS, Door, Floorplan, Room
from mjhot.house.solids import GROUP_CEILING, GROUP_SOLID, GROUP_VISUAL, Solid


@dataclass(frozen=True)
class WallPiece:
    """A straight run of wall. ``axis`` "x": along x at ``y = line``; ``sides``: rooms below/above it."""

    axis: str
    line: float
    lo: float
    hi: float
    sides: tuple[int | None, int | None]
    z: tuple[float, float]


def _subtract(lo: float, hi: float, holes: list[tuple[float, float]]) -> list[tuple[float, float]]:
    out, cur = [], lo
    for a, b in sorted(holes):
        if b <= cur or a >= hi:
            continue
        if a > cur + EPS:
            out.append((cur, a))
        cur = max(cur, b)
    if hi > cur + EPS:
        out.append((cur, hi))
    return out


def _extent(room: Room, axis: str) -> tuple[float, float, float, float]:
    """(line low, line high, run low, run high): a wall along x runs in x and sits on a y line."""
    r = room.rect
    return (r.y0, r.y1, r.x0, r.x1) if axis == "x" else (r.x0, r.x1, r.y0, r.y1)


def wall_pieces(plan: Floorplan, wall_height: float, door_height: float) -> list[WallPiece]:
    """All wall runs of the house, split where the rooms on either side change and at doors."""
    pieces: list[WallPiece] = []
    for axis in ("x", "y"):
        ext = {r.index: _extent(r, axis) for r in plan.rooms}
        lines = sorted({round(v, 6) for e in ext.values() for v in e[:2]})
        for c in lines:
            low_side = [i for i, e in ext.items() if abs(e[1] - c) < EPS]  # rooms ending at c
            high_side = [i for i, e in ext.items() if abs(e[0] - c) < EPS]  # rooms starting at c
            cuts = sorted({round(v, 6) for i in low_side + high_side for v in ext[i][2:]})
            doors = [d for d in plan.doors if d.axis == axis and abs(d.line - c) < EPS]
            for u, v in itertools.pairwise(cuts):
                mid = (u + v) / 2
                below = next((i for i in low_side if ext[i][2] - EPS <= mid <= ext[i][3] + EPS), None)
                above = next((i for i in high_side if ext[i][2] - EPS <= mid <= ext[i][3] + EPS), None)
                if below is None and above is None:
                    continue
                openings = [d.span for d in doors]
                for a, b in _subtract(u, v, openings):
                    pieces.append(WallPiece(axis, c, a, b, (below, above), (0.0, wall_height)))
                for d in doors:
                    if d.open_plan:
                        continue
                    a, b = max(u, d.span[0]), min(v, d.span[1])
                    if b > a + EPS:  # lintel over the door
                        pieces.append(WallPiece(axis, c, a, b, (below, above), (door_height, wall_height)))
    return pieces


def wall_solids(pieces: list[WallPiece], wall_materials: list[str], thickness: float) -> list[Solid]:
    out: list[Solid] = []
    half = thickness / 2
    for p in pieces:
        z0, z1 = p.z
        length = p.hi - p.lo
        mid = (p.lo + p.hi) / 2
        for sign, side in ((-1, p.sides[0]), (1, p.sides[1])):
            material = "exterior" if side is None else wall_materials[side]
            offset = p.line + sign * half / 2
            if p.axis == "x":
                pos, size = (mid, offset, (z0 + z1) / 2), (length / 2, half / 2, (z1 - z0) / 2)
            else:
                pos, size = (offset, mid, (z0 + z1) / 2), (half / 2, length / 2, (z1 - z0) / 2)
            out.append(
                Solid(
                    "box",
                    tuple(round(v, 5) for v in pos),
                    tuple(round(v, 5) for v in size),
                    material,
                    group=GROUP_SOLID,
                    label="wall" if z0 == 0.0 else "lintel",
                )
            )
    return out


def shell_solids(plan: Floorplan, floor_materials: list[str], wall_height: float, thickness: float) -> list[Solid]:
    """Room floors, the exterior corner posts, the ceiling and one lamp per room (more in long rooms)."""
    half = thickness / 2
    out: list[Solid] = []
    for room in plan.rooms:
        r = room.rect
        out.append(
            Solid(
                "box",
                (round((r.x0 + r.x1) / 2, 5), round((r.y0 + r.y1) / 2, 5), -0.01),
                (round(r.w / 2 + half, 5), round(r.h / 2 + half, 5), 0.01),
                floor_materials[room.index],
                collide=False,
                group=GROUP_VISUAL,
                label="floor",
            )
        )
        n_lamps = max(1, int(max(r.w, r.h) // 6))
        for k in range(n_lamps):
            f = (k + 0.5) / n_lamps
            x, y = (r.x0 + f * r.w, (r.y0 + r.y1) / 2) if r.w >= r.h else ((r.x0 + r.x1) / 2, r.y0 + f * r.h)
            out.append(
                Solid(
                    "cylinder",
                    (round(x, 5), round(y, 5), wall_height - 0.012),
                    (0.22, 0.012),
                    "lamp",
                    collide=False,
                    group=GROUP_CEILING,
                    label="lamp",
                )
            )
    for cx, cy in ((0.0, 0.0), (plan.length, 0.0), (0.0, plan.width), (plan.length, plan.width)):
        sx = -half / 2 if cx == 0.0 else half / 2
        sy = -half / 2 if cy == 0.0 else half / 2
        out.append(
            Solid(
                "box",
                (round(cx + sx, 5), round(cy + sy, 5), wall_height / 2),
                (half / 2, half / 2, wall_height / 2),
                "exterior",
                label="corner",
            )
        )
    out.append(
        Solid(
            "box",
            (plan.length / 2, plan.width / 2, wall_height + 0.025),
            (plan.length / 2 + half, plan.width / 2 + half, 0.025),
            "ceiling",
            collide=False,
            group=GROUP_CEILING,
            label="ceiling",
        )
    )
    return out


def doors_of(plan: Floorplan, room_index: int) -> list[Door]:
    return [d for d in plan.doors if room_index in d.rooms]
