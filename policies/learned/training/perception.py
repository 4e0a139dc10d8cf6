"""`mjhot train closeness|exploration|autoencoder`: HTP's learned perception modules (paper 4.1, appendix B.3)
trained on frames from `mjhot collect`, checked on val frames after every epoch: `PerceptionTrainer`, a
`Trainer` whose loop is a supervised one over the frames, and a subclass a module (`ClosenessTrainer`,
`ExplorationTrainer`, `AutoEncoderTrainer`: its frame arrays, network, loss, val figures and card).

A run lives in ``--out`` (default ``runs/train/<module>``): the base's files, ``checkpoint.pt`` (weights,
optimiser, epoch, random state; written after every epoch and when ``--max-minutes`` runs out), ``val.json``
(the last epoch's val figures) and ``model.pt`` (the small shippable checkpoint). Running the same command again
resumes from ``checkpoint.pt``, also with a larger ``--epochs``; ``--fresh`` starts over. ``--export`` copies
``model.pt`` into the package (what ``closeness="cnn"`` etc. load) and writes its card to
``docs/models/<module>.md``.

The train frames stream shard by shard (`FrameStream`: a pose-sampled collection larger than memory trains),
their frames shuffled `SHUFFLE_SHARDS` shards at a time in a random shard order; the val frames are held.

CPU defaults (2 cores) finish within an hour: see each module's ``EPOCHS`` below and docs/models/. For a GPU,
``--device cuda --batch 256`` and more frames (`mjhot collect --frames 200000`) is the full-scale setting.

    mjhot train closeness --data data/perception/train --val data/perception/val --export
"""

from __future__ import annotations

import argparse
import json
import math
import shutil
import time
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any, ClassVar

import cv2
import numpy as np

from mjhot.bench.common import machine_info
from mjhot.episodes.dataset import split_of
from policies.htp.closeness import calibrate
from policies.learned.cards import code_text, plot_curves
from policies.learned.frames import FrameSet, FrameStream, load_frames, network_input, shard_paths
from policies.learned.safe import read_torch
from policies.learned.training.base import (
    Trainer,
    bytes_sha,
    card_machine,
    check_disjoint,
    check_types,
    file_sha,
    inference_ms,
    jsonl,
    runs_code,
)
from policies.learned.training.calibration import DISCOVER_THRESHOLD, PICK_THRESHOLD, fit_calibration

AE_TARGET_WEIGHT = 2.0  # lambda of appendix B.3's weighted MSE, on object pixels
Frames = FrameSet | FrameStream  # frames held (val) or streamed (train): both give metas, k and the resolution
# Shards whose frames are shuffled together (`FrameStream.batches`): about 4,000 pose-sampled frames (330 MB at
# 128 px), in a random shard order each epoch.
SHUFFLE_SHARDS = 16


@dataclass(frozen=True)
class TrainSettings:
    model: str  # the module (the trainer's name)
    data: tuple[str, ...]
    val: tuple[str, ...]
    epochs: int
    batch: int = 64
    lr: float = 1e-3
    seed: int = 0
    device: str = "cpu"

    # What may differ between a run and its resumption (``max_minutes``: a setting of runs before the base).
    RESUMABLE = ("epochs", "device", "max_minutes")

    def __post_init__(self) -> None:
        check_types(self)
        object.__setattr__(self, "data", tuple(self.data))
        object.__setattr__(self, "val", tuple(self.val))
        # --epochs 0 is refused, not read as "the default": the epochs are the run's whole budget (a rerun with more
        # continues), and a run of none would train nothing and could ship an untrained network.
        if self.epochs < 1:
            raise ValueError(
                f"--epochs {self.epochs}: a run trains at least one epoch (leave --epochs out for the module's CPU "
                "default; a rerun with a larger --epochs continues the run)"
            )
        if self.batch < 1:
            raise ValueError(f"--batch {self.batch}: a batch holds at least one frame (the default is 64)")


def _batch(frames: FrameSet, idx: np.ndarray, flip: np.ndarray | None, torch):
    """Inputs and labels of frames ``idx`` of ``frames`` as tensors (`_tensors`)."""
    return _tensors({k: v[idx] for k, v in frames.arrays.items()}, flip, torch)


