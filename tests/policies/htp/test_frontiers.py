"""Frontier parents (section 4.2): new frontiers get (current node, theta-1/theta/theta+1 by their bearing),
existing ones keep theirs; a node-direction's representative is its frontier nearest their centre."""

from __future__ import annotations

import math

import numpy as np

from mjhot.grid import FREE, OCCUPIED, UNKNOWN, OccupancyGrid
from policies.htp.frontiers import FrontierTracker, TrackedFrontier
from policies.htp.graph import TopoGraph


def _room() -> OccupancyGrid:
    """A 2 m free square (1.5..3.5) walled in, on a 5 m x 5 m grid at 5 cm."""
    g = OccupancyGrid.empty((0.0, 0.0), (100, 100), 0.05, OCCUPIED)
    g.data[30:70, 30:70] = FREE
    return g


def _set(g: OccupancyGrid, x0: float, x1: float, y0: float, y1: float, value: int) -> None:
    c0, c1 = round(x0 / 0.05), round(x1 / 0.05)
    r0, r1 = round(y0 / 0.05), round(y1 / 0.05)
    g.data[r0:r1, c0:c1] = value


def _parents(frontiers: list[TrackedFrontier]) -> dict[tuple[int, int], list[TrackedFrontier]]:
    out: dict[tuple[int, int], list[TrackedFrontier]] = {}
    for f in frontiers:
        out.setdefault(f.parent, []).append(f)
    return out


def _near(frontiers: list[TrackedFrontier], xy: tuple[float, float]) -> TrackedFrontier:
    return min(frontiers, key=lambda f: float(np.hypot(*(f.centroid - np.asarray(xy)))))


def test_new_frontiers_get_the_current_node_and_the_direction_by_bearing() -> None:
    grid = _room()
    _set(grid, 3.5, 4.0, 2.2, 2.8, UNKNOWN)  # east, dead ahead (bearing 0)
    _set(grid, 2.7, 3.3, 3.5, 4.0, UNKNOWN)  # north-east (bearing ~58 deg: clamped to theta + 1)
    _set(grid, 2.7, 3.3, 1.0, 1.5, UNKNOWN)  # south-east (bearing ~ -58 deg: theta - 1)
    graph = TopoGraph(num_objects=6, feature_dim=1, l_th=0.5)
    tracker = FrontierTracker(min_size=10)
    tracker.reset(grid.shape)
    pose = np.array([2.5, 2.5, 0.0])
    loc = graph.localise(pose, 0)
    found = tracker.update(grid, (0, 0), loc, pose, graph)
    assert len(found) == 3 and all(f.new for f in found)
    assert _near(found, (3.5, 2.5)).parent == (0, 0)
    assert _near(found, (3.0, 3.5)).parent == (0, 1)
    assert _near(found, (3.0, 1.5)).parent == (0, 11)
    assert set(map(tuple, np.argwhere(graph.frontier_mask))) == {(0, 0), (0, 1), (0, 11)}

    # The robot moves to a new node facing north; the east frontier recedes a little (the same frontier),
    # and a new one opens to the north.
    _set(grid, 3.5, 3.6, 2.2, 2.8, FREE)
    _set(grid, 1.7, 2.3, 3.5, 4.0, UNKNOWN)
    pose2 = np.array([2.0, 2.0, math.pi / 2])
    loc2 = graph.localise(pose2, 1)
    assert (loc2.node, loc2.direction) == (1, 3)
    found2 = tracker.update(grid, (0, 0), loc2, pose2, graph)
    east = _near(found2, (3.6, 2.5))
    assert east.centroid[0] > 3.5 and not east.new and east.parent == (0, 0)
    assert _near(found2, (3.0, 3.5)).parent == (0, 1)
    north = _near(found2, (2.0, 3.5))
    assert north.new and north.parent == (1, 3)


def test_the_representative_is_the_frontier_nearest_the_centre_of_its_group() -> None:
    graph = TopoGraph(num_objects=6, feature_dim=1)
    graph.localise((0, 0, 0), 0)
    tracker = FrontierTracker()
    pts = [(0.0, 0.0), (1.0, 0.0), (5.0, 0.0)]  # centre (2, 0): (1, 0) is nearest
    tracker.frontiers = [TrackedFrontier(np.array(p), np.array(p), 12, (0, 4), True) for p in pts]
    tracker.frontiers.append(TrackedFrontier(np.array([9.0, 9.0]), np.array([9.0, 9.0]), 12, (0, 5), True))
    tracker._write_graph(graph)
    np.testing.assert_allclose(graph.representative[0, 4], [1.0, 0.0])
    np.testing.assert_allclose(graph.representative[0, 5], [9.0, 9.0])
    assert graph.frontier_mask[0].tolist() == [j in (4, 5) for j in range(12)]


def test_banned_frontiers_are_left_out() -> None:
    grid = _room()
    _set(grid, 3.5, 4.0, 2.2, 2.8, UNKNOWN)
    graph = TopoGraph(num_objects=6, feature_dim=1)
    tracker = FrontierTracker()
    tracker.reset(grid.shape)
    pose = np.array([2.5, 2.5, 0.0])
    loc = graph.localise(pose, 0)
    (f,) = tracker.update(grid, (0, 0), loc, pose, graph)
    tracker.ban(f.point)
    assert tracker.update(grid, (0, 0), loc, pose, graph) == []
    assert not graph.frontier_mask.any()


