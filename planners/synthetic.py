"""Synthetic maps and an analytic depth camera, for tests and benchmarks that need no simulator.

* :func:`office_grid` -- a long building with a corridor and rooms off it (like the house generator's
  "large" class), internal doors between neighbours, furniture boxes kept clear of doors;
* :func:`tree_house_grid` -- rooms made by recursive splits with one door per split (a tree of rooms: a
  long way round, the hard case for sampling planners);
* :func:`maze_grid` -- a perfect maze; :func:`boxes_grid` -- random boxes in an open hall;
* :func:`render_depth` -- planar depth of a scene made of vertical prisms (one height per cell) over a
  floor, by MuJoCo's camera convention, for the mapping tests.

Generation loops over rooms/maze cells (tens to thousands), never over grid cells.
"""

from __future__ import annotations

import numpy as np

from mjhot.grid import FREE, OCCUPIED, OccupancyGrid

WALL_HEIGHT = 2.5


def _walls_outline(data: np.ndarray, w: int) -> None:
    data[:w, :] = OCCUPIED
    data[-w:, :] = OCCUPIED
    data[:, :w] = OCCUPIED
    data[:, -w:] = OCCUPIED


def _place_boxes(
    data: np.ndarray,
    rng: np.random.Generator,
    count: int,
    size_cells: tuple[int, int],
    keep_clear: np.ndarray | None,
) -> None:
    """Drop ``count`` axis-aligned boxes, skipping any that would touch ``keep_clear`` cells."""
    rows, cols = data.shape
    placed, tries = 0, 0
    while placed < count and tries < 20 * count:
        tries += 1
        bh, bw = rng.integers(size_cells[0], size_cells[1] + 1, size=2)
        r = int(rng.integers(0, rows - bh))
        c = int(rng.integers(0, cols - bw))
        if keep_clear is not None and keep_clear[r : r + bh, c : c + bw].any():
            continue
        data[r : r + bh, c : c + bw] = OCCUPIED
        placed += 1


