"""The potential model's map input and labels (issue 39; in the spirit of PONI, Ramakrishnan et al., CVPR 2022).

The model reads what the agent knows as an egocentric stack of top-down channels (`CHANNELS`) and predicts,
at every cell, two potentials that are read at the frontiers:

* the **object potential**: max(1 - d / `OBJECT_SCALE_M`, 0), d the geodesic distance (on the house's true
  reachable grid) from the cell to the nearest object the agent still has to find (targets, container and
  goal not seen yet); what the paper's exploration label measures, without the agent's own distance in it;
* the **area potential**: the share of the disc of `AREA_RADIUS_M` around the cell that is reachable and not
  yet explored: how much a visit there would uncover.

The crop is `SIZE` x `SIZE` cells of `CELL_M` metres, centred on the agent and aligned with the frame the
agent's map is drawn in at the start of its episode (HTP's odometry frame: the start at the origin, heading
along +x). The simulator (`policies.learned.training.potential`) builds its maps in the house's frame and
passes the start pose as ``frame``; HTP passes none. The same `map_input` serves both, so what the network
learns from simulated maps is what it reads in HTP.

Cells of the agent's map (5 cm) are pooled to `POOL_M` (any occupied / free / frontier fine cell marks the
pooled cell), resampled into the crop (bilinear, then any weight above 0: a thin wall survives any rotation),
and pooled again to `CELL_M`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np
import skfmm

from mjhot.grid import FREE, OCCUPIED, UNKNOWN, OccupancyGrid

CELL_M = 0.4
SIZE = 128  # cells a side: 51.2 m, the default level's objects (30 m from the start at most) in view
POOL_M = 0.2  # the first pooling and the resampling's resolution
OBJECT_SCALE_M = 20.0
AREA_RADIUS_M = 4.0
CHANNELS = (
    "occupied",
    "explored",  # known free
    "frontier",
    "agent",
    "start",
    "goal",  # where the goal was seen; empty while it is not
    "objects_seen",  # objects seen and still to be moved (targets, the container)
    "goal_seen",  # a constant plane: 1 once the goal is seen
    "unseen_share",  # a constant plane: the share of the objects still sought that were never seen
    "goal_range",  # a constant plane: the level's goal range (EnvInfo.goal_range's upper bound) / GOAL_RANGE_SCALE_M
)
GOAL_RANGE_SCALE_M = 30.0
OUTPUTS = ("object", "area")


@dataclass(frozen=True)
class Frame:
    """Where the crop's frame lies in the maps' world frame: its origin and heading (the episode's start pose
    in the house's frame for simulated maps; the identity for HTP's, already drawn in that frame)."""

    x: float = 0.0
    y: float = 0.0
    yaw: float = 0.0

    def to_world(self, p: np.ndarray) -> np.ndarray:
        """Points (..., 2) of the crop's frame in the world's."""
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        p = np.asarray(p, dtype=np.float64)
        return np.stack([self.x + c * p[..., 0] - s * p[..., 1], self.y + s * p[..., 0] + c * p[..., 1]], axis=-1)

    def from_world(self, p: np.ndarray) -> np.ndarray:
        """Points (..., 2) of the world in the crop's frame."""
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        p = np.asarray(p, dtype=np.float64) - np.array([self.x, self.y])
        return np.stack([c * p[..., 0] + s * p[..., 1], -s * p[..., 0] + c * p[..., 1]], axis=-1)


