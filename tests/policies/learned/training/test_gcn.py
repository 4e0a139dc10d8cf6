"""`mjhot train gcn`: Q-learning in HTP for a hundred-odd steps runs, its loss fits a fixed target, a rerun
with a larger budget resumes, and the exported network reloads to the same choices."""

import json

import numpy as np
import pytest
import torch

from policies.learned.networks.gcn import GCNQNet, graph_input
from policies.learned.training import base
from policies.learned.training import gcn as gt
from tests.policies.learned.networks.test_gcn import _graph


def train(settings: gt.GCNTrainSettings, out) -> dict:
    return gt.GCNTrainer(settings, out).train(progress=False)


TINY = dict(
    composition="paper",
    distances=True,
    steps=150,
    episode_steps=75,
    decide_every=2,
    warmup=2,
    batch=2,
    target_every=5,
    epsilon_steps=60,
    val_episodes=0,
    held_decisions=True,
)


def test_the_td_loss_fits_a_fixed_target() -> None:
    torch.manual_seed(0)
    online, target = GCNQNet(feature_dim=8, hidden=16), GCNQNet(feature_dim=8, hidden=16)
    g = _graph()
    x, edge_index, mask = graph_input(g, 40, 100)
    s = gt.Decision(x, edge_index, mask, 1 * g.d + 3)
    batch = [(s, 1.0, 0.0, None), (gt.Decision(x, edge_index, mask, 3 * g.d + 7), -0.5, 0.9, s)]
    optim = torch.optim.Adam(online.parameters(), lr=1e-2)
    first = float(gt.td_loss(online, target, batch).detach())
    for _ in range(60):
        loss = gt.td_loss(online, target, batch)
        optim.zero_grad()
        loss.backward()
        optim.step()
    assert float(loss.detach()) < 0.05 * first
    # Each transition's Q-value is its own target (the rewards swapped between them would fit the other's): the
    # terminal one its reward; the other its reward plus the discounted best frontier Q_target of the next state.
    with torch.no_grad():
        q = online(torch.from_numpy(x), torch.from_numpy(edge_index)).reshape(-1)
        best = target(torch.from_numpy(x), torch.from_numpy(edge_index)).masked_fill(
            ~torch.from_numpy(mask), -torch.inf
        )
    assert abs(float(q[1 * g.d + 3]) - 1.0) < 0.1
    assert abs(float(q[3 * g.d + 7]) - (-0.5 + 0.9 * float(best.max()))) < 0.1


def test_the_actor_runs_the_composition_it_is_told() -> None:
    paper, colour = gt.GCNTrainSettings(composition="paper"), gt.GCNTrainSettings()
    assert paper.agent_config() == {"preset": "gcn", "encoder": "autoencoder", "scorer": "nearest_frontier"}
    assert colour.agent_config() == {"encoder": "autoencoder", "scorer": "nearest_frontier"}
    with pytest.raises(ValueError, match="unknown composition 'servo'"):
        gt.GCNTrainSettings(composition="servo")
    args = gt.GCNTrainer.build_parser().parse_args(["--distances", "--composition", "paper"])
    assert args.distances is True and args.composition == "paper"
    assert gt.GCNTrainer.build_parser().parse_args([]).distances is False
    assert gt.GCNTrainer.build_parser().parse_args(["--held-decisions"]).held_decisions is True


def test_train_resume_and_reload(tmp_path, monkeypatch) -> None:
    calls: list[dict] = []  # each invocation's code, as if HEAD had moved between the two invocations

    def invocation_code() -> dict:
        calls.append({"commit": f"c{len(calls)}", "dirty": False, "code_id": f"id{len(calls)}"})
        return calls[-1]

    monkeypatch.setattr(base, "invocation_code", invocation_code)
    first = train(gt.GCNTrainSettings(**TINY), tmp_path)
    assert first["finished"] and first["steps"] == 150 and first["updates"] > 0 and first["val"] is None
    rows = [json.loads(line) for line in (tmp_path / "train.jsonl").read_text().splitlines()]
    assert rows and all(0 <= r["found"] <= r["objects"] for r in rows) and any(r["loss"] is not None for r in rows)
    longer = gt.GCNTrainSettings(**{**TINY, "steps": 180, "val_episodes": 1, "val_per_house": 1})
    more = train(longer, tmp_path)
    assert more["steps"] == 180 and more["steps_this_run"] == 30  # resumed, not restarted
    for who in ("gcn", "nearest_frontier"):  # the card's figure, on the same val episode for both
        assert more["val"][who]["episodes"] == 1 and 0 <= more["val"][who]["found"] <= 6
    with pytest.raises(ValueError, match="other settings"):
        train(gt.GCNTrainSettings(**{**TINY, "lr": 1e-2}), tmp_path)

    from policies.htp.exploration import GCNScorer

    saved = torch.load(tmp_path / gt.GCNTrainer.CHECKPOINT, weights_only=True)
    net = GCNQNet(feature_dim=32, distances=True)
    net.load_state_dict(saved["online"])
    run = gt.GCNTrainer.of_run(tmp_path)
    dest = run.export("mjhot train gcn --steps 180", tmp_path / "card" / "gcn.md", dest=tmp_path / "gcn.pt")
    shipped = GCNScorer(checkpoint=str(dest))
    assert shipped.card["steps"] == 180 and shipped.card["val"]["dataset"] == "val_mini"
    assert [r["to"] for r in shipped.card["runs"]] == [150, 180] and shipped.card["cpu_inference_ms"] > 0
    # The code each invocation started with (taken once, when it started), not the export's: the card names
    # the first invocation's and the second's as a resumption.
    assert [r["code"]["commit"] for r in shipped.card["runs"]] == ["c0", "c1"]
    assert len(calls) == 3  # once per invocation, the refused third one's included: each takes it first
    assert shipped.card["code"] == {**calls[0], "commits": ["c0", "c1"]}
    assert "commit" not in shipped.card["machine"]  # the export's machine, not its code
    card = (tmp_path / "card" / "gcn.md").read_text()
    assert "code: commit c0, resumed at c1" in card
    assert f"- Checkpoint: `{dest.resolve()}`" in card  # written outside the package: its own path
    assert "mjhot train gcn --steps 180" in card and "| nearest frontier | 1 |" in card
    assert "distances to the frontiers, the learned closeness F_O and PPO object navigation" in card
    assert "a decision every 2 exploring steps, each held until the next" in card
    assert (tmp_path / "card" / "gcn_curve.png").stat().st_size > 0
    assert json.loads((tmp_path / "card" / "gcn.json").read_text())["checkpoint_bytes"] == dest.stat().st_size
    g = _graph(features=32)
    g.frontier_mask[:] = True
    g.representative[:] = g.node_xy[:, None, :] + 2.0
    pose = (1.0, 2.0, 0.0)
    q, q16 = net.eval().q_values(g, 40, 100, pose), shipped.net.q_values(g, 40, 100, pose)
    assert np.allclose(q, q16, atol=0.02 * (1 + np.abs(q).max()))
    assert np.argmax(q) == np.argmax(q16) or np.isclose(q.ravel()[np.argmax(q16)], q.max(), atol=1e-2)