def _tensors(a: dict[str, np.ndarray], flip: np.ndarray | None, torch):
    """Inputs and labels of the frames ``a`` (arrays by key) as tensors, the ``flip`` ones mirrored left-right
    (closeness is unchanged, the exploration sectors swap sides, the mask mirrors)."""
    x = torch.from_numpy(network_input(a["rgb"], a["depth"]))
    labels = {k: torch.from_numpy(np.ascontiguousarray(a[k])) for k in a if k not in ("rgb", "depth")}
    if flip is not None and flip.any():
        f = torch.from_numpy(flip)
        x[f] = x[f].flip(-1)
        if "mask" in labels:
            labels["mask"][f] = labels["mask"][f].flip(-1)
        for key in ("explore", "explore_frontier"):
            if key in labels:
                labels[key][f] = labels[key][f].flip(-1)
    return x, labels


def _ae_weights(mask, size: int, torch):
    """Per-pixel loss weights at the reconstruction's size: lambda on object pixels, 1 elsewhere."""
    obj = (mask >= 0).float()[:, None]
    obj = torch.nn.functional.adaptive_max_pool2d(obj, size)
    return 1.0 + (AE_TARGET_WEIGHT - 1.0) * obj


def _predict(model, frames: FrameSet, device: str, torch, batch: int = 128) -> np.ndarray:
    out = []
    model.eval()
    with torch.no_grad():
        for s in range(0, len(frames), batch):
            idx = np.arange(s, min(s + batch, len(frames)))
            x, _ = _batch(frames, idx, None, torch)
            out.append(model(x.to(device)).cpu().numpy())
    return np.concatenate(out)


def _detection(pred: np.ndarray, truth: np.ndarray, threshold: float) -> dict:
    p, t = pred > threshold, truth > threshold
    tp, fp, fn = int((p & t).sum()), int((p & ~t).sum()), int((~p & t).sum())
    precision, recall = tp / max(tp + fp, 1), tp / max(tp + fn, 1)
    return {
        "precision": round(precision, 4),
        "recall": round(recall, 4),
        "f1": round(2 * precision * recall / max(precision + recall, 1e-9), 4),
        "positives": tp + fn,
    }


def closeness_quality(pred: np.ndarray, truth: np.ndarray) -> dict:
    """MAE (all pairs, and pairs in view), and detection quality at F_O^th and at the discover threshold."""
    return {
        "mae": round(float(np.abs(pred - truth).mean()), 4),
        "mae_in_view": round(float(np.abs(pred - truth)[truth > 0].mean()), 4) if (truth > 0).any() else None,
        "pick": _detection(pred, truth, PICK_THRESHOLD),
        "found": _detection(pred, truth, DISCOVER_THRESHOLD),
    }


def _lr_at(settings: TrainSettings, step: int, total: int) -> float:
    return settings.lr * 0.5 * (1.0 + math.cos(math.pi * min(step / max(total, 1), 1.0)))


def _data_card(frames: Frames, folders: tuple[str, ...]) -> dict:
    houses = sorted({(m["house"]["size"], m["house"]["seed"]) for m in frames.metas})
    return {
        "folders": list(folders),
        "frames": len(frames),
        "episodes": len(frames.metas),
        "houses": len(houses),
        "datasets": sorted({m["dataset"] for m in frames.metas}),
        "splits": sorted({m["split"] for m in frames.metas}),
        "generator_versions": sorted({m["generator_version"] for m in frames.metas}),
        "schema_version": frames.metas[0]["schema_version"],
        "agents": {a: sum(m["agent"] == a for m in frames.metas) for a in sorted({m["agent"] for m in frames.metas})},
        "visuals": sorted({str(m["visuals"]) for m in frames.metas}),
        "resolution": frames.resolution,
    }


def _houses(frames: Frames) -> set[tuple[str, int]]:
    return {(m["house"]["size"], int(m["house"]["seed"])) for m in frames.metas}


def check_frame_houses(frames: Frames, folders: tuple[str, ...]) -> None:
    """That every shard's episode is in a house of the split its meta claims (`split_of` of the house seed),
    and that split is train or val: learned modules never train or are checked on test houses."""
    for m in frames.metas:
        seed, claimed = int(m["house"]["seed"]), m["split"]
        if split_of(seed) != claimed:
            raise ValueError(
                f"frames in {', '.join(folders)} claim the {claimed!r} split, but episode {m.get('episode_id')}'s "
                f"house seed {seed} is a {split_of(seed)} house: collect frames from a {claimed} dataset "
                "(`mjhot collect`)"
            )
        if claimed not in ("train", "val"):
            raise ValueError(
                f"frames in {', '.join(folders)} of the {claimed!r} split: learned modules train and are checked on "
                "train and val houses only"
            )


def _inference_ms(model, frames: FrameSet, torch) -> float:
    """Median CPU milliseconds of one frame through the model (one thread, batch 1)."""
    x, _ = _batch(frames, np.array([0]), None, torch)
    return inference_ms(model, x)


