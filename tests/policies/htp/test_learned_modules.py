"""HTP with the learned modules (policies.learned): the registries build them from a checkpoint, the agent
runs with them, and a checkpoint for another K is refused by name."""

import numpy as np
import pytest

from mjhot.env import make_longhot_env
from mjhot.episodes.dataset import load_dataset
from policies.htp.agent import HTPCNN, HTPGCN, HTPAgent, HTPPotential
from policies.learned import store
from policies.learned.networks.gcn import GCNQNet
from policies.learned.networks.perception import AutoEncoder, ClosenessCNN, ExplorationCNN
from policies.learned.networks.potential import PotentialNet
from policies.learned.potential import CHANNELS


@pytest.fixture(scope="module")
def untrained(tmp_path_factory) -> dict:
    """Untrained checkpoints (the wiring is under test, not the weights)."""
    import torch

    torch.manual_seed(0)
    folder = tmp_path_factory.mktemp("ckpt")
    card = {"train_data": {"resolution": 64}}
    made = {
        "closeness": (ClosenessCNN(4, 64), {"k": 4, "resolution": 64}),
        "exploration": (ExplorationCNN(64), {"resolution": 64}),
        "autoencoder": (AutoEncoder(), {"latent": 32, "size": 64}),
        "closeness_k2": (ClosenessCNN(2, 64), {"k": 2, "resolution": 64}),
        "gcn": (GCNQNet(32, 12, 16), {"feature_dim": 32, "directions": 12, "hidden": 16}),
        "potential": (PotentialNet(len(CHANNELS), 4, 2), {"in_channels": len(CHANNELS), "width": 4, "outputs": 2}),
    }
    paths = {}
    for key, (model, kwargs) in made.items():
        name = key.split("_")[0]
        paths[key] = folder / f"{key}.pt"
        store.save(paths[key], store.pack(name, model, kwargs, card))
    return {k: str(v) for k, v in paths.items()}


def _config(paths: dict, closeness: str = "closeness") -> dict:
    return {
        "encoder": {"name": "autoencoder", "checkpoint": paths["autoencoder"]},
        "closeness": {"name": "cnn", "checkpoint": paths[closeness]},
        "scorer": {"name": "cnn", "checkpoint": paths["exploration"]},
    }


def test_htp_cnn_runs_on_learned_modules(untrained) -> None:
    ep = load_dataset("val_mini").episodes[0]
    env = make_longhot_env(episodes=[ep])
    try:
        agent = HTPCNN(_config(untrained))
        assert [type(m).__name__ for m in (agent.encoder, agent.closeness_source, agent.scorer)] == [
            "AutoEncoderEncoder",
            "CNNCloseness",
            "CNNScorer",
        ]
        agent.configure(env.task.env_info())
        ts = env.reset()
        for _ in range(20):
            ts = env.step(agent(ts))
        g = agent.graph
        assert g is not None and g.features.shape[-1] == 32
        assert not g.features.any()  # the CNN scorer reads no node features, so F_A is not run
        closeness = agent.ctx.closeness
        assert closeness.shape == (6,) and ((0 <= closeness) & (closeness <= 1)).all()
        scores = g.exploration
        assert scores.shape == g.frontier_mask.shape and np.isfinite(scores[g.frontier_mask]).all()
        assert np.isneginf(scores[~g.frontier_mask]).all()
    finally:
        env.close()


def test_the_encoder_runs_for_a_scorer_that_reads_the_features(untrained) -> None:
    from policies.htp.exploration import GCNScorer
    from policies.learned.networks.gcn import GCNQNet

    ep = load_dataset("val_mini").episodes[0]
    env = make_longhot_env(episodes=[ep])
    try:
        agent = HTPAgent({"encoder": {"name": "autoencoder", "checkpoint": untrained["autoencoder"]}})
        agent.scorer = GCNScorer(net=GCNQNet(feature_dim=32, hidden=16).eval())
        agent.configure(env.task.env_info())
        ts = env.reset()
        for _ in range(12):
            ts = env.step(agent(ts))
        g = agent.graph
        seen = np.abs(g.features).sum(axis=-1) > 0  # node-directions a frame was encoded at
        assert seen.any() and np.isfinite(g.features).all()
    finally:
        env.close()


def _scores_frontiers_only(agent, env) -> None:
    """Configured by the environment, ``agent`` runs 12 steps and scores every frontier and nothing else."""
    agent.configure(env.task.env_info())
    ts = env.reset()
    for _ in range(12):
        ts = env.step(agent(ts))
    g = agent.graph
    assert np.isfinite(g.exploration[g.frontier_mask]).all() and np.isneginf(g.exploration[~g.frontier_mask]).all()


def test_htp_gcn_is_the_paper_composition_with_the_gcn_scorer(untrained) -> None:
    ep = load_dataset("val_mini").episodes[0]
    env = make_longhot_env(episodes=[ep])
    config = {**_config(untrained), "scorer": {"name": "gcn", "checkpoint": untrained["gcn"]}}
    try:
        agent = HTPGCN(config)
        names = [type(m).__name__ for m in (agent.encoder, agent.closeness_source, agent.scorer, agent.object_nav)]
        assert names == ["AutoEncoderEncoder", "CNNCloseness", "GCNScorer", "PPOObjectNav"]
        _scores_frontiers_only(agent, env)
    finally:
        env.close()
    with pytest.raises(ValueError, match="htp-gcn is HTP with the gcn scorer"):
        HTPGCN({**config, "scorer": "nearest_frontier"})


