"""The GCN scorer's input and network: node features and both-way edges from HTP's graph, Q-values that
follow the graph (relabelling the nodes relabels the Q-values; an edge changes its ends' values), and the
scorer's masking and epsilon."""

import numpy as np
import pytest
import torch

from policies.htp.graph import TopoGraph
from policies.learned.networks.gcn import GCNQNet, graph_input, input_dim


def _graph(features: int = 8) -> TopoGraph:
    g = TopoGraph(num_objects=6, feature_dim=features)
    for t, xy in enumerate([(0.0, 0.0), (3.0, 0.0), (6.0, 0.0), (6.0, 3.0)]):
        g.localise((*xy, 0.0), 10 * t)
    rng = np.random.default_rng(0)
    g.features[:] = rng.normal(size=g.features.shape)
    g.frontier_mask[1, 3] = g.frontier_mask[3, 0] = g.frontier_mask[3, 7] = True
    return g


def test_graph_input_holds_features_age_mask_and_both_way_edges() -> None:
    g = _graph()
    x, edge_index, mask = graph_input(g, t=40, max_steps=100)
    assert x.shape == (4, input_dim(8, 12)) == (4, 12 * 8 + 1 + 12) and x.dtype == np.float32
    assert np.array_equal(x[:, : 12 * 8], g.features.reshape(4, -1))
    assert np.allclose(x[:, 12 * 8], (40 - np.array([0, 10, 20, 30])) / 100)  # time since the last visit
    assert np.array_equal(x[:, -12:].astype(bool), g.frontier_mask) and np.array_equal(mask, g.frontier_mask)
    pairs = set(map(tuple, edge_index.T.tolist()))
    assert {(0, 1), (1, 0), (1, 2), (2, 1), (2, 3), (3, 2)} == pairs


def test_the_distance_features_measure_from_the_robot() -> None:
    g = _graph()
    g.representative[1, 3] = (3.0, 4.0)
    g.representative[3, 0] = g.representative[3, 7] = (6.0, 13.0)
    x, _, mask = graph_input(g, 40, 100, pose=(0.0, 0.0, 1.0))
    plain, _, _ = graph_input(g, 40, 100)
    assert x.shape == (4, input_dim(8, 12, distances=True)) == (4, plain.shape[1] + 12 + 1)
    assert np.array_equal(x[:, : plain.shape[1]], plain)
    to_frontier, to_node = x[:, plain.shape[1] : -1], x[:, -1]
    assert np.isclose(to_frontier[1, 3], 0.5) and np.isclose(to_frontier[3, 7], np.hypot(6, 13) / 10)
    assert np.all(to_frontier[~mask] == 0)  # no frontier, no distance (and no NaN)
    assert np.allclose(to_node, np.array([0.0, 3.0, 6.0, np.hypot(6, 3)]) / 10)
    net = GCNQNet(feature_dim=8, hidden=16, distances=True).eval()
    with pytest.raises(ValueError, match="pose"):
        net.q_values(g, 40, 100)
    near, far = net.q_values(g, 40, 100, (0.0, 0.0, 0.0)), net.q_values(g, 40, 100, (6.0, 3.0, 0.0))
    assert near.shape == (4, 12) and not np.allclose(near, far)


def test_q_values_follow_the_graph() -> None:
    torch.manual_seed(0)
    net = GCNQNet(feature_dim=8, hidden=16).eval()
    g = _graph()
    x, edge_index, _ = graph_input(g, 40, 100)
    with torch.no_grad():
        q = net(torch.from_numpy(x), torch.from_numpy(edge_index)).numpy()
        assert q.shape == (4, 12)
        perm = np.array([2, 0, 3, 1])  # new node i is old node perm[i]
        inverse = np.argsort(perm)
        q_perm = net(torch.from_numpy(x[perm]), torch.from_numpy(inverse[edge_index])).numpy()
        assert np.allclose(q_perm, q[perm], atol=1e-5)
        extra = np.concatenate([edge_index, [[0, 3], [3, 0]]], axis=1)  # a loop closure between nodes 0 and 3
        q_extra = net(torch.from_numpy(x), torch.from_numpy(extra)).numpy()
    assert not np.allclose(q_extra[0], q[0]) and not np.allclose(q_extra[3], q[3])
    assert np.allclose(net.q_values(g, 40, 100), q, atol=1e-6)