def _reconstructions(model, frames: FrameSet, path: Path, torch, n: int = 8) -> None:
    """Val frames spread over the set: RGB inputs, their reconstructions, input depth, reconstructed depth."""
    idx = np.linspace(0, len(frames) - 1, n).round().astype(int)
    x, _ = _batch(frames, idx, None, torch)
    with torch.no_grad():
        target, recon = model.target(x), model(x)
    rows = []
    for img in (target, recon):
        rgb = (img[:, :3].permute(0, 2, 3, 1).numpy() * 255).clip(0, 255).astype(np.uint8)
        rows.append(np.concatenate(list(rgb), axis=1))
    for img in (target, recon):
        d = (img[:, 3].numpy() * 255).clip(0, 255).astype(np.uint8)
        rows.append(np.repeat(np.concatenate(list(d), axis=1)[..., None], 3, axis=-1))
    grid = np.concatenate(rows, axis=0)
    grid = cv2.resize(grid, (grid.shape[1] * 2, grid.shape[0] * 2), interpolation=cv2.INTER_NEAREST)
    cv2.imwrite(str(path), grid[..., ::-1])


def _flat(d: dict, prefix: str = "") -> dict[str, float]:
    out: dict[str, float] = {}
    for k, v in d.items():
        if isinstance(v, dict):
            out.update(_flat(v, f"{prefix}{k}/"))
        elif isinstance(v, int | float) and not isinstance(v, bool):
            out[f"{prefix}{k}"] = float(v)
    return out


def _data_line(d: dict) -> str:
    agents = ", ".join(f"{v} {k}" for k, v in d["agents"].items())
    return (
        f"{d['frames']:,} frames from {d['episodes']} episodes in {d['houses']} houses of "
        f"{', '.join(d['datasets'])} (split {', '.join(d['splits'])}; "
        f"episode generator {', '.join(d['generator_versions'])}; "
        f"frames schema {d['schema_version']}; {d['resolution']} x {d['resolution']} px; visuals "
        f"{', '.join(d['visuals'])}; episodes played by {agents}), folders {', '.join(d['folders'])}"
    )