def pool(mask: np.ndarray, k: int) -> np.ndarray:
    """Any-true pooling of a boolean ``mask`` by ``k`` x ``k`` blocks (the last partial block included)."""
    h, w = mask.shape
    hp, wp = -(-h // k) * k, -(-w // k) * k
    pad = np.zeros((hp, wp), dtype=bool)
    pad[:h, :w] = mask
    return pad.reshape(hp // k, k, wp // k, k).any(axis=(1, 3))


class CropSampler:
    """Resamples world-frame rasters into the agent's crop (module docstring).

    :param origin: the world position of the rasters' cell (0, 0) lower-left corner.
    :param resolution: their cell size in metres (`POOL_M` for pooled maps).
    :param agent_xy: the agent's position in the crop's frame (the crop's centre).
    :param frame: the crop's frame in the world (`Frame`).
    """

    def __init__(self, origin: tuple[float, float], resolution: float, agent_xy: np.ndarray, frame: Frame) -> None:
        fine = round(CELL_M / POOL_M)
        n = SIZE * fine
        half = 0.5 * SIZE * CELL_M
        # Centres of the crop's POOL_M cells, in the crop frame (row 0 at the bottom, as OccupancyGrid's).
        t = (np.arange(n) + 0.5) * POOL_M - half
        gx, gy = np.meshgrid(agent_xy[0] + t, agent_xy[1] + t)
        world = frame.to_world(np.stack([gx, gy], axis=-1))
        self.map_x = ((world[..., 0] - origin[0]) / resolution - 0.5).astype(np.float32)
        self.map_y = ((world[..., 1] - origin[1]) / resolution - 0.5).astype(np.float32)
        self.fine = fine
        self.agent_xy = np.asarray(agent_xy, dtype=np.float64)

    def sample(self, raster: np.ndarray, binary: bool = True) -> np.ndarray:
        """The crop (`SIZE` x `SIZE`) of a world raster: for a boolean one, any pooled cell set (bilinear weight
        above 0); for a float one, the mean."""
        src = raster.astype(np.float32)
        out = cv2.remap(src, self.map_x, self.map_y, cv2.INTER_LINEAR, borderMode=cv2.BORDER_CONSTANT, borderValue=0)
        k = self.fine
        blocks = out.reshape(SIZE, k, SIZE, k)
        return (blocks.max(axis=(1, 3)) > 1e-3) if binary else blocks.mean(axis=(1, 3))

    def cell_of(self, xy: np.ndarray) -> np.ndarray:
        """Crop (row, col) of points (..., 2) of the crop's frame (may fall outside the crop)."""
        rel = (np.asarray(xy, dtype=np.float64) - self.agent_xy) / CELL_M + 0.5 * SIZE
        return np.floor(rel[..., ::-1]).astype(np.int64)


def pooled_layers(grid: OccupancyGrid, frontier: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The map's occupied, known-free and frontier cells pooled to `POOL_M` (any fine cell)."""
    k = max(1, round(POOL_M / grid.resolution))
    data = np.asarray(grid.data)
    return pool(data == OCCUPIED, k), pool(data == FREE, k), pool(np.asarray(frontier, dtype=bool), k)


def _dots(shape: tuple[int, int], cells: np.ndarray) -> np.ndarray:
    """A plane with a 3 x 3 dot at each of ``cells`` (rows, cols) inside it."""
    out = np.zeros(shape, dtype=np.float32)
    for r, c in np.asarray(cells, dtype=np.int64).reshape(-1, 2):
        if 0 <= r < shape[0] and 0 <= c < shape[1]:
            out[max(r - 1, 0) : r + 2, max(c - 1, 0) : c + 2] = 1.0
    return out


def map_input(
    grid: OccupancyGrid,
    frontier: np.ndarray,
    agent_xy: np.ndarray,
    start_xy: np.ndarray,
    goal_xy: np.ndarray | None,
    seen_xy: np.ndarray,
    unseen_share: float,
    goal_range_m: float,
    frame: Frame = Frame(),
    layers: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None,
) -> tuple[np.ndarray, CropSampler]:
    """The model's input (`CHANNELS`, `SIZE`, `SIZE`) float32 and the sampler that placed it.

    :param grid: the agent's map (its cells in the world frame); ``frontier`` its frontier cells (same shape).
    :param agent_xy: the agent's position, ``start_xy`` the episode's start, ``goal_xy`` where the goal was seen
        (None: not yet), ``seen_xy`` (n, 2) the objects seen and still to be moved: all in the world frame.
    :param unseen_share: the share of the objects still sought that were never seen (0..1).
    :param goal_range_m: the level's goal range (its upper bound, metres: every object lies this far from the goal).
    :param frame: the crop's frame in the world (`Frame`; the identity for HTP's odometry-frame maps).
    :param layers: `pooled_layers` of ``grid`` when the caller has them already.
    """
    occ, free, front = layers if layers is not None else pooled_layers(grid, frontier)
    pooled_res = grid.resolution * max(1, round(POOL_M / grid.resolution))
    agent = frame.from_world(np.asarray(agent_xy, dtype=np.float64)[:2])
    sampler = CropSampler(grid.origin, pooled_res, agent, frame)
    x = np.zeros((len(CHANNELS), SIZE, SIZE), dtype=np.float32)
    x[0] = sampler.sample(occ)
    x[1] = sampler.sample(free) & ~x[0].astype(bool)
    x[2] = sampler.sample(front)
    shape = (SIZE, SIZE)
    x[3] = _dots(shape, sampler.cell_of(agent))
    x[4] = _dots(shape, sampler.cell_of(frame.from_world(np.asarray(start_xy, dtype=np.float64)[:2])))
    if goal_xy is not None:
        x[5] = _dots(shape, sampler.cell_of(frame.from_world(np.asarray(goal_xy, dtype=np.float64)[:2])))
        x[7] = 1.0
    seen = np.asarray(seen_xy, dtype=np.float64).reshape(-1, 2)
    if len(seen):
        x[6] = _dots(shape, sampler.cell_of(frame.from_world(seen)))
    x[8] = float(np.clip(unseen_share, 0.0, 1.0))
    x[9] = float(goal_range_m) / GOAL_RANGE_SCALE_M
    return x, sampler


def object_distance(reachable: np.ndarray, origin: tuple[float, float], resolution: float, sought_xy) -> np.ndarray:
    """Geodesic metres from every cell of a ``reachable`` raster to the nearest of ``sought_xy`` (inf where
    unreachable; all inf when none is sought)."""
    out = np.full(reachable.shape, np.inf)
    pts = np.asarray(sought_xy, dtype=np.float64).reshape(-1, 2)
    if not len(pts) or not reachable.any():
        return out
    phi = np.ones(reachable.shape)
    cells = np.floor((pts - np.asarray(origin)) / resolution).astype(np.int64)[:, ::-1]
    placed = False
    free_cells = np.argwhere(reachable)
    for r, c in cells:
        if not (0 <= r < reachable.shape[0] and 0 <= c < reachable.shape[1] and reachable[r, c]):
            # An object stands on a cell the pooled grid calls blocked: the nearest reachable cell stands for it.
            r, c = free_cells[np.argmin(np.hypot(free_cells[:, 0] - r, free_cells[:, 1] - c))]
        phi[r, c] = -1.0
        placed = True
    if not placed:
        return out
    try:
        dist = skfmm.distance(np.ma.MaskedArray(phi, ~reachable), dx=resolution)
    except ValueError:
        return out
    return np.ma.filled(dist, np.inf).astype(np.float64) + 0.5 * resolution


def labels(
    distance_to_sought: np.ndarray, reachable: np.ndarray, explored: np.ndarray, resolution: float
) -> tuple[np.ndarray, np.ndarray]:
    """The object and area potentials (module docstring) on a world raster of ``resolution``.

    :param distance_to_sought: `object_distance` to the objects still sought.
    :param reachable: the true reachable cells; ``explored`` the cells the agent's map knows (free or occupied).
    """
    obj = np.clip(1.0 - distance_to_sought / OBJECT_SCALE_M, 0.0, 1.0)
    obj[~np.isfinite(distance_to_sought)] = 0.0
    r = max(1, round(AREA_RADIUS_M / resolution))
    disc = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * r + 1, 2 * r + 1)).astype(np.float32)
    disc /= disc.sum()
    hidden = (reachable & ~explored).astype(np.float32)
    area = cv2.filter2D(hidden, -1, disc, borderType=cv2.BORDER_CONSTANT)
    return obj.astype(np.float32), np.clip(area, 0.0, 1.0).astype(np.float32)


def known_cells(grid: OccupancyGrid) -> np.ndarray:
    """The cells ``grid`` knows (free or occupied)."""
    return np.asarray(grid.data) != UNKNOWN
