"""Exploration scorers: the nearest frontier by path (not straight-line) distance scores highest; random
scores are redrawn as configured; the explorer only ranks node-directions that have a frontier."""

from __future__ import annotations

import numpy as np

from mjhot.grid import FREE, OCCUPIED
from planners.egomap import EgoMap
from policies.htp.exploration import NearestFrontierScorer, RandomScorer
from policies.htp.graph import TopoGraph
from policies.htp.modules import StepContext
from tests.policies.htp.contexts import make_ctx

K = 4


def _ctx(graph: TopoGraph, amap: EgoMap, pose, t: int) -> StepContext:
    return make_ctx(graph, pose, t, amap=amap)


def _room_map() -> EgoMap:
    """A free 8 m x 4 m room around the origin, split by a wall at x = 1 except for a gap at the top."""
    amap = EgoMap(size_m=20.0)
    amap.reset((0.0, 0.0))
    grid = amap.grid
    rc = grid.world_to_cell(np.array([[-4.0, -2.0], [4.0, 2.0]]))
    (r0, c0), (r1, c1) = rc
    grid.data[r0:r1, c0:c1] = FREE
    wall_c = int(grid.world_to_cell(np.array([1.0, 0.0]))[1])
    gap_r = int(grid.world_to_cell(np.array([0.0, 1.2]))[0])
    grid.data[r0:gap_r, wall_c : wall_c + 2] = OCCUPIED
    amap.explored_box = (r0, c0, r1, c1)
    amap.invalidate()  # cells written directly: the map's frontier and standable layers must hear of it
    return amap


def test_nearest_frontier_ranks_by_path_distance() -> None:
    amap = _room_map()
    g = TopoGraph(num_objects=K + 2, feature_dim=1)
    g.localise((0.0, -1.0, 0.0), 0)
    g.frontier_mask[0, 0] = g.frontier_mask[0, 6] = True
    g.representative[0, 0] = (1.8, -1.0)  # 1.8 m away in a straight line, but behind the wall
    g.representative[0, 6] = (-3.0, -1.0)  # 3 m away, in the open
    scorer = NearestFrontierScorer(commit=0.0)
    scores = scorer.scores(_ctx(g, amap, (0.0, -1.0, 0.0), 0))
    assert np.isfinite(scores[0, [0, 6]]).all() and np.isinf(np.delete(scores[0], [0, 6])).all()
    assert scores[0, 6] > scores[0, 0]  # the detour through the gap makes the east one farther
    assert 2.8 < -scores[0, 6] < 3.4  # about the 3 m straight run
    assert -scores[0, 0] > 3.5


def test_the_chosen_frontier_keeps_a_bonus() -> None:
    amap = _room_map()
    g = TopoGraph(num_objects=K + 2, feature_dim=1)
    g.localise((-1.0, -1.0, 0.0), 0)
    g.frontier_mask[0, 3] = g.frontier_mask[0, 9] = True
    g.representative[0, 3] = (-1.0, 0.9)
    g.representative[0, 9] = (-1.0, -1.9)  # nearer: chosen first
    scorer = NearestFrontierScorer(commit=1.0)
    first = scorer.scores(_ctx(g, amap, (-1.0, -1.0, 0.0), 0))
    assert np.argmax(first[0]) == 9
    # Half-way, the other one is a bit nearer, but not by the committed metre.
    later = scorer.scores(_ctx(g, amap, (-1.0, -0.4, 0.0), 1))
    assert np.argmax(later[0]) == 9


def test_random_scores_are_redrawn_as_configured() -> None:
    amap = _room_map()
    g = TopoGraph(num_objects=K + 2, feature_dim=1)
    g.localise((0.0, 0.0, 0.0), 0)
    g.frontier_mask[0, [1, 4, 7]] = True
    every = RandomScorer(redraw_every=1, seed=3)
    once = RandomScorer(redraw_every=0, seed=3)
    a = [every.scores(_ctx(g, amap, (0, 0, 0), t))[0, [1, 4, 7]] for t in range(3)]
    b = [once.scores(_ctx(g, amap, (0, 0, 0), t))[0, [1, 4, 7]] for t in range(3)]
    assert not np.allclose(a[0], a[1]) and not np.allclose(a[1], a[2])
    assert np.allclose(b[0], b[1]) and np.allclose(b[1], b[2])
    assert all(((0 <= x) & (x < 1)).all() for x in a + b)
    assert np.isinf(every.scores(_ctx(g, amap, (0, 0, 0), 3))[0, 0])
