"""`mjhot train potential`: a house's shard is written once and read back checked; a run resumes its data and
its epochs, ships a checkpoint the scorer loads, and its network learns the object potential better than the
frontiers' mean does, and not with the labels shuffled."""

from __future__ import annotations

import json

import numpy as np
import pytest

from policies.learned.potential import CHANNELS, SIZE
from policies.learned.training import potential as pt


def test_a_house_is_explored_into_one_checked_shard(tmp_path) -> None:
    index = 3  # a small house (sizes in turn large, medium, large, small)
    _, n, _ = pt.make_house_shard(("train", index, 0, 10, 40, str(tmp_path)))
    path = pt.shard_path(tmp_path, "train", index)
    assert path.name == "small-3.npz" and n >= 2
    x, y, meta = pt.read_house_shard(path)
    assert x.shape == (n, len(CHANNELS), SIZE, SIZE) and y.shape == (n, 2, SIZE, SIZE)
    assert meta["split"] == "train" and meta["policy"] in ("nearest", "random", "prior") and meta["moves"] <= 40
    assert set(np.unique(x[:, :7])) <= {0.0, 1.0} and (y[:, :, x[0, 2] == 0][:1] == 0).all()
    again = tmp_path / "again"
    pt.make_house_shard(("train", index, 0, 10, 40, str(again)))
    assert np.array_equal(pt.read_house_shard(pt.shard_path(again, "train", index))[0], x)  # deterministic
    bad = tmp_path / "bad.npz"
    np.savez(bad, x=x.astype(np.uint8), y=y, meta=np.array(json.dumps({**meta, "format": 99})))
    with pytest.raises(ValueError, match="format-1 potential shard"):
        pt.read_house_shard(bad)


@pytest.mark.slow  # about a minute: houses explored, a network trained twice
def test_train_resume_export_and_learn(tmp_path) -> None:
    import torch

    from policies.htp.exploration import PotentialScorer

    tiny = {"houses": 6, "val_houses": 2, "every": 5, "max_moves": 120, "epochs": 1, "batch": 8, "width": 8}
    out = tmp_path / "run"
    first = pt.PotentialTrainer(pt.PotentialTrainSettings(**tiny), out).train(progress=False)
    assert first["finished"] and first["epochs"] == 1
    more = pt.PotentialTrainer(pt.PotentialTrainSettings(**{**tiny, "epochs": 6}), out).train(progress=False)
    assert more["epochs"] == 6 and len((out / "train.jsonl").read_text().splitlines()) == 6  # resumed
    with pytest.raises(ValueError, match="other settings"):
        pt.PotentialTrainer(pt.PotentialTrainSettings(**{**tiny, "lr": 0.1}), out).train(progress=False)
    dest = pt.PotentialTrainer.of_run(out).export("mjhot train potential", tmp_path / "card.md", tmp_path / "p.pt")
    scorer = PotentialScorer(checkpoint=str(dest))
    assert scorer.card["data"]["train_houses"] == 6 and "choice quality" in (tmp_path / "card.md").read_text()

    # Learning: on the val houses the trained network's object potential at frontier cells beats the train
    # frontiers' mean; a network trained as long on labels shuffled across samples does not.
    def fit(shuffle: bool) -> tuple[float, float]:
        x = np.concatenate([pt.read_house_shard(p)[0] for p in pt.PotentialTrainer.of_run(out).shards("train")])
        y = np.concatenate([pt.read_house_shard(p)[1] for p in pt.PotentialTrainer.of_run(out).shards("train")])
        vx = np.concatenate([pt.read_house_shard(p)[0] for p in pt.PotentialTrainer.of_run(out).shards("val")])
        vy = np.concatenate([pt.read_house_shard(p)[1] for p in pt.PotentialTrainer.of_run(out).shards("val")])
        rng = np.random.default_rng(0)
        if shuffle:
            y = y[rng.permutation(len(y))] * (x[:, 2:3] > 0)
        torch.manual_seed(0)
        from policies.learned.networks.potential import PotentialNet

        net = PotentialNet(len(CHANNELS), 8, 2)
        opt = torch.optim.Adam(net.parameters(), lr=1e-3)
        for _ in range(6):
            for b in np.array_split(rng.permutation(len(x)), max(1, len(x) // 8)):
                xb, yb = torch.as_tensor(x[b]), torch.as_tensor(y[b])
                m = (xb[:, 2:3] > 0).float()
                loss = (((net(xb) - yb) ** 2)[:, :1] * m).sum() / m.sum().clamp(min=1)
                opt.zero_grad()
                loss.backward()
                opt.step()
        net.eval()
        with torch.no_grad():
            pred = net(torch.as_tensor(vx)).numpy()
        m = vx[:, 2] > 0
        mean = float(y[:, 0][x[:, 2] > 0].mean())
        return float(((pred[:, 0] - vy[:, 0])[m] ** 2).mean()), float(((mean - vy[:, 0])[m] ** 2).mean())

    learned, constant = fit(shuffle=False)
    shuffled, _ = fit(shuffle=True)
    assert learned < 0.8 * constant, (learned, constant)
    assert shuffled > learned, (shuffled, learned)
