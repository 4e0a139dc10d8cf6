"""The potential model's input and labels: the crop is centred on the agent in the start's frame, whatever the
maps' frame; a wall survives any rotation; the object potential falls with the geodesic distance (a wall between
counts) and the area potential with what is already explored. Exploration on maps: deterministic, objects are
seen only in view and in sight, and every sample's labels sit on its frontier cells."""

from __future__ import annotations

import math

import numpy as np
import pytest

from mjhot.episodes.levels import get_level
from mjhot.episodes.sampling import sample_episode
from mjhot.grid import FREE, OCCUPIED, UNKNOWN, OccupancyGrid
from mjhot.house import generate_house
from policies.learned.explore_sim import MapEpisode
from policies.learned.potential import (
    CELL_M,
    CHANNELS,
    SIZE,
    Frame,
    labels,
    map_input,
    object_distance,
)


def _grid() -> OccupancyGrid:
    data = np.full((400, 400), UNKNOWN, dtype=np.int8)  # 20 m at 5 cm, origin (-10, -10)
    data[150:250, 150:250] = FREE
    data[150:250, 260] = OCCUPIED  # a wall 0.5 m east of the free square, one cell thick
    return OccupancyGrid(data, (-10.0, -10.0), 0.05)


def test_the_crop_is_centred_on_the_agent_in_the_starts_frame() -> None:
    grid = _grid()
    frontier = np.zeros(grid.shape, dtype=bool)
    args = (grid, frontier, np.zeros(2), np.zeros(2), np.array([3.0, 0.0]), np.zeros((0, 2)), 0.5, 15.0)
    x, sampler = map_input(*args)
    assert x.shape == (len(CHANNELS), SIZE, SIZE)
    c = SIZE // 2
    assert x[3, c, c] == 1.0 and x[3].sum() == 9  # the agent's dot at the centre
    assert x[1, c, c] == 1.0 and x[0, c, c] == 0.0  # free under it
    # The wall at x = 3.05 m lies 7 or 8 cells east of the centre, along +x (the start's heading 0).
    wall = np.flatnonzero(x[0][c])
    assert wall.size and set(wall - c) <= {7, 8}
    assert x[5, c, c + 7 : c + 9].any() and x[7].min() == 1.0 and x[8].max() == 0.5
    assert x[9].max() == pytest.approx(0.5)  # 15 m of the 30 m scale
    # Headed north at the start: the same wall now lies below the centre (the crop's -y: the agent's right).
    turned, _ = map_input(*args[:-1], 15.0, frame=Frame(0.0, 0.0, math.pi / 2))
    rows = np.flatnonzero(turned[0][:, c])
    assert rows.size and set(c - rows) <= {8, 9}  # rows grow with y: east of the agent is -y in its frame
    # Any angle: the one-cell wall stays unbroken along its length in the crop.
    tilted, _ = map_input(*args[:-1], 15.0, frame=Frame(0.0, 0.0, 0.3))
    assert tilted[0].sum() >= 0.8 * x[0].sum()
    assert sampler.cell_of(np.array([0.0, 0.0])).tolist() == [c, c]
    assert sampler.cell_of(np.array([CELL_M, 0.0])).tolist() == [c, c + 1]


def test_the_potentials_follow_the_way_round_a_wall_and_what_is_left_to_see() -> None:
    reach = np.ones((50, 50), dtype=bool)  # 10 m at 0.2 m
    reach[10:50, 25] = False  # a wall from y = 2 m up, open below it
    dist = object_distance(reach, (0.0, 0.0), 0.2, [(7.0, 9.0)])
    behind = dist[45, 20]  # (4.1, 9.1): 3 m from the object in a straight line, through the wall
    assert behind > 13.0  # round the wall's foot at y = 2 m (about 14.6 m); 2.9 m in a straight line
    obj, area = labels(dist, reach, np.zeros_like(reach), 0.2)
    assert obj[45, 30] > obj[45, 20] > 0.0 and 0 <= obj.min() and obj.max() <= 1
    explored = np.zeros_like(reach)
    explored[:, :30] = True
    _, area2 = labels(dist, reach, explored, 0.2)
    assert area2[25, 5] < 1e-6 and area2[25, 45] > 0.05 and area[25, 5] > 0.4
    assert np.isinf(object_distance(reach, (0.0, 0.0), 0.2, np.zeros((0, 2)))).all()


@pytest.fixture(scope="module")
def house_and_episode():
    house = generate_house(3, "small")
    episode = sample_episode(house, get_level("default"), 4, np.random.default_rng(0), "test-potential")
    return house, episode


def test_exploring_on_maps_repeats_itself_and_labels_its_frontiers(house_and_episode) -> None:
    house, episode = house_and_episode
    runs = []
    for _ in range(2):
        run = MapEpisode(house, episode, "nearest", np.random.default_rng(5))
        runs.append((run, list(run.play(every=10, max_moves=120))))
    (a, sa), (b, sb) = runs
    assert a.moves == b.moves and len(sa) == len(sb) >= 3 and a.seen.tolist() == b.seen.tolist()
    assert all(np.array_equal(p.x, q.x) and np.array_equal(p.y, q.y) for p, q in zip(sa, sb, strict=True))
    for s in sa:
        assert s.mask.any() and np.array_equal(s.mask, s.x[2] > 0)
        assert (s.y[:, ~s.mask] == 0).all() and 0 <= s.y.min() and s.y.max() <= 1
    assert a.seen.any()  # a small house: something comes into view within 120 moves
    # An object behind the agent or beyond 4.5 m is not seen, one in front in the open is.
    run = MapEpisode(house, episode, "random", np.random.default_rng(0))
    cam = np.asarray(run.ego.camera_pose(run.pose)[:2])
    yaw = float(run.pose[2])
    ahead = cam + 1.0 * np.array([math.cos(yaw), math.sin(yaw)])
    behind = cam - 1.0 * np.array([math.cos(yaw), math.sin(yaw)])
    far = cam + 6.0 * np.array([math.cos(yaw), math.sin(yaw)])
    if house.is_reachable(ahead):
        assert run._visible(cam, yaw, ahead)
    assert not run._visible(cam, yaw, behind) and not run._visible(cam, yaw, far)
    with pytest.raises(ValueError, match="exploration policy"):
        MapEpisode(house, episode, "greedy", np.random.default_rng(0))
