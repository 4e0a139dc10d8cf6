"""`generate_house`: a pure function from (seed, size, overrides) to a `House` -- floorplan, solids, meshes,
ground-truth occupancy grid, reachable free space and room metadata -- that emits MJCF."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from mjhot.grid import OccupancyGrid
from mjhot.house.appearance import DEFAULT_VISUALS
from mjhot.house.emit import house_xml
from mjhot.house.floorplan import Floorplan, FloorplanError, Room, make_floorplan
from mjhot.house.furniture import furnish_room
from mjhot.house.materials import room_palette
from mjhot.house.meshes import MeshLibrary
from mjhot.house.occupancy import rasterize, reachable_mask
from mjhot.house.solids import MeshAsset, Solid
from mjhot.house.spec import GENERATOR_VERSION, HouseSpec, resolve_spec
from mjhot.house.structure import doors_of, shell_solids, wall_pieces, wall_solids

MAX_LAYOUT_TRIES = 20


@dataclass(frozen=True)
class RoomInfo:
    """Metadata of a room as users see it."""

    index: int
    name: str
    kind: str
    bounds: tuple[float, float, float, float]  # xmin, ymin, xmax, ymax (wall centre lines)
    floor_material: str
    wall_material: str
    doors: int


@dataclass
class House:
    spec: HouseSpec
    plan: Floorplan
    solids: list[Solid]
    meshes: list[MeshAsset]
    grid: OccupancyGrid
    reachable: np.ndarray
    rooms: list[RoomInfo]
    generator_version: str = GENERATOR_VERSION
    _xml: dict[str, str] = field(default_factory=dict, repr=False)

    # -- queries -----------------------------------------------------------------------------------
    @property
    def size_class(self) -> str:
        return self.spec.size

    @property
    def seed(self) -> int:
        return self.spec.seed

    @property
    def footprint(self) -> tuple[float, float]:
        return (self.spec.length, self.spec.width)

    def room_at(self, x: float, y: float) -> RoomInfo | None:
        for r in self.rooms:
            x0, y0, x1, y1 = r.bounds
            if x0 <= x <= x1 and y0 <= y <= y1:
                return r
        return None

    def is_reachable(self, xy: np.ndarray | tuple[float, float]) -> np.ndarray:
        """Whether world points lie in the robot's reachable free space."""
        rc = self.grid.world_to_cell(xy)
        flat = rc.reshape(-1, 2)
        inside = self.grid.in_bounds(flat)
        out = np.zeros(flat.shape[0], dtype=bool)
        out[inside] = self.reachable[flat[inside, 0], flat[inside, 1]]
        return out.reshape(rc.shape[:-1])

    def sample_reachable(self, rng: np.random.Generator, n: int = 1) -> np.ndarray:
        """``n`` world points drawn uniformly from reachable cell centres, jittered inside their cell."""
        cells = np.argwhere(self.reachable)
        pick = cells[rng.integers(len(cells), size=n)]
        xy = self.grid.cell_to_world(pick)
        return xy + rng.uniform(-0.5, 0.5, size=xy.shape) * self.grid.resolution * 0.5

    def summary(self) -> dict:
        occ = self.grid.occupied
        return {
            "seed": self.spec.seed,
            "size": self.spec.size,
            "generator_version": self.generator_version,
            "footprint_m": [self.spec.length, self.spec.width],
            "rooms": len(self.rooms),
            "room_kinds": sorted({r.kind for r in self.rooms}),
            "doors": len(self.plan.doors),
            "solids": len(self.solids),
            "meshes": len(self.meshes),
            "grid_shape": list(self.grid.shape),
            "reachable_m2": round(float(self.reachable.sum()) * self.grid.resolution**2, 2),
            "occupied_fraction": round(float(occ.mean()), 4),
        }

    # -- MJCF --------------------------------------------------------------------------------------
    def to_xml(self, visuals: str = DEFAULT_VISUALS) -> str:
        """The house alone as MJCF text with the look ``visuals`` ("flat" or "realistic"; cached)."""
        if visuals not in self._xml:
            self._xml[visuals] = house_xml(self, visuals)
        return self._xml[visuals]