def test_htp_potential_is_the_paper_composition_with_the_potential_scorer(untrained) -> None:
    ep = load_dataset("val_mini").episodes[0]
    env = make_longhot_env(episodes=[ep])
    config = {
        "closeness": {"name": "cnn", "checkpoint": untrained["closeness"]},
        "scorer": {"name": "potential", "checkpoint": untrained["potential"]},
    }
    try:
        agent = HTPPotential(config)
        names = [type(m).__name__ for m in (agent.closeness_source, agent.scorer, agent.object_nav)]
        assert names == ["CNNCloseness", "PotentialScorer", "PPOObjectNav"]
        _scores_frontiers_only(agent, env)  # the goal range reaches the scorer from the environment
    finally:
        env.close()
    with pytest.raises(ValueError, match="htp-potential is HTP with the potential scorer"):
        HTPPotential({**config, "scorer": "nearest_frontier"})


def test_a_closeness_cnn_for_another_k_is_refused(untrained) -> None:
    ep = load_dataset("val_mini").episodes[0]
    env = make_longhot_env(episodes=[ep])
    try:
        agent = HTPAgent(_config(untrained, "closeness_k2"))
        agent.configure(env.task.env_info())
        ts = env.reset()
        with pytest.raises(ValueError, match="trained for K = 2 targets, this episode has K = 4"):
            agent(ts)
    finally:
        env.close()


def test_htp_cnn_keeps_its_scorer(untrained) -> None:
    with pytest.raises(ValueError, match="htp-cnn is HTP with the cnn scorer"):
        HTPCNN({**_config(untrained), "scorer": "nearest_frontier"})


def test_cnn_scores_come_from_the_frame_facing_each_node_direction(untrained) -> None:
    """A TURN does not rewrite a faced node-direction from a side sector (which made the robot turn back
    and forth between two frontiers), and the last choice keeps its commitment bonus."""
    from dataclasses import replace

    ep = load_dataset("val_mini").episodes[0]
    env = make_longhot_env(episodes=[ep])
    try:
        agent = HTPCNN(_config(untrained))
        agent.configure(env.task.env_info())
        ts = env.reset()
        for _ in range(agent.full_turn + 2):  # the initial scan faces every direction of node 0
            ts = env.step(agent(ts))
        scorer, ctx = agent.scorer, agent.ctx
        node, d = ctx.loc.node, ctx.graph.d
        assert {(node, j) for j in range(d)} <= scorer._faced
        before = dict(scorer._scores)
        theta = (ctx.loc.direction + 3) % d
        dark = replace(ctx, loc=replace(ctx.loc, direction=theta), rgb=np.zeros_like(ctx.rgb))
        scorer.scores(dark)
        changed = {key for key in before if scorer._scores[key] != before[key]}
        assert changed <= {(node, theta)}, changed  # only the faced one may change; the sides are kept
        out = scorer.scores(dark)
        chosen = scorer._last_choice
        assert chosen is not None and np.isfinite(out[chosen])
        scorer.commit = 0.0
        assert scorer.scores(dark)[chosen] == pytest.approx(out[chosen] - 0.05)
    finally:
        env.close()


def test_cnn_scores_lose_the_distance_weight_per_metre(untrained) -> None:
    """A node-direction's score is the CNN's minus distance_weight per metre of path distance: a better score
    farther away wins only by more than the weight times the extra distance; the default is the weight
    experiments/tune_distance_weight.py --scorer cnn chose on val houses."""
    import json
    from inspect import signature
    from pathlib import Path

    from policies.htp.exploration import CNNScorer
    from policies.htp.graph import TopoGraph
    from tests.policies.htp.contexts import make_ctx

    tuned = json.loads((Path(__file__).resolve().parents[3] / "docs/results/val/tune_htp_cnn.json").read_text())
    assert (
        tuned["dataset"] == "val_mini" and signature(CNNScorer).parameters["distance_weight"].default == tuned["chosen"]
    )
    with pytest.raises(ValueError, match="distance_weight"):
        CNNScorer(untrained["exploration"], distance_weight=-1.0)
    g = TopoGraph(num_objects=6, feature_dim=8)
    g.localise((0.0, 0.0, 0.0), 0)
    g.frontier_mask[0, 1] = g.frontier_mask[0, 5] = True
    ctx = make_ctx(g, (0.0, 0.0, 0.0), 1)
    for weight, winner in ((0.2, (0, 1)), (0.05, (0, 5))):
        scorer = CNNScorer(untrained["exploration"], distance_weight=weight, commit=0.0)
        scorer.net = lambda rgb, depth: np.zeros(3)  # the current frame scores its sectors 0
        scorer._faced |= {(0, 1), (0, 5)}
        scorer._scores.update({(0, 1): 0.2, (0, 5): 0.6})  # the far frontier scores 0.4 more ...
        scorer.nearest.scores = lambda ctx: np.where(
            g.frontier_mask, np.array([[0, -1, 0, 0, 0, -5, 0, 0, 0, 0, 0, 0]]), -np.inf
        )
        out = scorer.scores(ctx)  # ... and lies 4 m farther: 0.8 at 0.2 per metre, 0.2 at 0.05
        assert out[0, 1] == pytest.approx(0.2 - weight * 1) and out[0, 5] == pytest.approx(0.6 - weight * 5)
        assert scorer._last_choice == winner