class PerceptionTrainer(Trainer):
    """A perception module trained on collected frames (module docstring). A subclass gives the frame arrays it
    trains on besides RGB and depth (`KEYS`), its CPU default of epochs (`EPOCHS`), its network's arguments
    (`network_kwargs`; the class is the store's), loss (`loss`), val figures (`evaluate`), and its card's title,
    curve, quality table and extras."""

    Settings = TrainSettings
    RESUMABLE = TrainSettings.RESUMABLE
    RUN_FILES = ("val.json", "model.pt")
    MAX_MINUTES = 55.0
    UNIT = "batch"
    QUIET = ("settings", "history", "machine", "code")
    KEYS: ClassVar[tuple[str, ...]] = ()
    EPOCHS: ClassVar[int] = 1
    TITLE: ClassVar[str] = ""

    # -- the module ---------------------------------------------------------------------------------------
    def build_model(self, frames: Frames):
        """The fresh network for ``frames`` (the store's class of the module) and its constructor arguments."""
        from policies.learned.store import MODEL_CLASSES

        kwargs = self.network_kwargs(frames)
        return MODEL_CLASSES[self.name](**kwargs), kwargs

    def network_kwargs(self, frames: Frames) -> dict:
        raise NotImplementedError

    def loss(self, model, x, labels, torch):
        raise NotImplementedError

    def evaluate(self, model, frames: FrameSet, device: str, torch) -> dict:
        """The val figures of the module's card."""
        raise NotImplementedError

    def finish_card(self, model, frames: FrameSet, card: dict, torch) -> None:
        """What the module adds to its card once the run is finished (on the CPU, in eval mode)."""

    def inputs(self) -> dict[str, Any]:
        """The frames' content (every shard's bytes) of ``--data`` and ``--val``."""
        return {
            "frames data": bytes_sha([p for folder in self.settings.data for p in shard_paths(folder)]),
            "frames val": bytes_sha([p for folder in self.settings.val for p in shard_paths(folder)]),
        }

    # -- the loop -----------------------------------------------------------------------------------------
    def check_frames(self, frames: Frames, folders: tuple[str, ...]) -> None:
        """Refuse frames this module cannot learn from (named by ``folders``); all are welcome by default."""

    def fit(self) -> dict:
        """Epochs over the train frames, the val figures after each, a checkpoint after each and on time-out."""
        import torch

        settings = self.settings
        keys = ("rgb", "depth", *self.KEYS)
        # The train frames stream (a data set larger than memory trains: pose-sampled collections are); the
        # val frames, a few thousand, are held.
        train_set = FrameStream(settings.data, keys)
        val_set = load_frames(settings.val, keys)
        check_frame_houses(train_set, settings.data)
        check_frame_houses(val_set, settings.val)
        for frames, folders in ((train_set, settings.data), (val_set, settings.val)):
            self.check_frames(frames, folders)
        given = f"--data {' '.join(settings.data)} --val {' '.join(settings.val)}"
        check_disjoint(_houses(train_set), _houses(val_set), given)
        if (train_set.k, train_set.resolution) != (val_set.k, val_set.resolution):
            raise ValueError(
                f"train frames have K = {train_set.k} at {train_set.resolution} px, val frames K = {val_set.k} at "
                f"{val_set.resolution} px: collect both with the same settings"
            )
        model, kwargs = self.build_model(train_set)
        model.to(settings.device)
        opt = torch.optim.Adam(model.parameters(), lr=settings.lr)
        epoch, step, history = 0, 0, []
        rng = np.random.default_rng(settings.seed)
        if self.resuming():
            ckpt = self.load_checkpoint()
            model.load_state_dict(ckpt["model"])
            opt.load_state_dict(ckpt["optimizer"])
            epoch, step, history = ckpt["epoch"], ckpt["step"], ckpt["history"]
            rng.bit_generator.state = ckpt["rng"]
            torch.set_rng_state(ckpt["torch_rng"])
        start = step
        writer = self.tensorboard()
        per_epoch = math.ceil(len(train_set) / settings.batch)
        total = per_epoch * settings.epochs

        def save_checkpoint() -> None:
            self.save_checkpoint(
                {
                    "settings": asdict(settings),
                    "model": model.state_dict(),
                    "optimizer": opt.state_dict(),
                    "epoch": epoch,
                    "step": step,
                    "history": history,
                    "rng": rng.bit_generator.state,
                    "torch_rng": torch.get_rng_state(),
                }
            )
            self.log_invocation(start, step)

        stopped_early = False
        bar = self.progress_bar(total, min(step, total))
        while epoch < settings.epochs:
            model.train()
            t_epoch = time.perf_counter()
            # Resuming mid-epoch is not needed: a checkpoint is written at epoch ends (and on time-out, after
            # which the interrupted epoch restarts).
            losses = []
            for arrays in train_set.batches(settings.batch, rng, buffer=SHUFFLE_SHARDS):
                flips = rng.random(len(arrays["rgb"])) < 0.5
                x, labels = _tensors(arrays, flips, torch)
                x = x.to(settings.device)
                labels = {k: v.to(settings.device) for k, v in labels.items()}
                for g in opt.param_groups:
                    g["lr"] = _lr_at(settings, step, total)
                loss = self.loss(model, x, labels, torch)
                opt.zero_grad(set_to_none=True)
                loss.backward()
                opt.step()
                step += 1
                losses.append(loss.item())
                if step % 20 == 0:
                    writer.add_scalar("train/loss", float(np.mean(losses[-20:])), step)
                bar.update(1)
                bar.set_postfix(epoch=epoch + 1, loss=f"{np.mean(losses[-20:]):.4f}")
                if self.out_of_time():
                    stopped_early = True
                    break
            if stopped_early:
                save_checkpoint()  # the interrupted epoch runs again, whole, on resume
                break
            epoch += 1
            val = self.evaluate(model, val_set, settings.device, torch)
            history.append(
                {
                    "epoch": epoch,
                    "step": step,
                    "train_loss": round(float(np.mean(losses)), 5),
                    "val": val,
                    "minutes": round((time.perf_counter() - t_epoch) / 60.0, 2),
                }
            )
            for key, value in _flat(val).items():
                writer.add_scalar(f"val/{key}", value, step)
            save_checkpoint()
        bar.close()
        writer.close()
        summary: dict[str, Any] = {
            "module": self.name,
            "finished": epoch >= settings.epochs,
            "epochs": epoch,
            "steps": step,
            "settings": asdict(settings),
            "history": history,
            "val": history[-1]["val"] if history else None,
            "minutes_this_run": round(self.minutes_so_far(), 1),
            "machine": machine_info(),
            "code": self.code,
        }
        if summary["finished"]:
            model.eval()
            model.cpu()
            card = {
                "train_data": _data_card(train_set, settings.data),
                "val_data": _data_card(val_set, settings.val),
                "epochs": epoch,
                "steps": step,
                "batch": settings.batch,
                "val": summary["val"],
                "learning_curve": [
                    {"epoch": h["epoch"], "train_loss": h["train_loss"], "val": h["val"]} for h in history
                ],
                "cpu_inference_ms": _inference_ms(model, val_set, torch),
                "parameters": int(sum(p.numel() for p in model.parameters())),
                "code": runs_code(jsonl(self.out / "runs.jsonl")),
                "machine": card_machine(),
                "minutes": round(sum(h.get("minutes", 0.0) for h in history), 1),
            }
            self.finish_card(model, val_set, card, torch)
            from policies.learned.store import pack, save

            save(self.out / "model.pt", pack(self.name, model, kwargs, card))
            summary["model"] = str(self.out / "model.pt")
            summary["model_bytes"] = (self.out / "model.pt").stat().st_size
        (self.out / "val.json").write_text(json.dumps(summary, indent=2) + "\n")
        return summary

    # -- shipping -----------------------------------------------------------------------------------------
    def shippable(self, command: str) -> dict:
        """The run's ``model.pt`` (packed when its epochs finished), its card naming ``command``."""
        from policies.learned.store import load

        src = self.out / "model.pt"
        if not src.exists():
            raise FileNotFoundError(f"{src} is missing: the run has not finished its epochs (run the command again)")
        load(self.name, src)  # checked: format, digest, finite weights
        packed = read_torch(src, "start the run over with --fresh")
        packed["card"]["command"] = command
        return packed

    def curve_series(self, curve: list[dict]) -> dict[str, list[float]]:
        return {"train loss": [c["train_loss"] for c in curve]}

    def quality(self, val: dict) -> list[str]:
        """The card's table of the val figures."""
        raise NotImplementedError

    def short_val(self, v: dict) -> str:
        """An epoch's val figures in the card's learning-curve table."""
        return json.dumps({k: x for k, x in v.items() if k in ("pearson", "mse", "weighted_mse")})

    def card_lines(self, card: dict, checkpoint: Path, curve: Path) -> list[str]:
        plot_curves(self.curve_series(card["learning_curve"]), curve)
        lines = [
            *self.card_header(self.TITLE, card, checkpoint),
            f"- CPU inference: {card['cpu_inference_ms']} ms per frame (one thread, batch 1)",
            f"- Training: {card['epochs']} epochs, {card['steps']:,} steps of batch {card['batch']}",
            f"- Train data: {_data_line(card['train_data'])}",
            f"- Val data: {_data_line(card['val_data'])}",
            f"- Code: {code_text(card.get('code', {}))}",
            "",
            "## Quality on val",
            "",
            *self.quality(card["val"]),
            "",
            "## Learning curve",
            "",
            f"![learning curve]({curve.name})",
            "",
            "| epoch | train loss | val |",
            "|---|---|---|",
        ]
        lines += [f"| {c['epoch']} | {c['train_loss']} | {self.short_val(c['val'])} |" for c in card["learning_curve"]]
        return lines

    def record(self, card: dict, checkpoint: Path) -> dict:
        """The perception cards' JSON record (its layout predates the other trainers')."""
        code, machine = card.get("code", {}), card.get("machine", {})
        figures = ("epochs", "steps", "batch", "minutes", "parameters", "cpu_inference_ms", "val")
        return {
            "module": self.name,
            "command": card.get("command"),
            "machine": machine.get("machine"),
            "when": machine.get("when"),
            "commit": code.get("commit"),
            "dirty": code.get("dirty"),
            "dirty_paths": code.get("dirty_paths", []),
            "code_id": code.get("code_id"),
            "checkpoint_bytes": checkpoint.stat().st_size,
            "checkpoint_sha": file_sha(checkpoint),
            **{k: card[k] for k in figures},
            "train_data": card["train_data"],
            "val_data": card["val_data"],
        }

    # -- the command line ---------------------------------------------------------------------------------
    @classmethod
    def add_settings(cls, p: argparse.ArgumentParser) -> None:
        p.add_argument(
            "--data",
            nargs="+",
            default=["data/perception/train", "data/perception/train_more"],
            help="folders of train frames (experiments/train_perception.sh collects these)",
        )
        p.add_argument("--val", nargs="+", default=["data/perception/val"], help="folders of val frames")
        p.add_argument("--epochs", type=int, default=None, help=f"default: the module's CPU default ({cls.EPOCHS})")
        p.add_argument("--batch", type=int, default=64)
        p.add_argument("--lr", type=float, default=1e-3)
        p.add_argument("--seed", type=int, default=0)
        p.add_argument("--device", default="cpu", help="cpu or cuda")

    @classmethod
    def settings_from(cls, args: argparse.Namespace) -> TrainSettings:
        return TrainSettings(
            cls.name,
            tuple(args.data),
            tuple(args.val),
            cls.EPOCHS if args.epochs is None else args.epochs,
            args.batch,
            args.lr,
            args.seed,
            args.device,
        )

    @classmethod
    def settings(cls, data, val, epochs: int | None = None, **kwargs: Any) -> TrainSettings:
        """This module's settings (the CPU default of epochs unless given)."""
        return TrainSettings(cls.name, tuple(data), tuple(val), cls.EPOCHS if epochs is None else epochs, **kwargs)


