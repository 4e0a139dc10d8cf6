"""Floorplans: rooms by recursive splitting of the footprint (after corridors, in office buildings), and
doors on shared walls chosen as a spanning tree plus a few loops, so every room is reachable."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from mjhot.house.spec import CORRIDOR_WIDTH, MIN_ROOM_SIDE, SNAP, HouseSpec

EPS = 1e-6
CORNER_MARGIN = 0.25  # free wall between a door and a room corner (m), wall thickness included
DOOR_WIDTH = (0.9, 1.1)
MIN_DOOR_WIDTH = 0.8


def snap(x: float) -> float:
    return round(round(x / SNAP) * SNAP, 6)


@dataclass(frozen=True)
class Rect:
    x0: float
    y0: float
    x1: float
    y1: float

    @property
    def w(self) -> float:
        return self.x1 - self.x0

    @property
    def h(self) -> float:
        return self.y1 - self.y0

    @property
    def area(self) -> float:
        return self.w * self.h

    @property
    def center(self) -> tuple[float, float]:
        return ((self.x0 + self.x1) / 2, (self.y0 + self.y1) / 2)

    def contains(self, x: float, y: float) -> bool:
        return self.x0 <= x <= self.x1 and self.y0 <= y <= self.y1


@dataclass(frozen=True)
class Room:
    index: int
    kind: str
    rect: Rect

    @property
    def name(self) -> str:
        return f"{self.kind}_{self.index}"


@dataclass(frozen=True)
class SharedWall:
    """Where two rooms touch. ``axis`` "x": a wall along x at ``y = line``; "y": along y at ``x = line``."""

    rooms: tuple[int, int]
    axis: str
    line: float
    lo: float
    hi: float

    @property
    def length(self) -> float:
        return self.hi - self.lo


@dataclass(frozen=True)
class Door:
    """An opening in a shared wall, over ``span`` along the wall; open-plan openings have no lintel."""

    rooms: tuple[int, int]
    axis: str
    line: float
    span: tuple[float, float]
    open_plan: bool = False

    @property
    def width(self) -> float:
        return self.span[1] - self.span[0]

    @property
    def center(self) -> tuple[float, float]:
        mid = (self.span[0] + self.span[1]) / 2
        return (mid, self.line) if self.axis == "x" else (self.line, mid)


@dataclass(frozen=True)
class Floorplan:
    length: float
    width: float
    rooms: tuple[Room, ...]
    doors: tuple[Door, ...]
    shared_walls: tuple[SharedWall, ...]


class FloorplanError(RuntimeError):
    """The drawn layout could not be made connected; the generator retries with the next sub-seed."""


# ------------------------------------------------------------------------------------------------------
# Rooms


def _split(rect: Rect, axis: str, rng: np.random.Generator) -> tuple[Rect, Rect] | None:
    """Cut ``rect`` with a line of constant ``axis`` coordinate, both parts at least MIN_ROOM_SIDE."""
    lo, hi = (rect.x0, rect.x1) if axis == "x" else (rect.y0, rect.y1)
    if hi - lo < 2 * MIN_ROOM_SIDE - EPS:
        return None
    a = max(lo + MIN_ROOM_SIDE, lo + 0.35 * (hi - lo))
    b = min(hi - MIN_ROOM_SIDE, lo + 0.65 * (hi - lo))
    at = snap(rng.uniform(a, b)) if b > a else snap((lo + hi) / 2)
    at = min(max(at, snap(lo + MIN_ROOM_SIDE + SNAP / 2)), snap(hi - MIN_ROOM_SIDE - SNAP / 2))
    if at - lo < MIN_ROOM_SIDE - EPS or hi - at < MIN_ROOM_SIDE - EPS:
        return None
    if axis == "x":
        return Rect(rect.x0, rect.y0, at, rect.y1), Rect(at, rect.y0, rect.x1, rect.y1)
    return Rect(rect.x0, rect.y0, rect.x1, at), Rect(rect.x0, at, rect.x1, rect.y1)


def _bsp(rects: list[Rect], target: int, rng: np.random.Generator, keep_touching: float | None) -> list[Rect]:
    """Split the largest splittable rectangle until there are ``target``.

    ``keep_touching`` (a y coordinate) prefers cuts across x, so rooms keep touching a corridor there; deep
    blocks still get cut along y now and then, which makes inner rooms reached through a neighbour.
    """
    rects = list(rects)
    while len(rects) < target:
        order = sorted(range(len(rects)), key=lambda i: -rects[i].area)
        for i in order:
            r = rects[i]
            if keep_touching is not None:
                deep = r.h > 7.0 and rng.uniform() < 0.35
                axes = ["y", "x"] if deep else ["x", "y"]
            else:
                axes = ["x", "y"] if r.w >= r.h else ["y", "x"]
                if abs(r.w - r.h) < 1.0 and rng.uniform() < 0.5:
                    axes.reverse()
            parts = None
            for axis in axes:
                parts = _split(r, axis, rng)
                if parts is not None:
                    break
            if parts is not None:
                rects[i : i + 1] = list(parts)
                break
        else:
            break  # nothing can be split further
    return rects


def _corridor_layout(spec: HouseSpec, rng: np.random.Generator) -> tuple[list[Rect], list[Rect]]:
    """A spine corridor along x and one or two wings across it; returns (corridors, blocks to fill)."""
    L, W = spec.length, spec.width
    cw = snap(rng.uniform(*CORRIDOR_WIDTH))
    yc = snap(rng.uniform(0.4, 0.6) * W)
    y_lo, y_hi = snap(yc - cw / 2), snap(yc - cw / 2 + cw)
    corridors = [Rect(0.0, y_lo, L, y_hi)]
    bands = [Rect(0.0, 0.0, L, y_lo), Rect(0.0, y_hi, L, W)]
    n_wings = 1 if L < 44 else 2
    blocks: list[Rect] = []
    wing_x = sorted(snap(rng.uniform(0.25, 0.75) * L) for _ in range(n_wings))
    for band in bands:
        xs = [0.0]
        for xw in wing_x:
            x0, x1 = snap(xw - cw / 2), snap(xw - cw / 2 + cw)
            if x0 - xs[-1] >= MIN_ROOM_SIDE and band.h >= MIN_ROOM_SIDE * 2 and rng.uniform() < 0.75:
                blocks.append(Rect(xs[-1], band.y0, x0, band.y1))
                corridors.append(Rect(x0, band.y0, x1, band.y1))
                xs.append(x1)
        blocks.append(Rect(xs[-1], band.y0, L, band.y1))
    return corridors, blocks


def _room_kinds(rects: list[Rect], spec: HouseSpec, rng: np.random.Generator) -> list[str]:
    n = len(rects)
    by_area = sorted(range(n), key=lambda i: -rects[i].area)
    kinds = [""] * n
    if spec.kind == "residential":
        kinds[by_area[0]] = "living"
        if n >= 2:
            kinds[by_area[1]] = "kitchen"
        if n >= 3:
            kinds[by_area[-1]] = "bathroom"
        if n >= 7:
            kinds[by_area[-2]] = "bathroom"
        others = ["bedroom", "bedroom", "dining", "office", "bedroom"]
        for i in by_area:
            if not kinds[i]:
                kinds[i] = others[int(rng.integers(len(others)))]
    else:
        kinds[by_area[0]] = "lounge"
        pool = ["office"] * 9 + ["meeting"] * 3 + ["storage"] * 2 + ["bathroom"] * 2 + ["kitchen", "lab", "lab"]
        for i in by_area:
            if not kinds[i]:
                kinds[i] = pool[int(rng.integers(len(pool)))]
    return kinds


def make_rooms(spec: HouseSpec, rng: np.random.Generator) -> list[Room]:
    footprint = Rect(0.0, 0.0, spec.length, spec.width)
    if spec.corridors:
        corridors, blocks = _corridor_layout(spec, rng)
        target = max(spec.rooms - len(corridors), len(blocks))
        total = sum(b.area for b in blocks)
        rects: list[Rect] = []
        remaining = target
        for i, block in enumerate(blocks):
            share = remaining if i == len(blocks) - 1 else max(1, round(target * block.area / total))
            share = min(share, remaining - (len(blocks) - 1 - i))
            touching = block.y1 if abs(block.y1 - corridors[0].y0) < EPS else block.y0
            rects += _bsp([block], max(1, share), rng, keep_touching=touching)
            remaining = max(remaining - share, len(blocks) - 1 - i)
        kinds = ["corridor"] * len(corridors) + _room_kinds(rects, spec, rng)
        rects = corridors + rects
    else:
        rects = _bsp([footprint], spec.rooms, rng, keep_touching=None)
        kinds = _room_kinds(rects, spec, rng)
    return [Room(i, kinds[i], r) for i, r in enumerate(rects)]


# ------------------------------------------------------------------------------------------------------
# Doors


def shared_walls(rooms: list[Room]) -> list[SharedWall]:
    out = []
    for i, a in enumerate(rooms):
        for b in rooms[i + 1 :]:
            ra, rb = a.rect, b.rect
            for line_a, line_b, axis in (
                (ra.x1, rb.x0, "y"),
                (ra.x0, rb.x1, "y"),
                (ra.y1, rb.y0, "x"),
                (ra.y0, rb.y1, "x"),
            ):
                if abs(line_a - line_b) > EPS:
                    continue
                lo, hi = (
                    (max(ra.y0, rb.y0), min(ra.y1, rb.y1)) if axis == "y" else (max(ra.x0, rb.x0), min(ra.x1, rb.x1))
                )
                if hi - lo > EPS:
                    out.append(SharedWall((a.index, b.index), axis, line_a, lo, hi))
    return out


def _door_on(wall: SharedWall, rng: np.random.Generator, open_plan: bool) -> Door | None:
    usable = wall.length - 2 * CORNER_MARGIN
    if open_plan:
        width = min(usable, 3.0)
        if width < 1.5:
            return None
    else:
        width = min(snap(rng.uniform(*DOOR_WIDTH)), usable)
        if width < MIN_DOOR_WIDTH - EPS:
            return None
    lo = wall.lo + CORNER_MARGIN
    start = lo + rng.uniform(0.0, max(usable - width, 0.0))
    start = round(start, 3)
    return Door(wall.rooms, wall.axis, wall.line, (start, round(start + width, 3)), open_plan)


class _UnionFind:
    def __init__(self, n: int) -> None:
        self.parent = list(range(n))

    def find(self, i: int) -> int:
        while self.parent[i] != i:
            self.parent[i] = self.parent[self.parent[i]]
            i = self.parent[i]
        return i

    def union(self, i: int, j: int) -> bool:
        ri, rj = self.find(i), self.find(j)
        if ri == rj:
            return False
        self.parent[ri] = rj
        return True


def make_doors(rooms: list[Room], walls: list[SharedWall], spec: HouseSpec, rng: np.random.Generator) -> list[Door]:
    kinds = [r.kind for r in rooms]
    uf = _UnionFind(len(rooms))
    doors: list[Door] = []
    used: set[int] = set()
    count = [0] * len(rooms)

    def add(k: int, open_plan: bool) -> bool:
        door = _door_on(walls[k], rng, open_plan)
        if door is None:
            return False
        doors.append(door)
        used.add(k)
        a, b = walls[k].rooms
        count[a] += 1
        count[b] += 1
        uf.union(a, b)
        return True

    # Corridors open into each other; every room on a corridor gets a door to its longest corridor wall.
    if spec.corridors:
        for k, w in enumerate(walls):
            a, b = w.rooms
            if kinds[a] == "corridor" and kinds[b] == "corridor":
                add(k, open_plan=True)
        best: dict[int, int] = {}
        for k, w in enumerate(walls):
            a, b = w.rooms
            if (kinds[a] == "corridor") != (kinds[b] == "corridor"):
                room = b if kinds[a] == "corridor" else a
                if room not in best or w.length > walls[best[room]].length:
                    best[room] = k
        for room in sorted(best):
            add(best[room], open_plan=False)

    # A random spanning tree over what is left (Kruskal on random weights) ...
    order = sorted(range(len(walls)), key=lambda k: (rng.uniform(), k))
    for k in order:
        a, b = walls[k].rooms
        if k in used or uf.find(a) == uf.find(b):
            continue
        open_plan = (
            spec.kind == "residential"
            and {kinds[a], kinds[b]}
            in (
                {"living", "kitchen"},
                {"living", "dining"},
                {"kitchen", "dining"},
            )
            and rng.uniform() < 0.6
        )
        if not add(k, open_plan):
            add(k, False)

    if len({uf.find(i) for i in range(len(rooms))}) > 1:
        raise FloorplanError("rooms could not all be joined by doors")

    # ... plus a few loops, never into bathrooms or storage rooms, which keep a single door.
    p_loop = 0.3 if spec.kind == "residential" else 0.12
    for k in order:
        a, b = walls[k].rooms
        if k in used or {kinds[a], kinds[b]} & {"bathroom", "storage"}:
            continue
        if rng.uniform() < p_loop:
            add(k, False)
    return sorted(doors, key=lambda d: (d.rooms, d.axis, d.line, d.span))


def make_floorplan(spec: HouseSpec, rng: np.random.Generator) -> Floorplan:
    rooms = make_rooms(spec, rng)
    walls = shared_walls(rooms)
    doors = make_doors(rooms, walls, spec, rng)
    return Floorplan(spec.length, spec.width, tuple(rooms), tuple(doors), tuple(walls))