def _layout(spec: HouseSpec, base: np.random.SeedSequence) -> Floorplan:
    for attempt in range(MAX_LAYOUT_TRIES):
        rng = np.random.default_rng(np.random.SeedSequence([*base.entropy, 1, attempt]))
        try:
            return make_floorplan(spec, rng)
        except FloorplanError:
            continue
    raise RuntimeError(f"could not lay out a connected house for {spec} in {MAX_LAYOUT_TRIES} tries")


def generate_house(
    seed: int,
    size: str = "medium",
    *,
    rooms: int | None = None,
    footprint: tuple[float, float] | None = None,
    grid_resolution: float = 0.05,
) -> House:
    """A procedurally generated house, a pure function of its arguments and ``GENERATOR_VERSION``.

    Args:
      seed: any non-negative integer.
      size: a size class: "small" (about 8 x 10 m, 3-4 rooms), "medium" (about 15 x 12 m, 6-9 rooms) or
        "large" (one side over 40 m, 20-30 rooms on corridors).
      rooms: override the number of rooms (corridors included).
      footprint: override the footprint (length, width) in metres.
      grid_resolution: ground-truth occupancy cell size (m).
    """
    return house_from_spec(resolve_spec(seed, size, rooms=rooms, footprint=footprint, grid_resolution=grid_resolution))


def house_from_spec(spec: HouseSpec) -> House:
    """The house a `HouseSpec` describes: ``house_from_spec(h.spec)`` rebuilds ``h``, overrides included (what
    an oracle agent configured with the environment's spec regenerates its ground truth from)."""
    base = np.random.SeedSequence(
        [spec.seed, sum(map(ord, spec.size)), spec.rooms, int(spec.length * 10), int(spec.width * 10)]
    )
    plan = _layout(spec, base)
    rng_mat = np.random.default_rng(np.random.SeedSequence([*base.entropy, 2]))
    rng_furn = np.random.default_rng(np.random.SeedSequence([*base.entropy, 3]))

    palettes = [room_palette(r.kind, rng_mat) for r in plan.rooms]
    floor_mats = [p[0] for p in palettes]
    wall_mats = [p[1] for p in palettes]
    pieces = wall_pieces(plan, spec.wall_height, spec.door_height)
    solids = wall_solids(pieces, wall_mats, spec.wall_thickness)
    solids += shell_solids(plan, floor_mats, spec.wall_height, spec.wall_thickness)
    lib = MeshLibrary()
    for room in plan.rooms:
        solids += furnish_room(
            room, doors_of(plan, room.index), rng_furn, lib, spec.wall_thickness / 2, spec.robot_radius
        )

    grid = rasterize(solids, spec.length, spec.width, spec.grid_resolution, spec.body_band)
    reachable = reachable_mask(grid, spec.robot_radius)
    infos = [_room_info(r, plan, floor_mats, wall_mats) for r in plan.rooms]
    house = House(spec, plan, solids, lib.assets, grid, reachable, infos)
    _check_rooms_reachable(house)
    return house


def _room_info(room: Room, plan: Floorplan, floors: list[str], walls: list[str]) -> RoomInfo:
    r = room.rect
    return RoomInfo(
        room.index,
        room.name,
        room.kind,
        (r.x0, r.y0, r.x1, r.y1),
        floors[room.index],
        walls[room.index],
        len(doors_of(plan, room.index)),
    )


def _check_rooms_reachable(house: House) -> None:
    """Every room must hold reachable floor; a failure here is a generator bug, so say which room."""
    xs, ys = house.grid.cell_centres()
    for r in house.rooms:
        x0, y0, x1, y1 = r.bounds
        cols = (xs > x0) & (xs < x1)
        rows = (ys > y0) & (ys < y1)
        if not house.reachable[np.ix_(rows, cols)].any():
            raise RuntimeError(
                f"generator bug: room {r.name} of house seed={house.seed} size={house.size_class} "
                f"(generator {house.generator_version}) has no reachable floor"
            )