def _frame_houses(frames: FrameSet) -> np.ndarray:
    """(N,) each frame's house as "size/seed" (its shard's meta, shards in the order their frames are)."""
    return np.concatenate(
        [np.full(int(m["frames"]), f"{m['house']['size']}/{m['house']['seed']}", dtype=object) for m in frames.metas]
    )


def _metas_of(frames: FrameSet, chosen: np.ndarray) -> list[dict]:
    houses = set(_frame_houses(frames)[chosen])
    return [m for m in frames.metas if f"{m['house']['size']}/{m['house']['seed']}" in houses]


def val_halves(frames: FrameSet) -> tuple[np.ndarray, np.ndarray] | None:
    """Two (N,) masks that split the val frames by house: every other house (in sorted order) to the first
    half, where thresholds are fitted, the rest to the second, where they are judged; None for frames of one
    house."""
    houses = _frame_houses(frames)
    names = sorted(set(houses), key=lambda h: (h.split("/")[0], int(h.split("/")[1])))
    if len(names) < 2:
        return None
    first = np.isin(houses, names[0::2])
    return first, ~first


class ClosenessTrainer(PerceptionTrainer):
    """F_O: a closeness score per target colour, the container and the goal (`ClosenessCNN`), its raw scores
    calibrated onto HTP's thresholds on val (`policies.learned.training.calibration`)."""

    name = "closeness"
    description = "F_O, the object-closeness CNN (HTP's closeness='cnn'), on collected frames"
    KEYS = ("closeness", "colour_closeness")
    EPOCHS = 10
    TITLE = 'F_O, the object-closeness CNN (`closeness="cnn"`)'

    def network_kwargs(self, frames: Frames) -> dict:
        return {"k": frames.k, "resolution": frames.resolution}  # ClosenessCNN's

    def loss(self, model, x, labels, torch):
        y = labels["closeness"].float()
        p = model(x)
        w = 1.0 + 4.0 * (y > 0).float()  # objects in view are rare: weigh them up
        return (w * (p - y) ** 2).mean()

    def evaluate(self, model, frames: FrameSet, device: str, torch) -> dict:
        a = frames.arrays
        pred = _predict(model, frames, device, torch)
        truth = a["closeness"]
        return {
            "frames": len(frames),
            "cnn": closeness_quality(pred, truth),
            "colour_module": closeness_quality(a["colour_closeness"], truth),
            "pick_threshold": round(PICK_THRESHOLD, 3),
            "discover_threshold": DISCOVER_THRESHOLD,
        }

    def finish_card(self, model, frames: FrameSet, card: dict, torch) -> None:
        # The calibration is fitted on one half of the val houses and judged on the other (held out), beside the
        # raw scores and the colour module on those same frames; the checkpoint ships the calibration so fitted.
        pred = _predict(model, frames, "cpu", torch)
        truth = frames.arrays["closeness"]
        halves = val_halves(frames)
        if halves is None:  # one val house: fitted and judged on the same frames (the card says so)
            card["calibration"] = fit_calibration(pred, truth)
            card["val"] = {
                **card["val"],
                "cnn_calibrated": closeness_quality(calibrate(pred, card["calibration"]), truth),
                "calibration": card["calibration"],
            }
            return
        fit, held = halves
        card["calibration"] = fit_calibration(pred[fit], truth[fit])
        card["val"] = {
            **card["val"],
            "calibration": card["calibration"],
            "held_out": {
                "frames": int(held.sum()),
                "fit_frames": int(fit.sum()),
                "houses": sorted({f"{m['house']['size']}/{m['house']['seed']}" for m in _metas_of(frames, held)}),
                "cnn": closeness_quality(pred[held], truth[held]),
                "cnn_calibrated": closeness_quality(calibrate(pred[held], card["calibration"]), truth[held]),
                "colour_module": closeness_quality(frames.arrays["colour_closeness"][held], truth[held]),
            },
        }

    def curve_series(self, curve: list[dict]) -> dict[str, list[float]]:
        return {
            **super().curve_series(curve),
            "val MAE (in view)": [c["val"]["cnn"]["mae_in_view"] or 0.0 for c in curve],
            "val F1 at F_O^th": [c["val"]["cnn"]["pick"]["f1"] for c in curve],
        }

    def quality(self, val: dict) -> list[str]:
        rows = [
            "| on val frames | MAE (all) | MAE (in view) | P / R / F1 at F_O^th | P / R / F1 of found (> 0.1) |",
            "|---|---|---|---|---|",
        ]
        who_key = [("closeness CNN (raw scores)", "cnn"), ("closeness CNN, calibrated on val", "cnn_calibrated")]
        who_key.append(("colour module (HTP's default)", "colour_module"))
        for who, key in who_key:
            if key not in val:
                continue
            q = val[key]
            p, f = q["pick"], q["found"]
            rows.append(
                f"| {who} | {q['mae']:.4f} | {q['mae_in_view']:.4f} | {p['precision']:.3f} / {p['recall']:.3f} / "
                f"{p['f1']:.3f} | {f['precision']:.3f} / {f['recall']:.3f} / {f['f1']:.3f} |"
            )
        rows.append("")
        rows.append(
            f"F_O^th = {val['pick_threshold']} (HTP's pick threshold for R = 1.5 m); {val['cnn']['pick']['positives']} "
            f"(frame, object) pairs closer than it and {val['cnn']['found']['positives']} in view within 4.5 m, "
            f"of {val['frames']} frames with distractors present."
        )
        if "held_out" in val:
            h = val["held_out"]
            rows += [
                "",
                f"Held out from the calibration: the {len(h['houses'])} val houses it was not fitted on "
                f"({h['frames']} frames; fitted on the other {h['fit_frames']}):",
                "",
                "| on held-out val frames | MAE (all) | MAE (in view) | P / R / F1 at F_O^th | P / R / F1 of found |",
                "|---|---|---|---|---|",
            ]
            for who, key in (
                ("closeness CNN (raw scores)", "cnn"),
                ("closeness CNN, calibrated", "cnn_calibrated"),
                ("colour module (HTP's default)", "colour_module"),
            ):
                q = h[key]
                p, f = q["pick"], q["found"]
                rows.append(
                    f"| {who} | {q['mae']:.4f} | {q['mae_in_view']:.4f} | {p['precision']:.3f} / {p['recall']:.3f} / "
                    f"{p['f1']:.3f} | {f['precision']:.3f} / {f['recall']:.3f} / {f['f1']:.3f} |"
                )
        if "calibration" in val:
            cal = val["calibration"]
            fitted = (
                "fitted by F1 on half the val houses"
                if "held_out" in val
                else "fitted on these val frames by F1, so the calibrated row is optimistic; the test sets are the "
                "check"
            )
            rows.append("")
            rows.append(
                f"Calibration ({fitted}): raw scores {cal['thresholds']} map onto HTP's thresholds {cal['targets']}, "
                "linearly in between."
            )
        return rows

    def short_val(self, v: dict) -> str:
        return (
            f"MAE in view {v['cnn']['mae_in_view']}, F1 at F_O^th {v['cnn']['pick']['f1']}, "
            f"F1 found {v['cnn']['found']['f1']}"
        )