def test_the_scorer_masks_node_directions_without_a_frontier() -> None:
    import dataclasses

    from policies.htp.exploration import GCNScorer
    from tests.policies.htp.contexts import make_ctx

    torch.manual_seed(0)
    g = _graph()
    ctx = dataclasses.replace(make_ctx(g, (6.0, 3.0, 0.0), 40), max_steps=100)
    scorer = GCNScorer(net=GCNQNet(feature_dim=8, hidden=16).eval())
    s = scorer.scores(ctx)
    assert np.isfinite(s[g.frontier_mask]).all() and np.isneginf(s[~g.frontier_mask]).all()
    assert scorer.last_choice == tuple(int(v) for v in np.unravel_index(np.argmax(s), s.shape))
    random = GCNScorer(net=scorer.net, epsilon=1.0, seed=1)
    assert np.isfinite(random.scores(ctx)[g.frontier_mask]).all() and random.explored
    with pytest.raises(ValueError, match="encoder='autoencoder'"):
        GCNScorer(net=GCNQNet(feature_dim=32)).scores(ctx)


def test_the_scorer_takes_the_distance_weight_off_the_q_values() -> None:
    """A Q-value loses distance_weight per metre of path distance (as HTP-CNN's score does): a better
    Q-value farther away wins only by more than the weight times the extra distance; epsilon's random
    scores are left as drawn; the default is the weight experiments/tune_distance_weight.py --scorer gcn chose
    on val houses."""
    import dataclasses
    import json
    from inspect import signature
    from pathlib import Path

    from policies.htp.exploration import GCNScorer
    from tests.policies.htp.contexts import make_ctx

    tuned = json.loads((Path(__file__).resolve().parents[4] / "docs/results/val/tune_htp_gcn.json").read_text())
    assert tuned["dataset"] == "val_mini" and tuned["scorer"] == "gcn"
    assert signature(GCNScorer).parameters["distance_weight"].default == tuned["chosen"]
    net = GCNQNet(feature_dim=8, hidden=16).eval()
    with pytest.raises(ValueError, match="distance_weight"):
        GCNScorer(net=net, distance_weight=-0.1)
    g = _graph()
    ctx = dataclasses.replace(make_ctx(g, (6.0, 3.0, 0.0), 40), max_steps=100)
    q = np.zeros((g.num_nodes, g.d))
    q[1, 3], q[3, 0], q[3, 7] = 0.5, 0.1, 0.0  # the far frontier (node 1) has the best Q-value ...
    net.q_values = lambda *args: q
    metres = np.zeros_like(q)
    metres[1, 3], metres[3, 0], metres[3, 7] = 6.0, 1.0, 1.0  # ... and lies 5 m farther
    for weight, winner in ((0.0, (1, 3)), (0.05, (1, 3)), (0.1, (3, 0))):
        scorer = GCNScorer(net=net, distance_weight=weight, commit=0.0)
        scorer.nearest.scores = lambda ctx: np.where(g.frontier_mask, -metres, -np.inf)
        s = scorer.scores(ctx)
        assert s[g.frontier_mask] == pytest.approx((q - weight * metres)[g.frontier_mask])
        assert scorer.last_choice == winner
    random = GCNScorer(net=net, epsilon=1.0, distance_weight=0.1, seed=3)
    drawn = random.scores(ctx)
    assert random.explored and ((drawn[g.frontier_mask] >= 0) & (drawn[g.frontier_mask] < 1)).all()


def test_a_held_choice_is_kept_until_the_next_decision() -> None:
    """With ``hold``, a choice (epsilon's random one here) is kept for that many calls while its frontier
    lasts, and epsilon is drawn only when the scorer chooses afresh; without it, every call chooses."""
    import dataclasses

    from policies.htp.exploration import GCNScorer
    from tests.policies.htp.contexts import make_ctx

    g = _graph()
    g.frontier_mask[0, :] = g.frontier_mask[2, :] = True  # many frontiers: random choices differ
    ctx = dataclasses.replace(make_ctx(g, (6.0, 3.0, 0.0), 40), max_steps=100)
    net = GCNQNet(feature_dim=8, hidden=16).eval()
    with pytest.raises(ValueError, match="hold"):
        GCNScorer(net=net, hold=-1)
    held = GCNScorer(net=net, epsilon=1.0, hold=3, seed=0)
    choices, decided = [], []
    for _ in range(7):
        s = held.scores(ctx)
        choices.append(held.last_choice)
        decided.append(held.decided)
        assert held.last_choice == tuple(int(v) for v in np.unravel_index(np.argmax(s), s.shape))
        assert np.isneginf(s[~g.frontier_mask]).all()
    assert decided == [True, False, False, True, False, False, True]
    assert choices[0] == choices[1] == choices[2] and choices[3] == choices[4] == choices[5]
    assert len(set(choices)) > 1  # the draws at the decisions differ
    g.frontier_mask[held.last_choice] = False  # the held frontier is gone: a fresh choice at once
    held.scores(ctx)
    assert held.decided and g.frontier_mask[held.last_choice]
    every = GCNScorer(net=net, epsilon=1.0, seed=0)
    for _ in range(3):
        every.scores(ctx)
        assert every.decided
