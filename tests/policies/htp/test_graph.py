"""The topological graph builder: nodes every l_th, 12 direction bins, edges, visits, closeness memory."""

from __future__ import annotations

import math

import numpy as np
import pytest

from policies.htp.graph import TopoGraph, direction_angle, direction_bin


def _graph(**kw) -> TopoGraph:
    return TopoGraph(num_objects=6, feature_dim=3, **kw)


def test_direction_binning_to_the_nearest_of_twelve() -> None:
    deg = math.radians
    assert direction_bin(0.0) == 0
    assert direction_bin(deg(14.9)) == 0
    assert direction_bin(deg(15.1)) == 1
    assert direction_bin(deg(-14.9)) == 0
    assert direction_bin(deg(-15.1)) == 11
    assert direction_bin(deg(90)) == 3
    assert direction_bin(deg(180)) == 6
    assert direction_bin(deg(-90)) == 9
    assert direction_bin(deg(359)) == 0
    assert direction_bin(deg(3 * 360 + 61)) == 2
    for j in range(12):
        assert direction_bin(direction_angle(j)) == j


def test_a_node_is_added_once_the_robot_is_farther_than_l_th_from_every_node() -> None:
    g = _graph()
    xs = np.arange(0.0, 4.51, 0.25)
    created = []
    for t, x in enumerate(xs):
        loc = g.localise((x, 0.0, 0.0), t)
        if loc.new_node:
            created.append(x)
    # 0 m, then the first pose beyond 2 m of node 0 (2.25), then beyond 2 m of node 1 (4.5).
    assert created == [0.0, 2.25, 4.5]
    np.testing.assert_allclose(g.node_xy, [[0, 0], [2.25, 0], [4.5, 0]])
    # Exactly 2 m away is not "farther than" 2 m.
    h = _graph()
    h.localise((0, 0, 0), 0)
    assert not h.localise((2.0, 0, 0), 1).new_node
    assert h.localise((2.01, 0, 0), 2).new_node


def test_localisation_is_to_the_nearest_node_and_edges_follow_transitions() -> None:
    g = _graph()
    g.localise((0, 0, 0), 0)
    g.localise((2.5, 0, 0), 1)  # node 1, edge 0-1
    g.localise((2.5, 2.5, 0), 2)  # node 2, edge 1-2
    assert g.edges == {(0, 1), (1, 2)}
    loc = g.localise((0.4, 0.3, math.pi / 2), 3)  # back near node 0: edge 2-0 (a transition, not a new node)
    assert (loc.node, loc.direction, loc.new_node, loc.previous_node) == (0, 3, False, 2)
    assert g.edges == {(0, 1), (1, 2), (0, 2)}
    g.localise((0.5, 0.2, 0), 4)  # staying on node 0 adds nothing
    assert len(g.edges) == 3
    assert g.neighbours(0) == [1, 2]
    assert g.last_visit.tolist() == [4, 1, 2]


def test_features_and_closeness_are_stored_per_node_direction() -> None:
    g = _graph()
    f = np.array([1.0, 2.0, 3.0])
    g.update((0, 0, math.radians(60)), 0, feature=f, closeness=np.array([0.5, 0, 0, 0, 0, 0.2]))
    np.testing.assert_allclose(g.features[0, 2], f)
    assert g.closeness[0, 2, 0] == pytest.approx(0.5)
    # "max": a later view without the object does not erase the better one...
    g.update((0.1, 0, math.radians(60)), 1, closeness=np.zeros(6))
    assert g.closeness[0, 2, 0] == pytest.approx(0.5)
    g.update((0.1, 0, math.radians(60)), 2, closeness=np.array([0.7, 0, 0, 0, 0, 0]))
    assert g.best_closeness(0) == (0, 2, pytest.approx(0.7))
    g.forget(0, 0, 2)
    assert g.best_closeness(0)[2] == 0.0
    # ... while the paper's "overwrite" keeps only the latest view.
    h = _graph(update_rule="overwrite")
    h.update((0, 0, 0), 0, closeness=np.array([0.5, 0, 0, 0, 0, 0]))
    h.update((0, 0, 0), 1, closeness=np.zeros(6))
    assert h.closeness[0, 0, 0] == 0.0


def test_bad_arguments() -> None:
    with pytest.raises(ValueError, match="update_rule"):
        _graph(update_rule="mean")
    with pytest.raises(ValueError, match="l_th"):
        _graph(l_th=0.0)


def test_sightings_follow_the_closeness_they_came_with() -> None:
    g = _graph()
    where = np.full((6, 2), np.nan)
    where[0] = (4.0, 1.0)
    g.update((0, 0, 0), 0, closeness=np.array([0.3, 0, 0, 0, 0, 0]), positions=where)
    np.testing.assert_allclose(g.sighting(0, 0, 0), [4.0, 1.0])
    assert g.sighting(1, 0, 0) is None
    where[0] = (4.2, 1.1)
    g.update((0, 0, 0), 1, closeness=np.array([0.2, 0, 0, 0, 0, 0]), positions=where)  # worse view: kept
    np.testing.assert_allclose(g.sighting(0, 0, 0), [4.0, 1.0])
    g.update((0, 0, 0), 2, closeness=np.array([0.6, 0, 0, 0, 0, 0]), positions=where)  # better view: taken
    np.testing.assert_allclose(g.sighting(0, 0, 0), [4.2, 1.1])
    g.forget(0)
    assert g.sighting(0, 0, 0) is None