class ExplorationTrainer(PerceptionTrainer):
    """The exploration CNN: three sector scores of the frontiers ahead (`ExplorationCNN`)."""

    name = "exploration"
    description = "the exploration CNN (HTP-CNN's scorer='cnn'), on collected frames"
    KEYS = ("explore", "explore_frontier")
    EPOCHS = 8
    TITLE = 'The exploration CNN (`scorer="cnn"`)'

    def network_kwargs(self, frames: Frames) -> dict:
        return {"resolution": frames.resolution}  # ExplorationCNN's

    def check_frames(self, frames: Frames, folders: tuple[str, ...]) -> None:
        if any(m.get("explore_labels") is False for m in frames.metas):
            raise ValueError(
                f"{' '.join(folders)} holds pose-sampled frames, which carry no exploration labels (a lone pose has "
                "no map of its own): train the exploration CNN on frames of `mjhot collect --mode episodes`"
            )

    def loss(self, model, x, labels, torch):
        y = labels["explore"].float()
        return ((model(x) - y) ** 2).mean()

    def evaluate(self, model, frames: FrameSet, device: str, torch) -> dict:
        a = frames.arrays
        pred = _predict(model, frames, device, torch)
        truth = a["explore"]
        has = a["explore_frontier"]

        def corr(p, t):
            return round(float(np.corrcoef(p, t)[0, 1]), 4) if p.size > 2 and p.std() > 0 and t.std() > 0 else None

        return {
            "frames": len(frames),
            "pearson": corr(pred.ravel(), truth.ravel()),
            "pearson_with_frontier": corr(pred[has], truth[has]),
            "mae": round(float(np.abs(pred - truth).mean()), 4),
            "label_mean": round(float(truth.mean()), 4),
            "mae_of_the_mean": round(float(np.abs(truth - truth.mean()).mean()), 4),
        }

    def curve_series(self, curve: list[dict]) -> dict[str, list[float]]:
        return {**super().curve_series(curve), "val Pearson r": [c["val"]["pearson"] or 0.0 for c in curve]}

    def quality(self, val: dict) -> list[str]:
        return [
            "| on val frames | Pearson r (all sectors) | r (sectors with a frontier) | MAE | MAE of the mean |",
            "|---|---|---|---|---|",
            f"| exploration CNN | {val['pearson']} | {val['pearson_with_frontier']} | {val['mae']} "
            f"| {val['mae_of_the_mean']} |",
        ]


