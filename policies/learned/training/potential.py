"""`mjhot train potential`: the potential network (`policies.learned.networks.potential`) learned from maps alone.

The data: generated houses of the train split (``houses`` of them, sizes in turn large, medium, large, small),
one episode each drawn by the benchmark's sampler (levels default, hard and harder in 3 : 1 : 1, hard and harder
in large houses only) and explored on maps by `policies.learned.explore_sim` with a frontier policy drawn per
house (nearest 2 : random 1 : prior 2), a sample every ``every`` moves. No MuJoCo, no rendering: a house costs a
few seconds. Each house's samples go to ``data/train/<size>-<seed>.npz`` (the val houses' to ``data/val/``),
written once; a rerun skips the houses whose shards are there, so the data phase resumes.

The fit: ``epochs`` passes over the train shards in a seeded order, a few shards at a time (the data set need
not fit in memory), Adam at ``lr``, the mean squared error of both potentials over the crop's frontier cells
(nothing else is read by the scorer). After each epoch, on the val houses (`SPLITS` val, indices from
`VAL_FIRST`, apart from the val houses the benchmark's probes use): the error, and the **choice quality**: over
the val samples with two frontier cells or more, the true object potential at the cell the network ranks first,
as a share of the best one there (1: it always picks the frontier nearest to what is still sought), beside the
same share for the frontier cell nearest the agent (the nearest frontier's pick, straight-line) and for a
uniformly random frontier cell; and the **path** quality, the scorer's rule judged as HTP uses it: the shortest
way to an object still sought through any frontier cell (straight to it, then the true way on) as a share of
the way through the cell the network's potential less its distance picks (1: the best), beside the same for
the nearest and a random cell.

The run folder (default ``runs/train/potential``): ``settings.json``, ``inputs.json``, ``data/``,
``checkpoint.pt`` (network, optimiser, epoch; after every epoch and on time-out), ``train.jsonl`` (per epoch),
TensorBoard logs. ``--export`` ships ``potential.pt`` with its card (docs/models/potential.md).

    mjhot train potential --export                    # CPU default: 2,000 train houses
    mjhot train potential --device cuda --batch 64    # a GPU: the same data, larger batches
"""

from __future__ import annotations

import json
import time
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import ClassVar

import numpy as np
from tqdm import tqdm

from mjhot.episodes.dataset import house_seed
from mjhot.episodes.levels import get_level
from mjhot.episodes.sampling import EpisodeSamplingError, sample_episode
from mjhot.house import generate_house
from mjhot.house.spec import GENERATOR_VERSION
from mjhot.parallel import process_pool
from policies.learned.cards import code_text, plot_curves
from policies.learned.explore_sim import POLICIES, MapEpisode
from policies.learned.potential import CELL_M, CHANNELS, OBJECT_SCALE_M, OUTPUTS, SIZE
from policies.learned.safe import read_npz
from policies.learned.training.base import (
    Trainer,
    card_machine,
    check_types,
    inference_ms,
    jsonl,
    minutes,
    runs_code,
)

SIZES = ("large", "medium", "large", "small")
LEVELS = ("default", "default", "default", "hard", "harder")
POLICY_WEIGHTS = {"nearest": 2.0, "random": 1.0, "prior": 2.0}
VAL_FIRST = 200  # val houses from this index: the probes use the first ones
SHARD_FORMAT = 1
K = 4


@dataclass(frozen=True)
class PotentialTrainSettings:
    houses: int = 2000  # train houses (the data phase)
    val_houses: int = 40
    every: int = 20  # moves between samples (4 m of driving: consecutive samples differ)
    max_moves: int = 1500
    epochs: int = 3
    batch: int = 16
    lr: float = 1e-3
    width: int = 16
    workers: int = 2  # processes of the data phase (the data do not depend on it)
    seed: int = 0
    device: str = "cpu"


def house_plan(split: str, index: int, seed: int) -> tuple[str, int, str, str, np.random.Generator]:
    """House ``index`` of ``split``: its size, seed, level, exploration policy and the generator of its episode."""
    size = SIZES[index % len(SIZES)]
    hseed = house_seed(split, index)
    rng = np.random.default_rng(np.random.SeedSequence([hseed, seed, 0x907E]))
    level = LEVELS[int(rng.integers(len(LEVELS)))] if size == "large" else "default"
    w = np.array([POLICY_WEIGHTS[p] for p in POLICIES])
    policy = POLICIES[int(rng.choice(len(POLICIES), p=w / w.sum()))]
    return size, hseed, level, policy, rng


def shard_path(folder: Path, split: str, index: int) -> Path:
    size, hseed, *_ = house_plan(split, index, 0)
    return folder / split / f"{size}-{hseed}.npz"


