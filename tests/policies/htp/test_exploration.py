"""Exploration scorers: the nearest frontier by path (not straight-line) distance scores highest; random
scores are redrawn as configured; the explorer only ranks node-directions that have a frontier."""

from __future__ import annotations

import numpy as np

from mjhot.grid import FREE, OCCUPIED
from planners.egomap import EgoMap
from policies.htp.exploration import NearestFrontierScorer, RandomScorer
from policies.htp.graph import TopoGraph
from policies.htp.modules import StepContext
from tests.policies.htp.contexts import longhot_info, make_ctx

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


def test_the_oracle_scorer_heads_for_the_frontier_nearest_an_object_still_to_find() -> None:
    """Two frontiers at the same path distance: the oracle prefers the one the nearest sought object lies
    beyond (geodesic on the true grid), in the agent's odometry frame however it sits on the house's; an
    object the memory has discovered, or one held, is no longer sought; with none sought it scores as the
    nearest frontier; outside HTP (no privileged observations) it names what it needs."""
    import math
    from types import SimpleNamespace

    import pytest

    from mjhot.geodesic import GeodesicCache
    from mjhot.house import generate_house
    from mjhot.tasks.base import house_key
    from policies.htp.exploration import OracleScorer

    house = generate_house(2, "medium")
    rng = np.random.default_rng(0)
    robot, a, b, obj = house.sample_reachable(rng, 4)
    geo = GeodesicCache(house.grid, house.reachable)
    # The object lies nearer frontier a than b (redraw b until the two differ clearly).
    while abs(geo.distance(tuple(obj), tuple(a)) - geo.distance(tuple(obj), tuple(b))) < 2.0:
        b = house.sample_reachable(rng, 1)[0]
    near_obj = a if geo.distance(tuple(obj), tuple(a)) < geo.distance(tuple(obj), tuple(b)) else b
    # The odometry frame: the robot starts at the origin heading 0, while it truly stands at robot, heading 0.7.
    true_pose = np.array([*robot, 0.7])
    odom_pose = np.array([0.0, 0.0, 0.0])
    turn = -(true_pose[2] - odom_pose[2])
    back = np.array([[math.cos(turn), -math.sin(turn)], [math.sin(turn), math.cos(turn)]])

    g = TopoGraph(num_objects=K + 2, feature_dim=1)
    g.localise((0.0, 0.0, 0.0), 0)
    g.frontier_mask[0, 2] = g.frontier_mask[0, 5] = True
    g.representative[0, 2] = back @ (a - robot)
    g.representative[0, 5] = back @ (b - robot)
    objects = np.zeros((K + 2, 3))
    objects[:, :2] = house.sample_reachable(rng, K + 2)
    objects[:, 2] = 2.0  # targets delivered ...
    objects[0, :2], objects[0, 2] = obj, 0.0  # ... but target 0, on the floor
    objects[K, 2] = 1.0  # the container held
    scorer = OracleScorer()
    scorer.configure(SimpleNamespace(house=house.spec))
    scorer.nearest.scores = lambda ctx: np.where(g.frontier_mask, -3.0, -np.inf)  # equally far
    ctx = make_ctx(g, odom_pose, 10)
    with pytest.raises(ValueError, match="privileged"):
        scorer.scores(ctx)
    ctx.privileged = {
        "privileged/objects": objects,
        "privileged/pose": true_pose,
        "privileged/house": house_key(house),
    }
    known = np.zeros(K + 2, dtype=bool)
    known[K + 1] = True  # the goal is discovered: only target 0 is sought
    ctx.known = known
    s = scorer.scores(ctx)
    assert np.isneginf(s[~g.frontier_mask]).all()
    best = np.unravel_index(int(np.argmax(s)), s.shape)
    assert np.allclose(g.representative[best], back @ (near_obj - robot))
    assert s[best] == pytest.approx(-3.0 - geo.field(tuple(obj)).at_nearest(tuple(near_obj), 0.5), abs=1e-6)
    ctx.known = np.ones(K + 2, dtype=bool)  # everything discovered: the nearest frontier's scores
    assert np.array_equal(scorer.scores(ctx), np.where(g.frontier_mask, -3.0, -np.inf))


def test_the_region_prior_keeps_to_the_frontiers_the_objects_can_lie_beyond() -> None:
    """Before the goal is discovered a frontier loses ``weight`` per metre beyond 2 ``reach_m`` of the
    start (the first pose it scored from), after it per metre beyond ``reach_m`` of the goal's best view;
    inside the region it scores as the nearest frontier."""
    import pytest

    from policies.htp.exploration import RegionPriorScorer

    g = TopoGraph(num_objects=K + 2, feature_dim=1)
    g.localise((0.0, 0.0, 0.0), 0)
    g.frontier_mask[0, 0] = g.frontier_mask[0, 6] = True
    g.representative[0, 0] = (9.0, 0.0)  # 3 m beyond 2 x 3 m of the start
    g.representative[0, 6] = (-4.0, 0.0)  # inside it
    scorer = RegionPriorScorer(reach_m=3.0, weight=2.0)
    scorer.nearest.scores = lambda ctx: np.where(g.frontier_mask, -1.0, -np.inf)  # equally far
    ctx = make_ctx(g, np.zeros(3), 0)
    ctx.known = np.zeros(K + 2, dtype=bool)
    s = scorer.scores(ctx)
    assert s[0, 6] == -1.0 and s[0, 0] == pytest.approx(-1.0 - 2.0 * 3.0) and np.isneginf(s[0, 1:6]).all()
    ctx.pose = np.array([5.0, 0.0, 0.0])  # later, elsewhere: the start stays where it scored first
    assert scorer.scores(ctx)[0, 0] == pytest.approx(-7.0)
    g.closeness[0, 3, K + 1] = 0.9  # the goal, discovered, seen from node 0 at (8, 0)
    g.sightings[0, 3, K + 1] = (8.0, 0.0)
    ctx.known[K + 1] = True
    s = scorer.scores(ctx)
    assert s[0, 0] == -1.0 and s[0, 6] == pytest.approx(-1.0 - 2.0 * 9.0)
    scorer.reset()
    with pytest.raises(ValueError, match="reach_m"):
        RegionPriorScorer(reach_m=0.0)


