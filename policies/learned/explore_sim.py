"""Exploration played on maps alone: the training data of the potential network (`policies.learned.potential`).

An episode of the benchmark's generator (start, goal, container, targets; `mjhot.episodes.sampling`) in a
generated house, with no MuJoCo in the loop: the agent's map is what `planners.mapsim.MapSimulator` makes of
the house's ground truth at each pose (HTP's `EgoMap`, cell for cell in kind), the agent moves over the
house's reachable cells pooled to `STEP_CELLS` fine cells (0.2 m: about HTP's FORWARD), and an object counts as
seen once it lies within `SEEN_M` (HTP's discovery distance) inside the camera's horizontal field of view with
no obstacle of the ground truth between.

The agent first looks around (a full turn in 30 degree steps, as HTP's initial scan), then follows a frontier
policy, re-deciding every `DECIDE_EVERY` moves or on arrival, until it has seen everything or `max_moves`:

* ``nearest``: the frontier cluster nearest along the true reachable space (HTP's nearest frontier, with the
  true distance for the map's);
* ``random``: a reachable cluster at random;
* ``prior``: the nearest within the level's goal range of the start until the goal is seen, then of the goal
  (HTP's ``task_prior``).

Every ``every`` moves it yields a sample: the model's input (`map_input`, in the start's frame, as HTP's map is
drawn) and the potentials' labels at the frontier cells of the crop. Deterministic given the generator.
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from dataclasses import dataclass

import cv2
import numpy as np
import skfmm

from mjhot.episodes.episode import Episode
from mjhot.episodes.levels import get_level
from mjhot.geometry import bearing, wrap_angle
from mjhot.grid import OCCUPIED, UNKNOWN
from mjhot.house import House
from mjhot.robot import RADIUS, CameraConfig
from planners.egomap import EgoMap
from planners.mapsim import MapSimulator, sensed_grid, sensed_tops
from policies.learned.potential import (
    CropSampler,
    Frame,
    labels,
    map_input,
    object_distance,
    pool,
    pooled_layers,
)

STEP_CELLS = 4  # fine (5 cm) cells per move cell: 0.2 m
SEEN_M = 4.5  # HTP's discovery distance (closeness above 0.1)
DECIDE_EVERY = 8
ARRIVE_M = 0.6
BAN_M = 0.75  # a frontier this close to a banned one is banned too (HTP's explorer)
POLICIES = ("nearest", "random", "prior")
FRONTIER_MIN_CELLS = 5  # HTPConfig.frontier_min_size


@dataclass
class Sample:
    """One sample: the input (`CHANNELS`, S, S), the labels (2, S, S) and the crop's frontier cells (S, S)."""

    x: np.ndarray
    y: np.ndarray
    mask: np.ndarray
    move: int