def make_house_shard(job: tuple[str, int, int, int, int, str]) -> tuple[int, int, float]:
    """Explore house ``index`` of ``split`` on maps and write its shard; returns (index, samples, seconds)."""
    split, index, seed, every, max_moves, folder = job
    t0 = time.perf_counter()
    size, hseed, level, policy, rng = house_plan(split, index, seed)
    house = generate_house(hseed, size)
    try:
        episode = sample_episode(house, get_level(level), K, rng, f"{split}-{size}-{hseed}-{level}-potential")
    except EpisodeSamplingError:  # a house too small for the level: the default level there
        level = "default"
        episode = sample_episode(house, get_level(level), K, rng, f"{split}-{size}-{hseed}-{level}-potential")
    run = MapEpisode(house, episode, policy, rng)
    xs, ys = [], []
    for sample in run.play(every, max_moves):
        xs.append(np.round(sample.x * 255.0).astype(np.uint8))  # binary planes and two constants in [0, 1]
        ys.append(sample.y.astype(np.float16))
    meta = {
        "format": SHARD_FORMAT,
        "split": split,
        "house": {"size": size, "seed": hseed},
        "level": level,
        "policy": policy,
        "episode": episode.to_json(),
        "moves": run.moves,
        "seen": run.seen.tolist(),
        "channels": list(CHANNELS),
        "outputs": list(OUTPUTS),
    }
    path = Path(folder) / split / f"{size}-{hseed}.npz"
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".tmp.npz")
    x = np.stack(xs) if xs else np.zeros((0, len(CHANNELS), SIZE, SIZE), np.uint8)
    y = np.stack(ys) if ys else np.zeros((0, len(OUTPUTS), SIZE, SIZE), np.float16)
    np.savez_compressed(tmp, x=x, y=y, meta=np.array(json.dumps(meta)))
    tmp.replace(path)
    return index, len(xs), time.perf_counter() - t0


def read_house_shard(path: Path) -> tuple[np.ndarray, np.ndarray, dict]:
    """A house's samples: inputs (n, C, S, S) float32, labels (n, 2, S, S) float32, the meta (checked)."""
    fix = f"delete {path} and rerun `mjhot train potential` (it writes the shard again)"
    z = read_npz(path, fix, ("x", "y", "meta"))
    meta = json.loads(str(z["meta"]))
    if meta.get("format") != SHARD_FORMAT or meta.get("channels") != list(CHANNELS):
        raise ValueError(f"{path} is not a format-{SHARD_FORMAT} potential shard of this code's channels: {fix}")
    return z["x"].astype(np.float32) / 255.0, z["y"].astype(np.float32), meta


def choice_quality(pred: np.ndarray, y: np.ndarray, x: np.ndarray, rng: np.random.Generator) -> dict:
    """The val choice quality (module docstring) of predictions ``pred`` (n, 2, S, S) against labels ``y``, and
    the same for the **path**: the frontier cell that minimises the straight way to it plus the true way on to
    the nearest object sought (``OBJECT_SCALE_M`` (1 - object potential)), the shortest such path as a share of
    that of the cell picked by the network's potential less the straight distance at the same rate (what the
    scorer does), by the nearest cell, and by a random one."""
    model, nearest, random_ = [], [], []
    path_model, path_nearest, path_random = [], [], []
    centre = SIZE // 2
    for p, t, inp in zip(pred, y, x, strict=True):
        cells = np.argwhere(inp[2] > 0)
        if len(cells) < 2:
            continue
        truth = t[0][cells[:, 0], cells[:, 1]]
        best = float(truth.max())
        if best <= 0:
            continue
        away = np.hypot(*(cells - centre).T) * CELL_M
        guess = p[0][cells[:, 0], cells[:, 1]]
        pick, near, anyone = int(np.argmax(guess)), int(np.argmin(away)), int(rng.integers(len(cells)))
        model.append(truth[pick] / best)
        nearest.append(truth[near] / best)
        random_.append(truth[anyone] / best)
        cost = away + OBJECT_SCALE_M * (1.0 - truth)
        shortest = float(cost.min())
        path_model.append(shortest / cost[int(np.argmax(guess - away / OBJECT_SCALE_M))])
        path_nearest.append(shortest / cost[near])
        path_random.append(shortest / cost[anyone])
    r = lambda v: round(float(np.mean(v)), 4) if v else None  # noqa: E731
    return {
        "samples": len(model),
        "network": r(model),
        "nearest": r(nearest),
        "random": r(random_),
        "path": {"network": r(path_model), "nearest": r(path_nearest), "random": r(path_random)},
    }