def test_the_fast_finder_agrees_with_the_planners_one() -> None:
    from planners.frontiers import find_frontiers
    from policies.htp.frontiers import find_frontiers_fast

    grid = _room()
    _set(grid, 3.5, 4.0, 2.2, 2.8, UNKNOWN)
    _set(grid, 2.7, 3.3, 3.5, 4.0, UNKNOWN)
    _set(grid, 2.0, 2.3, 1.0, 1.5, UNKNOWN)  # 6 cells: below min_size
    _set(grid, 1.0, 1.5, 1.5, 3.5, UNKNOWN)  # the whole west wall
    grid.data[50, 40] = OCCUPIED  # something to keep the body away from
    for robot in ((2.5, 2.5), None):
        ref = find_frontiers(grid, 10, 0.18, robot)
        fast = find_frontiers_fast(grid, 10, 0.18, robot)
        assert [f.size for f in fast] == [f.size for f in ref]
        for a, b in zip(fast, ref, strict=True):
            assert a.reachable == b.reachable
            np.testing.assert_allclose(a.centroid, b.centroid, atol=0.03)
            np.testing.assert_allclose(a.representative, b.representative, atol=0.08)
    # Walled off from the robot: not reachable.
    walled = _room()
    _set(walled, 3.5, 4.0, 2.2, 2.8, UNKNOWN)
    walled.data[30:70, 55] = OCCUPIED
    (f,) = find_frontiers_fast(walled, 10, 0.18, (2.0, 2.5))
    assert not f.reachable
    (g,) = find_frontiers_fast(walled, 10, 0.18, (3.2, 2.5))
    assert g.reachable


def _reference_fast(grid: OccupancyGrid, min_size: int, radius: float, robot_xy, factor: int = 2) -> list:
    """find_frontiers_fast as first written: the same clustering, then a loop over clusters choosing each
    one's representative (the standable cell nearest its centroid, else the nearest cell)."""
    import cv2

    from planners.frontiers import Frontier, frontier_mask, standable_cells

    mask = frontier_mask(grid)
    rr, cc = np.nonzero(mask)
    if rr.size == 0:
        return []
    f = factor
    h, w = mask.shape
    hc, wc = -(-h // f), -(-w // f)
    coarse = np.zeros((hc, wc), dtype=np.uint8)
    coarse[rr // f, cc // f] = 1
    _, labels = cv2.connectedComponents(coarse, connectivity=8, ltype=cv2.CV_32S)
    lab = labels[rr // f, cc // f]
    keep = np.bincount(lab)[lab] >= min_size
    rr, cc, lab = rr[keep], cc[keep], lab[keep]
    standable = standable_cells(grid, radius)
    ok = standable[rr, cc]
    if robot_xy is not None:
        pad = np.zeros((hc * f, wc * f), dtype=bool)
        pad[:h, :w] = standable
        pooled = pad.reshape(hc, f, wc, f).any(axis=(1, 3)).astype(np.uint8)
        _, comp = cv2.connectedComponents(pooled, connectivity=4, ltype=cv2.CV_32S)
        r, c = (int(v) // f for v in grid.world_to_cell(np.asarray(robot_xy, dtype=np.float64)))
        mine = comp[r, c] if 0 <= r < hc and 0 <= c < wc else 0
        ok &= (comp[rr // f, cc // f] == mine) & (mine > 0)
    out = []
    for label in np.unique(lab):
        sel = lab == label
        cells = np.stack([rr[sel], cc[sel]], axis=-1)
        cen = cells.mean(axis=0)
        d2 = ((cells - cen) ** 2).sum(axis=1)
        good = ok[sel]
        i = int(np.argmin(np.where(good, d2, np.inf))) if good.any() else int(np.argmin(d2))
        out.append(
            Frontier(cells, int(sel.sum()), grid.cell_to_world(cen), grid.cell_to_world(cells[i]), bool(good.any()))
        )
    out.sort(key=lambda fr: -fr.size)
    return out


def test_the_fast_finder_picks_what_a_loop_over_clusters_picks() -> None:
    """On partly revealed offices (many frontiers of every shape), the vectorised representative choice, and
    the same search on precomputed layers, give exactly the clusters a per-cluster loop gives."""
    from planners.frontiers import frontier_mask, standable_cells
    from planners.synthetic import office_grid
    from policies.htp.frontiers import find_frontiers_fast

    rng = np.random.default_rng(21)
    truth = office_grid(rng, size=(16.0, 12.0), room_width=(3.5, 5.0), furniture=30)
    free = np.argwhere(truth.data == FREE)
    for trial in range(4):
        seen = np.zeros(truth.shape, dtype=bool)
        rows, cols = np.indices(truth.shape)
        for r, c in free[rng.choice(len(free), 6 + 3 * trial, replace=False)]:
            seen |= (rows - r) ** 2 + (cols - c) ** 2 < rng.integers(15, 50) ** 2
        grid = OccupancyGrid(np.where(seen, truth.data, UNKNOWN).astype(np.int8), truth.origin, truth.resolution)
        robot = grid.cell_to_world(free[rng.integers(len(free))])
        for at in (robot, None):
            ref = _reference_fast(grid, 10, 0.35, at)
            layers = (frontier_mask(grid), standable_cells(grid, 0.35))
            for fast in (
                find_frontiers_fast(grid, 10, 0.35, at),
                find_frontiers_fast(grid, 10, 0.35, at, layers=layers),
            ):
                assert len(fast) == len(ref) > 3
                for a, b in zip(fast, ref, strict=True):
                    assert a.size == b.size and a.reachable == b.reachable
                    np.testing.assert_array_equal(np.sort(a.cells, axis=0), np.sort(b.cells, axis=0))
                    np.testing.assert_array_equal(a.centroid, b.centroid)
                    np.testing.assert_array_equal(a.representative, b.representative)