def test_the_task_prior_takes_its_radius_from_the_level_and_keeps_to_it() -> None:
    """The level's goal range (its upper bound) around the start until the goal is discovered, then around the
    goal; a frontier outside the region is chosen only when none is left inside."""
    import dataclasses

    import pytest

    from policies.htp.exploration import TaskPriorScorer

    g = TopoGraph(num_objects=K + 2, feature_dim=1)
    g.localise((0.0, 0.0, 0.0), 0)
    g.frontier_mask[0, 0] = g.frontier_mask[0, 6] = True
    g.representative[0, 0] = (4.0, 0.0)  # 1 m beyond 3 m of the start
    g.representative[0, 6] = (-2.5, 0.0)  # inside
    scorer = TaskPriorScorer()
    near = np.where(g.frontier_mask, -1.0, -np.inf)
    near[0, 0] = -0.5  # the nearer one lies outside
    scorer.nearest.scores = lambda ctx: near
    ctx = make_ctx(g, np.zeros(3), 0)
    ctx.known = np.zeros(K + 2, dtype=bool)
    with pytest.raises(ValueError, match="configure"):
        scorer.scores(ctx)
    with pytest.raises(ValueError, match="goal range"):
        scorer.configure(dataclasses.replace(longhot_info(), goal_range=None))
    scorer.configure(dataclasses.replace(longhot_info(), goal_range=(2.0, 3.0)))
    s = scorer.scores(ctx)
    assert np.unravel_index(int(np.argmax(s)), s.shape) == (0, 6)
    assert s[0, 0] == pytest.approx(-0.5 - 1000.0 * 1.0)
    g.closeness[0, 3, K + 1] = 0.9  # the goal, discovered, seen at (5, 0): now the far frontier is inside
    g.sightings[0, 3, K + 1] = (5.0, 0.0)
    ctx.known[K + 1] = True
    s = scorer.scores(ctx)
    assert np.unravel_index(int(np.argmax(s)), s.shape) == (0, 0) and s[0, 6] == pytest.approx(-1.0 - 1000.0 * 4.5)
    g.frontier_mask[0, 0] = False  # only outside frontiers left: the nearest of them
    near[0, 0] = -np.inf
    assert np.unravel_index(int(np.argmax(scorer.scores(ctx))), s.shape) == (0, 6)
    assert longhot_info().goal_range == (2.0, 15.0)  # the standard set is of the default level


def test_the_potential_scorer_ranks_frontiers_by_the_networks_potentials(tmp_path) -> None:
    """The network's object potential at a frontier's cell (plus the area's, less the distance) is its score;
    the level's goal range must reach it from the environment."""
    import dataclasses

    import pytest
    import torch

    from planners.egomap import EgoMap
    from policies.htp.exploration import PotentialScorer
    from policies.learned.networks.potential import PotentialNet
    from policies.learned.potential import CHANNELS, SIZE
    from policies.learned.store import pack, save

    net = PotentialNet(len(CHANNELS), 4, 2)
    path = tmp_path / "potential.pt"
    save(path, pack("potential", net, {"in_channels": len(CHANNELS), "width": 4, "outputs": 2}, {"command": "t"}))
    scorer = PotentialScorer(checkpoint=str(path), area_weight=0.0, distance_weight=0.0, commit=0.0)
    seen: list[np.ndarray] = []

    def fake(x):  # object potential rising to the east (+x: the start's heading), recording the input
        seen.append(x.numpy())
        out = torch.zeros((1, 2, SIZE, SIZE))
        out[0, 0] = torch.linspace(0.0, 1.0, SIZE)[None, :]
        return out

    scorer.net = fake
    amap = EgoMap(longhot_info().camera)
    amap.reset((0.0, 0.0))
    g = TopoGraph(num_objects=K + 2, feature_dim=1)
    g.localise((0.0, 0.0, 0.0), 0)
    g.frontier_mask[0, 0] = g.frontier_mask[0, 6] = True
    g.representative[0, 0] = (4.0, 0.0)  # east
    g.representative[0, 6] = (-4.0, 0.0)  # west
    ctx = make_ctx(g, np.zeros(3), 0, amap=amap)
    ctx.known = np.zeros(K + 2, dtype=bool)
    with pytest.raises(ValueError, match="goal range"):
        scorer.scores(ctx)
    scorer.configure(dataclasses.replace(longhot_info(), goal_range=(2.0, 15.0)))
    s = scorer.scores(ctx)
    assert np.unravel_index(int(np.argmax(s)), s.shape) == (0, 0) and np.isneginf(s[0, 1:6]).all()
    assert s[0, 0] == pytest.approx(0.5 + 10 / (SIZE - 1), abs=0.02) and s[0, 6] < 0.5
    assert seen and seen[0].shape == (1, len(CHANNELS), SIZE, SIZE) and seen[0][0, 9].max() == pytest.approx(0.5)
    scorer.reset()  # a new episode starts facing west: the crop turns with the start, east is now worse
    ctx = make_ctx(g, np.array([0.0, 0.0, np.pi]), 1, amap=amap)
    ctx.known = np.zeros(K + 2, dtype=bool)
    s = scorer.scores(ctx)
    assert np.unravel_index(int(np.argmax(s)), s.shape) == (0, 6)