def _inference_ms(net) -> float:
    """Median CPU milliseconds of one map through ``net`` (one thread, batch 1, what the scorer runs)."""
    import torch

    x = torch.zeros(1, len(CHANNELS), SIZE, SIZE)
    x[0, 2, SIZE // 2, :] = 1.0  # a frontier row and the agent, as a map has them
    x[0, 3, SIZE // 2 - 1 : SIZE // 2 + 2, SIZE // 2 - 1 : SIZE // 2 + 2] = 1.0
    return inference_ms(net, x)


class PotentialTrainer(Trainer):
    name = "potential"
    description = "the potential network (HTP's scorer='potential'), from exploration simulated on maps"
    Settings = PotentialTrainSettings
    RESUMABLE = ("device", "workers", "epochs")
    RECORD_KEYS = ("command", "settings", "data", "parameters", "epochs", "steps", "minutes", "cpu_inference_ms", "val")
    RUN_FILES = ("train.jsonl",)
    RUN_FOLDERS = ("data", "tb")
    UNIT = "epoch"
    HELP: ClassVar[dict[str, str]] = {
        "houses": "train houses explored on maps (the data phase)",
        "val_houses": "val houses for the choice quality after each epoch",
        "every": "moves between two samples of an exploration",
        "max_moves": "moves an exploration may take (0.2 m each)",
        "workers": "processes of the data phase",
    }

    def inputs(self) -> dict:
        # The houses and episodes are the generator's: its version decides them (no file is read).
        return {"house generator": GENERATOR_VERSION, "shard format": SHARD_FORMAT, "channels": list(CHANNELS)}

    def _data(self) -> None:
        s = self.settings
        check_types(s)
        if s.houses < 1 or s.val_houses < 1 or s.epochs < 1 or s.every < 1:
            raise ValueError("--houses, --val-houses, --epochs and --every must be >= 1")
        folder = self.out / "data"
        jobs = [
            (split, i, s.seed, s.every, s.max_moves, str(folder))
            for split, first, n in (("train", 0, s.houses), ("val", VAL_FIRST, s.val_houses))
            for i in range(first, first + n)
            if not shard_path(folder, split, i).exists()
        ]
        if not jobs:
            return
        bar = tqdm(total=len(jobs), desc="potential data (houses)", unit="house", disable=not self.progress)
        with process_pool(max(1, s.workers)) as pool:
            for _ in pool.map(make_house_shard, jobs):
                bar.update(1)
                if self.out_of_time():
                    break
        bar.close()

    def shards(self, split: str) -> list[Path]:
        s = self.settings
        first, n = (0, s.houses) if split == "train" else (VAL_FIRST, s.val_houses)
        return [shard_path(self.out / "data", split, i) for i in range(first, first + n)]

    def fit(self) -> dict:
        import torch

        from policies.learned.networks.potential import PotentialNet

        s = self.settings
        self._data()
        missing = [p for p in (*self.shards("train"), *self.shards("val")) if not p.exists()]
        if missing:
            return {"finished": False, "data_missing": len(missing), "note": "out of time in the data phase: rerun"}
        device = torch.device(s.device)
        net = PotentialNet(len(CHANNELS), s.width, len(OUTPUTS)).to(device)
        opt = torch.optim.Adam(net.parameters(), lr=s.lr)
        epoch = 0
        if self.resuming():
            state = self.load_checkpoint()
            net.load_state_dict(state["net"])
            opt.load_state_dict(state["opt"])
            epoch = int(state["epoch"])
        start = epoch
        rows = jsonl(self.out / "train.jsonl")
        steps = int(rows[-1].get("steps", 0)) if rows else 0
        val = [read_house_shard(p) for p in self.shards("val")]
        vx = np.concatenate([v[0] for v in val])
        vy = np.concatenate([v[1] for v in val])
        tb = self.tensorboard()
        bar = self.progress_bar(s.epochs, epoch)
        while epoch < s.epochs and not self.out_of_time():
            t_epoch = time.perf_counter()
            rng = np.random.default_rng(np.random.SeedSequence([s.seed, epoch]))
            paths = self.shards("train")
            order = rng.permutation(len(paths))
            samples = 0
            net.train()
            losses = []
            for g in range(0, len(order), 8):  # eight houses at a time in memory
                parts = [read_house_shard(paths[i]) for i in order[g : g + 8]]
                x = np.concatenate([p[0] for p in parts])
                y = np.concatenate([p[1] for p in parts])
                samples += len(x)
                for b in np.array_split(rng.permutation(len(x)), max(1, len(x) // s.batch)):
                    xb = torch.as_tensor(x[b], device=device)
                    yb = torch.as_tensor(y[b], device=device)
                    mask = (xb[:, 2:3] > 0).float()
                    loss = (((net(xb) - yb) ** 2) * mask).sum() / (2 * mask.sum()).clamp(min=1.0)
                    opt.zero_grad()
                    loss.backward()
                    opt.step()
                    steps += 1
                    losses.append(float(loss.detach()))
            epoch += 1
            figures = self.validate(net, vx, vy, device, torch)
            row = {
                "epoch": epoch,
                "loss": round(float(np.mean(losses)), 5),
                "train_samples": samples,
                "steps": steps,  # optimiser steps so far
                "minutes": round((time.perf_counter() - t_epoch) / 60.0, 2),
                "val": figures,
            }
            with open(self.out / "train.jsonl", "a") as f:
                f.write(json.dumps(row) + "\n")
            tb.add_scalar("loss/train", row["loss"], epoch)
            tb.add_scalar("loss/val", figures["mse"], epoch)
            self.save_checkpoint({"net": net.state_dict(), "opt": opt.state_dict(), "epoch": epoch})
            self.log_invocation(start, epoch)
            bar.update(1)
        bar.close()
        tb.close()
        rows = jsonl(self.out / "train.jsonl")
        return {"finished": epoch >= s.epochs, "epochs": epoch, "val": rows[-1]["val"] if rows else None}

    def validate(self, net, x: np.ndarray, y: np.ndarray, device, torch) -> dict:
        net.eval()
        preds = []
        with torch.no_grad():
            for i in range(0, len(x), 32):
                preds.append(net(torch.as_tensor(x[i : i + 32], device=device)).cpu().numpy())
        net.train()
        pred = np.concatenate(preds) if preds else np.zeros_like(y)
        mask = x[:, 2:3] > 0
        mse = float((((pred - y) ** 2) * mask).sum() / max(2 * mask.sum(), 1))
        return {"mse": round(mse, 5), "choice": choice_quality(pred, y, x, np.random.default_rng(0))}

    def shippable(self, command: str) -> dict:
        from policies.learned.networks.potential import PotentialNet
        from policies.learned.store import pack

        s = self.settings
        rows = jsonl(self.out / "train.jsonl")
        if not self.checkpoint.exists() or not rows or rows[-1]["epoch"] < s.epochs:
            raise ValueError(f"{self.out} holds no finished potential run: run `mjhot train potential` first")
        net = PotentialNet(len(CHANNELS), s.width, len(OUTPUTS))
        net.load_state_dict(self.load_checkpoint()["net"])
        net.eval()
        card = {
            "command": command,
            "settings": asdict(s),
            "data": {"train_houses": s.houses, "val_houses": s.val_houses, "train_samples": rows[-1]["train_samples"]},
            "curve": rows,
            "val": rows[-1]["val"],
            "epochs": rows[-1]["epoch"],
            "steps": int(rows[-1].get("steps", 0)),
            "minutes": minutes(self.out),
            "cpu_inference_ms": _inference_ms(net),
            "parameters": int(sum(q.numel() for q in net.parameters())),
            "machine": card_machine(),
            "code": runs_code(jsonl(self.out / "runs.jsonl")),
        }
        return pack("potential", net, {"in_channels": len(CHANNELS), "width": s.width, "outputs": len(OUTPUTS)}, card)

    def card_lines(self, card: dict, checkpoint: Path, curve: Path) -> list[str]:
        rows = card["curve"]
        plot_curves(
            {
                "val MSE": [r["val"]["mse"] for r in rows],
                "val choice (network)": [r["val"]["choice"]["network"] or 0.0 for r in rows],
                "val choice (nearest)": [r["val"]["choice"]["nearest"] or 0.0 for r in rows],
            },
            curve,
            x_label="epoch",
        )
        v = card["val"]["choice"]
        d = card["data"]
        return [
            *self.card_header('The potential network (`scorer="potential"`)', card, checkpoint),
            f"- Data: {d['train_houses']} train houses explored on maps, {d['train_samples']} samples; "
            f"val: {d['val_houses']} val houses",
            f"- Trained: {len(rows)} epochs, {card.get('steps', 0):,} steps of batch {card['settings']['batch']}, "
            f"{card['minutes']} min; {code_text(card['code'])}",
            f"- CPU inference: {card.get('cpu_inference_ms')} ms a map (one thread, batch 1); the scorer runs it every "
            "few steps",
            "",
            "| on val samples | choice quality (network) | nearest frontier | random frontier | samples |",
            "|---|---|---|---|---|",
            f"| object potential at the pick / the best | {v['network']} | {v['nearest']} | {v['random']} "
            f"| {v['samples']} |",
            *(
                [
                    f"| shortest path to an object through a frontier / the pick's (the scorer's rule) "
                    f"| {v['path']['network']} | {v['path']['nearest']} | {v['path']['random']} | {v['samples']} |"
                ]
                if "path" in v
                else []
            ),
            "",
            f"![val curves]({curve.name})",
        ]