def office_grid(
    rng: np.random.Generator,
    size: tuple[float, float] = (45.0, 25.0),
    resolution: float = 0.05,
    wall: float = 0.1,
    corridor: float = 2.0,
    room_width: tuple[float, float] = (3.5, 7.0),
    door_width: tuple[float, float] = (0.9, 1.1),
    side_door_prob: float = 0.3,
    furniture: int = 60,
) -> OccupancyGrid:
    """A corridor along x with rooms on both sides, each with a door onto it, plus some side doors."""
    res = resolution
    cols, rows = round(size[0] / res), round(size[1] / res)
    data = np.zeros((rows, cols), dtype=np.int8)
    w = max(round(wall / res), 1)
    _walls_outline(data, w)
    clear = np.zeros_like(data, dtype=bool)  # door approaches that furniture must leave free
    cw = round(corridor / res)
    c_lo = int(rng.integers(rows // 3, 2 * rows // 3 - cw))
    c_hi = c_lo + cw
    data[c_lo - w : c_lo, :] = OCCUPIED
    data[c_hi : c_hi + w, :] = OCCUPIED
    clear[c_lo - w : c_hi + w, :] = True
    approach = round(0.8 / res)

    def door(n_cells: int) -> int:
        return round(rng.uniform(*door_width) / res) if n_cells > 0 else 0

    for r0, r1, corridor_row in ((w, c_lo - w, c_lo - w), (c_hi + w, rows - w, c_hi)):
        # Split this side into rooms along x.
        xs = [w]
        while True:
            nxt = xs[-1] + round(rng.uniform(*room_width) / res)
            if nxt > cols - w - round(room_width[0] / res):
                break
            xs.append(nxt)
        xs.append(cols - w)
        for i in range(1, len(xs) - 1):
            data[r0:r1, xs[i] : xs[i] + w] = OCCUPIED
        for i in range(len(xs) - 1):
            a, b = xs[i] + (w if i > 0 else 0), xs[i + 1]
            dw = door(b - a)
            g = int(rng.integers(a + 5, max(b - dw - 5, a + 6)))
            data[corridor_row : corridor_row + w, g : g + dw] = FREE
            lo, hi = max(corridor_row - approach, 0), min(corridor_row + w + approach, rows)
            clear[lo:hi, g : g + dw] = True
            if i + 1 < len(xs) - 1 and rng.random() < side_door_prob:  # door to the next room
                dw = door(r1 - r0)
                gr = int(rng.integers(r0 + 5, max(r1 - dw - 5, r0 + 6)))
                data[gr : gr + dw, xs[i + 1] : xs[i + 1] + w] = FREE
                clear[gr : gr + dw, max(xs[i + 1] - approach, 0) : xs[i + 1] + w + approach] = True
    _place_boxes(data, rng, furniture, (round(0.3 / res), round(1.4 / res)), clear)
    return OccupancyGrid(data, (0.0, 0.0), res)


def tree_house_grid(
    rng: np.random.Generator,
    size: tuple[float, float] = (45.0, 25.0),
    resolution: float = 0.05,
    wall: float = 0.1,
    door: float = 0.9,
    min_room: float = 4.0,
    furniture: int = 40,
) -> OccupancyGrid:
    """Rooms by recursive splitting, one door in each split wall: every room reachable, no loops."""
    res = resolution
    cols, rows = round(size[0] / res), round(size[1] / res)
    data = np.zeros((rows, cols), dtype=np.int8)
    w = max(round(wall / res), 1)
    _walls_outline(data, w)
    dc = round(door / res)
    m = round(min_room / res)
    clear = np.zeros_like(data, dtype=bool)
    approach = round(0.8 / res)
    stack = [(0, rows, 0, cols)]
    while stack:
        r0, r1, c0, c1 = stack.pop()
        if max(r1 - r0, c1 - c0) < 2 * m:
            continue
        vertical = (c1 - c0) >= (r1 - r0)
        lo, hi = (c0 + m, c1 - m) if vertical else (r0 + m, r1 - m)
        # A new wall must not run into an earlier door's approach (it would narrow that door).
        for _ in range(20):
            k = int(rng.integers(lo, hi))
            band = clear[r0:r1, k : k + w] if vertical else clear[k : k + w, c0:c1]
            if not band.any():
                break
        else:
            continue
        if vertical:
            data[r0:r1, k : k + w] = OCCUPIED
            g = int(rng.integers(r0 + w + 2, r1 - dc - w - 2))
            data[g : g + dc, k : k + w] = FREE
            clear[g : g + dc, max(k - approach, 0) : k + w + approach] = True
            stack += [(r0, r1, c0, k), (r0, r1, k + w, c1)]
        else:
            data[k : k + w, c0:c1] = OCCUPIED
            g = int(rng.integers(c0 + w + 2, c1 - dc - w - 2))
            data[k : k + w, g : g + dc] = FREE
            clear[max(k - approach, 0) : k + w + approach, g : g + dc] = True
            stack += [(r0, k, c0, c1), (k + w, r1, c0, c1)]
    _place_boxes(data, rng, furniture, (round(0.3 / res), round(1.2 / res)), clear)
    return OccupancyGrid(data, (0.0, 0.0), res)


def maze_grid(
    rng: np.random.Generator,
    cells: tuple[int, int] = (8, 12),
    passage: float = 1.0,
    resolution: float = 0.05,
    wall: float = 0.1,
) -> OccupancyGrid:
    """A perfect maze (randomised depth-first search) of ``cells`` (rows, cols) passages."""
    res = resolution
    p = round(passage / res)
    w = max(round(wall / res), 1)
    n_r, n_c = cells
    rows, cols = n_r * (p + w) + w, n_c * (p + w) + w
    data = np.full((rows, cols), OCCUPIED, dtype=np.int8)
    for i in range(n_r):
        for j in range(n_c):
            data[w + i * (p + w) : w + i * (p + w) + p, w + j * (p + w) : w + j * (p + w) + p] = FREE
    seen = np.zeros(cells, dtype=bool)
    stack = [(0, 0)]
    seen[0, 0] = True
    while stack:
        i, j = stack[-1]
        nbrs = [
            (i + di, j + dj)
            for di, dj in ((1, 0), (-1, 0), (0, 1), (0, -1))
            if 0 <= i + di < n_r and 0 <= j + dj < n_c and not seen[i + di, j + dj]
        ]
        if not nbrs:
            stack.pop()
            continue
        ni, nj = nbrs[int(rng.integers(len(nbrs)))]
        seen[ni, nj] = True
        # Knock down the wall between (i, j) and (ni, nj).
        r = w + min(i, ni) * (p + w) + (p if ni != i else 0)
        c = w + min(j, nj) * (p + w) + (p if nj != j else 0)
        if ni != i:
            data[r : r + w, w + j * (p + w) : w + j * (p + w) + p] = FREE
        else:
            data[w + i * (p + w) : w + i * (p + w) + p, c : c + w] = FREE
        stack.append((ni, nj))
    return OccupancyGrid(data, (0.0, 0.0), res)


def boxes_grid(
    rng: np.random.Generator,
    size: tuple[float, float] = (12.0, 8.0),
    resolution: float = 0.05,
    count: int = 25,
    box: tuple[float, float] = (0.3, 1.5),
) -> OccupancyGrid:
    """An open walled hall with ``count`` random boxes."""
    res = resolution
    data = np.zeros((round(size[1] / res), round(size[0] / res)), dtype=np.int8)
    _walls_outline(data, max(round(0.1 / res), 1))
    _place_boxes(data, rng, count, (round(box[0] / res), round(box[1] / res)), None)
    return OccupancyGrid(data, (0.0, 0.0), res)


def random_free_points(grid: OccupancyGrid, rng: np.random.Generator, count: int, clearance: float = 0.3) -> np.ndarray:
    """``count`` world points at cell centres at least ``clearance`` from any occupied cell."""
    ok = np.argwhere(grid.clearance() >= clearance)
    if ok.shape[0] == 0:
        raise ValueError("no cell has the requested clearance")
    return grid.cell_to_world(ok[rng.integers(0, ok.shape[0], count)])


def heights_from_grid(grid: OccupancyGrid, height: float = WALL_HEIGHT) -> np.ndarray:
    """A prism height per cell: ``height`` where occupied, 0 (floor) elsewhere."""
    return np.where(grid.data == OCCUPIED, height, 0.0)


def render_depth(
    heights: np.ndarray,
    origin: tuple[float, float],
    resolution: float,
    pose: tuple[float, float, float, float],
    width: int,
    height: int,
    fovy_deg: float,
    far: float = 10.0,
    step: float = 0.005,
) -> np.ndarray:
    """Planar depth (metres along the optical axis) of prisms ``heights[row, col]`` standing on a floor.

    MuJoCo's convention: pixel row 0 is the top; ``f = (H/2) / tan(fovy/2)``; the ray of pixel ``(u, v)``
    is forward + ``(u - (W-1)/2)/f`` right + ``((H-1)/2 - v)/f`` up. The camera at ``pose = (x, y, z,
    yaw)`` looks horizontally along ``yaw``. Pixels that hit nothing within ``far`` read ``far`` (as an
    empty MuJoCo pixel reads the far plane). Obstacle hits are exact to within ``step`` along the ray.
    """
    x, y, z, yaw = pose
    f = (height / 2.0) / np.tan(np.deg2rad(fovy_deg) / 2.0)
    ru = (np.arange(width) - (width - 1) / 2.0) / f  # right offset per unit depth
    rv = ((height - 1) / 2.0 - np.arange(height)) / f  # up offset per unit depth
    fwd = np.array([np.cos(yaw), np.sin(yaw)])
    right = np.array([np.sin(yaw), -np.cos(yaw)])
    # March each column's horizontal ray; depth delta at horizontal distance t is t / sqrt(1 + ru^2).
    scale = np.sqrt(1.0 + ru**2)
    t = np.arange(1, int(np.ceil(far * scale.max() / step)) + 1) * step  # (K,)
    dirs = (fwd[None, :] + ru[:, None] * right[None, :]) / scale[:, None]  # (W, 2)
    px = x + dirs[:, 0, None] * t[None, :]
    py = y + dirs[:, 1, None] * t[None, :]
    col = np.floor((px - origin[0]) / resolution).astype(np.int64)
    row = np.floor((py - origin[1]) / resolution).astype(np.int64)
    inside = (row >= 0) & (row < heights.shape[0]) & (col >= 0) & (col < heights.shape[1])
    h = np.full(px.shape, -np.inf)
    h[inside] = heights[row[inside], col[inside]]
    h[h <= 0.0] = -np.inf  # the floor is handled exactly below
    delta = t[None, :] / scale[:, None]  # (W, K) planar depth at each sample
    slope = (h - z) / delta  # a ray with up-slope rv is inside the prism at sample k iff rv < slope
    running = np.maximum.accumulate(slope, axis=1)  # first k with slope > rv == first k with running > rv
    depth = np.full((height, width), far)
    for u in range(width):  # one searchsorted per image column
        k = np.searchsorted(running[u], rv, side="right")
        hit = k < t.size
        d = np.full(height, np.inf)
        d[hit] = delta[u, k[hit]]
        depth[:, u] = d
    with np.errstate(divide="ignore"):
        floor = np.where(rv < 0, z / -rv, np.inf)[:, None]
    depth = np.minimum(depth, floor)
    return np.minimum(depth, far).astype(np.float32)