class MapEpisode:
    """One episode played on maps (module docstring).

    :param house: the generated house; ``episode`` an episode of it.
    :param policy: one of `POLICIES`.
    :param rng: the generator of the random choices.
    :param camera: the robot's camera (its field of view sets what a frame reveals).
    :param max_depth: the depth range HTP maps within (`HTPConfig.max_depth`).
    """

    def __init__(
        self,
        house: House,
        episode: Episode,
        policy: str,
        rng: np.random.Generator,
        camera: CameraConfig | None = None,
        max_depth: float = 8.0,
    ) -> None:
        if policy not in POLICIES:
            raise ValueError(f"unknown exploration policy {policy!r}: choose from {POLICIES}")
        self.house, self.episode, self.policy, self.rng = house, episode, policy, rng
        self.camera = camera or CameraConfig()
        self.reach = float(get_level(episode.level).goal_range[1])
        grid = house.grid
        k = STEP_CELLS
        # Move cells: blocks of k x k fine cells, walkable where the block's centre cell is reachable.
        self.walk = np.asarray(house.reachable)[k // 2 :: k, k // 2 :: k].copy()
        self.walk_origin = grid.origin
        self.walk_res = grid.resolution * k
        self.ego = EgoMap(self.camera, resolution=grid.resolution, max_depth=max_depth)
        # With the furniture's heights: the camera sees over what is lower than itself, as HTP's depth map does.
        self.sim = MapSimulator(sensed_grid(house), self.ego, heights=sensed_tops(house))
        start = np.asarray(episode.start, dtype=np.float64)
        self.frame = Frame(float(start[0]), float(start[1]), float(start[2]))
        self.pose = start.copy()
        self.sim.reset((float(start[0]), float(start[1])))
        objects = [*episode.objects, episode.container, episode.goal]
        self.objects = np.asarray(objects, dtype=np.float64)
        self.seen = np.zeros(len(objects), dtype=bool)
        self.moves = 0
        self._occupied = np.asarray(grid.data) == OCCUPIED
        self.banned: list[np.ndarray] = []
        self._distance_to_sought: tuple[tuple, np.ndarray] | None = None

    # -- the world ------------------------------------------------------------------------------------------
    def _cell(self, xy: np.ndarray) -> tuple[int, int]:
        c = np.floor((np.asarray(xy) - np.asarray(self.walk_origin)) / self.walk_res).astype(int)
        return int(c[1]), int(c[0])

    def _xy(self, rc: tuple[int, int]) -> np.ndarray:
        return np.asarray(self.walk_origin) + (np.array([rc[1], rc[0]]) + 0.5) * self.walk_res

    def _field(self, xy: np.ndarray) -> np.ndarray:
        """Metres from ``xy`` over the walkable move cells (inf off them)."""
        r, c = self._cell(xy)
        phi = np.ones(self.walk.shape)
        if not (0 <= r < phi.shape[0] and 0 <= c < phi.shape[1]):
            return np.full(phi.shape, np.inf)
        phi[r, c] = -1.0
        walk = self.walk.copy()
        walk[r, c] = True
        try:
            d = skfmm.distance(np.ma.MaskedArray(phi, ~walk), dx=self.walk_res)
        except ValueError:
            return np.full(phi.shape, np.inf)
        return np.ma.filled(d, np.inf).astype(np.float64)

    def _visible(self, cam: np.ndarray, yaw: float, xy: np.ndarray) -> bool:
        d = float(np.hypot(*(xy - cam)))
        if d > SEEN_M:
            return False
        if abs(bearing((cam[0], cam[1], yaw), xy)) > math.radians(self.camera.fovy) / 2:
            return False
        n = max(2, int(d / (0.5 * self.house.grid.resolution)))
        t = np.linspace(0.0, max(d - 0.2, 0.0), n)  # up to the prop's near side
        pts = cam[None, :] + t[:, None] * (xy - cam)[None, :] / max(d, 1e-9)
        rc = self.house.grid.world_to_cell(pts)
        h, w = self._occupied.shape
        inside = (rc[:, 0] >= 0) & (rc[:, 0] < h) & (rc[:, 1] >= 0) & (rc[:, 1] < w)
        return bool(inside.all() and not self._occupied[rc[:, 0], rc[:, 1]].any())

    def observe(self) -> None:
        self.sim.observe(self.pose)
        cam = np.asarray(self.ego.camera_pose(self.pose)[:2])
        for o in np.flatnonzero(~self.seen):
            if self._visible(cam, float(self.pose[2]), self.objects[o]):
                self.seen[o] = True

    @property
    def done(self) -> bool:
        return bool(self.seen.all())

    # -- the frontiers ----------------------------------------------------------------------------------------
    def _window(self):
        box = self.ego.box_around(self.pose[None, :2], 1.0)
        frontier = self.ego.layers(RADIUS)[0][box[0] : box[2], box[1] : box[3]]
        return self.ego.window(box), frontier

    def frontier_targets(self) -> np.ndarray:
        """(n, 2) one point per frontier cluster of at least `FRONTIER_MIN_CELLS` cells: its cell nearest to
        the cluster's centroid."""
        view, frontier = self._window()
        _, lab, stats, cent = cv2.connectedComponentsWithStats(frontier.astype(np.uint8), connectivity=8)
        rr, cc = np.nonzero(lab)
        ids = lab[rr, cc]
        keep = stats[ids, cv2.CC_STAT_AREA] >= FRONTIER_MIN_CELLS
        rr, cc, ids = rr[keep], cc[keep], ids[keep]
        if not ids.size:
            return np.zeros((0, 2))
        d = (cc - cent[ids, 0]) ** 2 + (rr - cent[ids, 1]) ** 2
        order = np.lexsort((d, ids))  # by cluster, nearest to its centroid first
        first = order[np.r_[True, ids[order][1:] != ids[order][:-1]]]
        return view.cell_to_world(np.stack([rr[first], cc[first]], axis=1)).reshape(-1, 2)

    def choose(self, targets: np.ndarray, field: np.ndarray) -> np.ndarray | None:
        """The policy's frontier among ``targets`` (``field``: metres from the agent), None when none is reachable
        or all are banned (reached and still frontiers, as HTP's explorer bans them)."""
        d = np.array([self._distance(field, t) for t in targets])
        ok = np.isfinite(d)
        if self.banned:
            banned = np.asarray(self.banned)
            ok &= np.min(np.hypot(*(targets[:, None, :] - banned[None, :, :]).transpose(2, 0, 1)), axis=1) > BAN_M
        if not ok.any():
            return None
        if self.policy == "random":
            return targets[self.rng.choice(np.flatnonzero(ok))]
        if self.policy == "prior":
            goal_seen = bool(self.seen[-1])
            anchor = self.objects[-1] if goal_seen else self.episode.start[:2]
            inside = ok & (np.hypot(*(targets - np.asarray(anchor)).T) <= self.reach)
            if inside.any():
                ok = inside
        return targets[np.flatnonzero(ok)[np.argmin(d[ok])]]

    def _distance(self, field: np.ndarray, xy: np.ndarray) -> float:
        r, c = self._cell(xy)
        best = np.inf
        for dr in (-1, 0, 1):  # a frontier lies at the edge of known space: its cell or a neighbour's
            for dc in (-1, 0, 1):
                rr, cc = r + dr, c + dc
                if 0 <= rr < field.shape[0] and 0 <= cc < field.shape[1]:
                    best = min(best, float(field[rr, cc]))
        return best

    # -- moving -----------------------------------------------------------------------------------------------
    def turn(self, angle: float) -> None:
        self.pose[2] = wrap_angle(self.pose[2] + angle)
        self.observe()

    def step_towards(self, field_to_target: np.ndarray) -> bool:
        """One move down the target's distance field (False when stuck or arrived)."""
        r, c = self._cell(self.pose[:2])
        inside = 0 <= r < self.walk.shape[0] and 0 <= c < self.walk.shape[1]
        best, to = (field_to_target[r, c] if inside else np.inf), None
        for dr in (-1, 0, 1):
            for dc in (-1, 0, 1):
                rr, cc = r + dr, c + dc
                if (dr or dc) and 0 <= rr < self.walk.shape[0] and 0 <= cc < self.walk.shape[1]:
                    if self.walk[rr, cc] and field_to_target[rr, cc] < best:
                        best, to = field_to_target[rr, cc], (rr, cc)
        if to is None:
            return False
        xy = self._xy(to)
        heading = math.atan2(xy[1] - self.pose[1], xy[0] - self.pose[0])
        turn = wrap_angle(heading - self.pose[2])
        while abs(turn) > math.radians(45):  # HTP turns 30 degrees a step, seeing as it turns
            self.turn(math.copysign(math.radians(30), turn))
            turn = wrap_angle(heading - self.pose[2])
        self.pose[:2], self.pose[2] = xy, heading
        self.moves += 1
        self.observe()
        return True

    # -- the episode ------------------------------------------------------------------------------------------
    def sought(self) -> np.ndarray:
        return self.objects[~self.seen]

    def sample(self) -> Sample:
        """The model's input and labels now (module docstring)."""
        view, frontier = self._window()
        layers = pooled_layers(view, frontier)
        seen_xy = self.objects[:-1][self.seen[:-1]]
        goal = self.objects[-1] if self.seen[-1] else None
        x, _ = map_input(
            view,
            frontier,
            self.pose[:2],
            np.asarray(self.episode.start[:2]),
            goal,
            seen_xy,
            float((~self.seen).sum()) / len(self.seen),
            self.reach,
            frame=self.frame,
            layers=layers,
        )
        # The labels on the move cells, in the house's frame, sampled into the same crop.
        known = self._known_on_walk()
        key = tuple(self.seen)
        if self._distance_to_sought is None or self._distance_to_sought[0] != key:  # changes only when one is seen
            self._distance_to_sought = (key, object_distance(self.walk, self.walk_origin, self.walk_res, self.sought()))
        dist = self._distance_to_sought[1]
        obj, area = labels(dist, self.walk, known, self.walk_res)
        sampler = CropSampler(self.walk_origin, self.walk_res, self.frame.from_world(self.pose[:2]), self.frame)
        y = np.stack([sampler.sample(obj, binary=False), sampler.sample(area, binary=False)])
        mask = x[2] > 0
        return Sample(x, (y * mask).astype(np.float32), mask, self.moves)

    def _known_on_walk(self) -> np.ndarray:
        """The move cells any of whose fine cells the agent's map knows."""
        grid = self.ego.require()
        off = np.round((np.asarray(self.house.grid.origin) - np.asarray(grid.origin)) / grid.resolution).astype(int)
        h, w = self.house.grid.shape
        r0, c0 = int(off[1]), int(off[0])
        data = np.asarray(grid.data)[max(r0, 0) : r0 + h, max(c0, 0) : c0 + w]
        known = np.zeros((h, w), dtype=bool)
        known[max(-r0, 0) : max(-r0, 0) + data.shape[0], max(-c0, 0) : max(-c0, 0) + data.shape[1]] = data != UNKNOWN
        hp, wp = self.walk.shape
        return pool(known, STEP_CELLS)[:hp, :wp]

    def play(self, every: int, max_moves: int) -> Iterator[Sample]:
        """Explore (module docstring), yielding a sample every ``every`` moves (and after the initial scan)."""
        self.observe()
        for _ in range(11):  # the initial look around
            self.turn(math.radians(30))
        yield self.sample()
        stuck = 0
        while not self.done and self.moves < max_moves and stuck < 12:
            targets = self.frontier_targets()
            if not len(targets):
                break
            here = self._field(self.pose[:2])
            target = self.choose(targets, here)
            if target is None:
                break
            to_target = self._field(target)
            moved = 0
            while moved < DECIDE_EVERY and float(np.hypot(*(target - self.pose[:2]))) > ARRIVE_M:
                if not self.step_towards(to_target):
                    break
                moved += 1
                if self.moves % every == 0:
                    yield self.sample()
                if self.done or self.moves >= max_moves:
                    return
            if moved < DECIDE_EVERY:  # arrived (and it is still a frontier), or no way on: never again
                self.banned.append(target)
            if moved == 0:
                stuck += 1
                self.turn(math.copysign(math.radians(30), bearing(self.pose, target)))  # look at what it hides
            else:
                stuck = 0
