"""Sampled episodes satisfy Table 1 when their geodesics are recomputed with another algorithm.

The check uses 8-connected Dijkstra (scikit-image's MCP_Geometric) instead of the sampler's fast marching;
the two differ by the grid metric (8-connected paths run up to ~8% long) and half a cell, hence the
tolerances. The default run checks a few episodes per level; `-m slow` checks 500.
"""

import numpy as np
import pytest
from skimage.graph import MCP_Geometric

from mjhot.episodes.levels import LEVELS
from mjhot.episodes.sampling import EpisodeSamplingError, sample_episode
from mjhot.geodesic import GeodesicCache
from mjhot.house import generate_house
from mjhot.tasks.rules import PICK_RADIUS

SIZE_FOR = {"default": "medium", "hard": "large", "harder": "large"}


def _dijkstra(house, xy):
    costs = np.where(house.reachable, 1.0, np.inf)
    mcp = MCP_Geometric(costs, fully_connected=True)
    rc = tuple(int(v) for v in house.grid.world_to_cell(xy))
    dist, _ = mcp.find_costs([rc])
    return dist * house.grid.resolution


def _at(dist, house, xy):
    r, c = (int(v) for v in house.grid.world_to_cell(xy))
    return float(dist[r, c])


def check_episode(house, ep, level):
    lo, hi = level.goal_range
    slack_lo, slack_hi = 0.15, 0.15  # metres, plus the metric's relative error below
    d_goal = _dijkstra(house, ep.goal)
    for what, p in [
        *((f"object {i}", o) for i, o in enumerate(ep.objects)),
        ("container", ep.container),
        ("start", ep.start[:2]),
    ]:
        d = _at(d_goal, house, p)
        assert lo - slack_lo <= d <= hi * 1.09 + slack_hi, (ep.episode_id, what, d)
    fields = [_dijkstra(house, o) for o in ep.objects]
    for i in range(ep.k):
        others = [_at(fields[j], house, ep.objects[i]) for j in range(ep.k) if j != i]
        if not others:
            continue
        assert min(others) >= level.obj_dist_min - slack_lo, (ep.episode_id, i, others)
        assert min(others) <= level.obj_dist_max * 1.09 + slack_hi, (ep.episode_id, i, others)
    for p in (ep.container, ep.start[:2]):
        for q in [*ep.objects, ep.goal]:
            assert np.hypot(p[0] - q[0], p[1] - q[1]) > PICK_RADIUS
    assert house.is_reachable(np.array([ep.goal, ep.container, ep.start[:2], *ep.objects])).all()


def _sweep(level_name, n):
    level = LEVELS[level_name]
    done = 0
    seed = 0
    while done < n:
        house = generate_house(2_000_000 + seed, SIZE_FOR[level_name])
        cache = GeodesicCache(house.grid, house.reachable)
        rng = np.random.default_rng(seed)
        for j in range(min(5, n - done)):
            ep = sample_episode(house, level, 4, rng, f"t-{seed}-{j}", cache)
            check_episode(house, ep, level)
            done += 1
        seed += 1


@pytest.mark.parametrize("level", sorted(LEVELS))
def test_sampled_episodes_meet_their_level(level):
    _sweep(level, 2)


@pytest.mark.slow
@pytest.mark.timeout(2400)  # 15 min each for hard and harder under -n 2
@pytest.mark.parametrize("level", sorted(LEVELS))
def test_five_hundred_episodes_per_level_meet_their_level(level):
    _sweep(level, 500)


def test_reference_path_visits_container_then_closest_objects():
    house = generate_house(2_000_000, "medium")
    cache = GeodesicCache(house.grid, house.reachable)
    ep = sample_episode(house, LEVELS["default"], 4, np.random.default_rng(3), "r", cache)
    here = ep.container
    total = cache.distance(ep.start[:2], ep.container)
    remaining = list(range(4))
    for expected in ep.reference_order:
        dists = {i: cache.distance(here, ep.objects[i]) for i in remaining}
        assert expected == min(dists, key=dists.get)
        total += dists[expected]
        here = ep.objects[expected]
        remaining.remove(expected)
    total += cache.distance(here, ep.goal)
    assert ep.reference_path_length == pytest.approx(total)


def test_a_small_house_cannot_host_the_harder_level(monkeypatch):
    import mjhot.episodes.sampling as sampling

    monkeypatch.setattr(sampling, "MAX_GOAL_TRIES", 3)  # the error path, not the search: 3 goals are enough
    house = generate_house(2_000_000, "small")
    with pytest.raises(EpisodeSamplingError, match="use larger houses"):
        sample_episode(house, LEVELS["harder"], 8, np.random.default_rng(0), "x")