class AutoEncoderTrainer(PerceptionTrainer):
    """F_A: the auto-encoder whose 32-d latent is the node feature (`AutoEncoder`), a weighted MSE on the frame
    (lambda on object pixels); its card shows val reconstructions."""

    name = "autoencoder"
    description = "F_A, the auto-encoder whose latent is HTP's node feature (encoder='autoencoder'), on frames"
    KEYS = ("mask",)
    EPOCHS = 4
    TITLE = 'F_A, the auto-encoder whose latent is the node feature (`encoder="autoencoder"`)'
    RECONSTRUCTIONS = "autoencoder_reconstructions.png"

    def network_kwargs(self, frames: Frames) -> dict:
        return {"latent": 32, "size": 64}  # AutoEncoder's

    def loss(self, model, x, labels, torch):
        target = model.target(x)
        w = _ae_weights(labels["mask"], target.shape[-1], torch)
        return (w * (model(x) - target) ** 2).mean()

    def evaluate(self, model, frames: FrameSet, device: str, torch) -> dict:
        errs, werrs = [], []
        model.eval()
        with torch.no_grad():
            for s in range(0, len(frames), 128):
                idx = np.arange(s, min(s + 128, len(frames)))
                x, labels = _batch(frames, idx, None, torch)
                x = x.to(device)
                target = model.target(x)
                sq = (model(x) - target) ** 2
                w = _ae_weights(labels["mask"].to(device), target.shape[-1], torch)
                errs.append(sq.mean(dim=(1, 2, 3)).cpu().numpy())
                werrs.append((w * sq).mean(dim=(1, 2, 3)).cpu().numpy())
        return {
            "frames": len(frames),
            "mse": round(float(np.concatenate(errs).mean()), 5),
            "weighted_mse": round(float(np.concatenate(werrs).mean()), 5),
        }

    def finish_card(self, model, frames: FrameSet, card: dict, torch) -> None:
        _reconstructions(model, frames, self.out / "reconstructions.png", torch)
        card["reconstructions"] = self.RECONSTRUCTIONS

    def write_card(self, card: dict, checkpoint: Path, path: Path) -> None:
        if card.get("reconstructions"):  # the val reconstructions beside the card
            Path(path).parent.mkdir(parents=True, exist_ok=True)
            shutil.copyfile(self.out / "reconstructions.png", Path(path).parent / card["reconstructions"])
        super().write_card(card, checkpoint, path)

    def curve_series(self, curve: list[dict]) -> dict[str, list[float]]:
        return {**super().curve_series(curve), "val weighted MSE": [c["val"]["weighted_mse"] for c in curve]}

    def quality(self, val: dict) -> list[str]:
        return [
            "| on val frames | reconstruction MSE | weighted MSE (lambda = 2 on object pixels) |",
            "|---|---|---|",
            f"| auto-encoder | {val['mse']} | {val['weighted_mse']} |",
        ]

    def card_lines(self, card: dict, checkpoint: Path, curve: Path) -> list[str]:
        lines = super().card_lines(card, checkpoint, curve)
        if card.get("reconstructions"):
            lines += [
                "",
                "## Val inputs (top) and reconstructions (bottom)",
                "",
                f"![reconstructions]({card['reconstructions']})",
            ]
        return lines
