"""`mjhot train closeness|exploration|autoencoder`: train one of HTP's learned perception modules on frames
from `mjhot collect`, checking it on val frames after every epoch.

A run lives in ``--out`` (default ``runs/train/<module>``): ``checkpoint.pt`` (weights, optimiser, epoch,
random state; written after every epoch and when ``--max-minutes`` runs out), TensorBoard logs in ``tb/``,
``val.json`` (the last epoch's val figures) and ``model.pt`` (the small shippable checkpoint). Running the same
command again resumes from ``checkpoint.pt``, also with a larger ``--epochs``; ``--fresh`` starts over.
``--export`` copies ``model.pt`` into the package (what ``closeness="cnn"`` etc. load) and writes its card to
``docs/models/<module>.md``.

CPU defaults (2 cores) finish within an hour: see each module's ``epochs`` below and docs/models/. For a GPU,
``--device cuda --batch 256`` and more frames (`mjhot collect --frames 200000`) is the full-scale setting.

    mjhot train closeness --data data/perception/train --val data/perception/val --export
"""

from __future__ import annotations

import argparse
import hashlib
import json
import math
import shlex
import sys
import time
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np

from policies.learned.calibration import DISCOVER_THRESHOLD, PICK_THRESHOLD, calibrate, fit_calibration
from policies.learned.frames import FrameSet, load_frames, network_input

AE_TARGET_WEIGHT = 2.0  # lambda of appendix B.3's weighted MSE, on object pixels


@dataclass(frozen=True)
class TrainSettings:
    model: str
    data: tuple[str, ...]
    val: tuple[str, ...]
    epochs: int
    batch: int = 64
    lr: float = 1e-3
    seed: int = 0
    device: str = "cpu"
    max_minutes: float = 55.0

    def same_run(self, other: dict) -> bool:
        """Whether a checkpoint of ``other``'s settings may be resumed (the budget may grow)."""
        mine = {k: v for k, v in asdict(self).items() if k not in ("epochs", "max_minutes", "device")}
        theirs = {k: (tuple(v) if isinstance(v, list) else v) for k, v in other.items() if k in mine}
        return mine == theirs


# -- the three modules -------------------------------------------------------------------------------------
@dataclass(frozen=True)
class ModuleSpec:
    keys: tuple[str, ...]  # frame arrays the module trains on, besides rgb and depth
    epochs: int  # CPU default


SPECS: dict[str, ModuleSpec] = {
    "closeness": ModuleSpec(("closeness", "colour_closeness"), epochs=10),
    "exploration": ModuleSpec(("explore", "explore_frontier"), epochs=8),
    "autoencoder": ModuleSpec(("mask",), epochs=4),
}


def build_model(name: str, frames: FrameSet):
    from policies.learned.models import AutoEncoder, ClosenessCNN, ExplorationCNN

    if name == "closeness":
        kwargs = {"k": frames.k, "resolution": frames.resolution}
        return ClosenessCNN(**kwargs), kwargs
    if name == "exploration":
        kwargs = {"resolution": frames.resolution}
        return ExplorationCNN(**kwargs), kwargs
    kwargs = {"latent": 32, "size": 64}
    return AutoEncoder(**kwargs), kwargs


def _batch(frames: FrameSet, idx: np.ndarray, flip: np.ndarray | None, torch):
    """Inputs and labels of frames ``idx`` as tensors, the ``flip`` ones mirrored left-right (closeness is
    unchanged, the exploration sectors swap sides, the mask mirrors)."""
    a = frames.arrays
    x = torch.from_numpy(network_input(a["rgb"][idx], a["depth"][idx]))
    labels = {k: torch.from_numpy(np.ascontiguousarray(a[k][idx])) for k in a if k not in ("rgb", "depth")}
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


def loss_of(name: str, model, x, labels, torch):
    if name == "closeness":
        y = labels["closeness"].float()
        p = model(x)
        w = 1.0 + 4.0 * (y > 0).float()  # objects in view are rare: weigh them up
        return (w * (p - y) ** 2).mean()
    if name == "exploration":
        y = labels["explore"].float()
        return ((model(x) - y) ** 2).mean()
    target = model.target(x)
    w = _ae_weights(labels["mask"], target.shape[-1], torch)
    return (w * (model(x) - target) ** 2).mean()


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


def evaluate(name: str, model, frames: FrameSet, device: str, torch) -> dict:
    """The val figures of the module's card."""
    a = frames.arrays
    if name == "closeness":
        pred = _predict(model, frames, device, torch)
        truth = a["closeness"]
        return {
            "frames": len(frames),
            "cnn": closeness_quality(pred, truth),
            "colour_module": closeness_quality(a["colour_closeness"], truth),
            "pick_threshold": round(PICK_THRESHOLD, 3),
            "discover_threshold": DISCOVER_THRESHOLD,
        }
    if name == "exploration":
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


# -- the loop ------------------------------------------------------------------------------------------------
def _lr_at(settings: TrainSettings, step: int, total: int) -> float:
    return settings.lr * 0.5 * (1.0 + math.cos(math.pi * min(step / max(total, 1), 1.0)))


def _data_card(frames: FrameSet, folders: tuple[str, ...]) -> dict:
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


def _inference_ms(model, frames: FrameSet, torch, repeats: int = 30) -> float:
    """Median CPU milliseconds of one frame through the model (one thread, batch 1)."""
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    try:
        x, _ = _batch(frames, np.array([0]), None, torch)
        times = []
        with torch.no_grad():
            for _ in range(repeats):
                t0 = time.perf_counter()
                model(x)
                times.append(time.perf_counter() - t0)
        return round(float(np.median(times) * 1e3), 2)
    finally:
        torch.set_num_threads(threads)


def train(settings: TrainSettings, out: str | Path, fresh: bool = False, progress: bool = True) -> dict:
    """Train (or resume) in ``out``; returns the run's summary (also ``out/val.json``)."""
    import torch
    from torch.utils.tensorboard import SummaryWriter
    from tqdm import tqdm

    from mjhot.bench.common import machine_info
    from policies.learned import store
    from policies.learned.sb3_run import card_machine, invocation_code, runs_code

    if settings.model not in SPECS:
        raise ValueError(f"unknown learned module {settings.model!r}: choose from {sorted(SPECS)}")
    if settings.epochs < 1 or settings.batch < 1:
        raise ValueError(f"--epochs and --batch must be >= 1, got {settings.epochs} and {settings.batch}")
    if settings.device.startswith("cuda") and not torch.cuda.is_available():
        raise ValueError("--device cuda but torch finds no CUDA device here: use --device cpu")
    spec = SPECS[settings.model]
    keys = ("rgb", "depth", *spec.keys)
    t_start = time.perf_counter()
    code = invocation_code()
    train_set = load_frames(settings.data, keys)
    val_set = load_frames(settings.val, keys)
    bad = sorted({m["split"] for m in train_set.metas + val_set.metas} - {"train", "val"})
    if bad:
        raise ValueError(f"frames of the {bad} split: learned modules train and are checked on train and val only")
    if (train_set.k, train_set.resolution) != (val_set.k, val_set.resolution):
        raise ValueError(
            f"train frames have K = {train_set.k} at {train_set.resolution} px, val frames K = {val_set.k} at "
            f"{val_set.resolution} px: collect both with the same settings"
        )
    torch.manual_seed(settings.seed)
    from policies.learned.sb3_run import cores

    torch.set_num_threads(cores())
    model, kwargs = build_model(settings.model, train_set)
    model.to(settings.device)
    opt = torch.optim.Adam(model.parameters(), lr=settings.lr)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    ckpt_path = out / "checkpoint.pt"
    epoch, step, history = 0, 0, []
    invocations = [{"code": code}]  # each invocation's code, in order (a checkpoint from before: one unknown)
    rng = np.random.default_rng(settings.seed)
    if ckpt_path.exists() and not fresh:
        ckpt = torch.load(ckpt_path, map_location=settings.device, weights_only=False)
        if not settings.same_run(ckpt["settings"]):
            raise ValueError(
                f"{ckpt_path} is a run with other settings ({ckpt['settings']}): pass --fresh to start over, "
                "or another --out"
            )
        model.load_state_dict(ckpt["model"])
        opt.load_state_dict(ckpt["optimizer"])
        epoch, step, history = ckpt["epoch"], ckpt["step"], ckpt["history"]
        invocations = ckpt.get("invocations", [{}]) + invocations
        rng.bit_generator.state = ckpt["rng"]
        torch.set_rng_state(ckpt["torch_rng"])
    writer = SummaryWriter(str(out / "tb"))
    per_epoch = math.ceil(len(train_set) / settings.batch)
    total = per_epoch * settings.epochs

    def save_checkpoint() -> None:
        tmp = ckpt_path.with_name("checkpoint.pt.tmp")
        torch.save(
            {
                "settings": asdict(settings),
                "model": model.state_dict(),
                "optimizer": opt.state_dict(),
                "epoch": epoch,
                "step": step,
                "history": history,
                "invocations": invocations,
                "rng": rng.bit_generator.state,
                "torch_rng": torch.get_rng_state(),
            },
            tmp,
        )
        tmp.replace(ckpt_path)

    stopped_early = False
    bar = tqdm(
        total=total, initial=min(step, total), desc=f"train {settings.model}", unit="batch", disable=not progress
    )
    while epoch < settings.epochs:
        model.train()
        t_epoch = time.perf_counter()
        order = rng.permutation(len(train_set))
        flips = rng.random(len(train_set)) < 0.5
        # Resuming mid-epoch is not needed: a checkpoint is written at epoch ends (and on time-out, after
        # which the interrupted epoch restarts).
        losses = []
        for b in range(per_epoch):
            idx = np.sort(order[b * settings.batch : (b + 1) * settings.batch])
            x, labels = _batch(train_set, idx, flips[idx], torch)
            x = x.to(settings.device)
            labels = {k: v.to(settings.device) for k, v in labels.items()}
            for g in opt.param_groups:
                g["lr"] = _lr_at(settings, step, total)
            loss = loss_of(settings.model, model, x, labels, torch)
            opt.zero_grad(set_to_none=True)
            loss.backward()
            opt.step()
            step += 1
            losses.append(loss.item())
            if step % 20 == 0:
                writer.add_scalar("train/loss", float(np.mean(losses[-20:])), step)
            bar.update(1)
            bar.set_postfix(epoch=epoch + 1, loss=f"{np.mean(losses[-20:]):.4f}")
            if (time.perf_counter() - t_start) / 60.0 > settings.max_minutes:
                stopped_early = True
                break
        if stopped_early:
            save_checkpoint()  # the interrupted epoch runs again, whole, on resume
            break
        epoch += 1
        val = evaluate(settings.model, model, val_set, settings.device, torch)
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
    minutes = (time.perf_counter() - t_start) / 60.0
    summary: dict[str, Any] = {
        "module": settings.model,
        "finished": epoch >= settings.epochs,
        "epochs": epoch,
        "steps": step,
        "settings": asdict(settings),
        "history": history,
        "val": history[-1]["val"] if history else None,
        "minutes_this_run": round(minutes, 1),
        "machine": machine_info(),
        "code": code,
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
            "learning_curve": [{"epoch": h["epoch"], "train_loss": h["train_loss"], "val": h["val"]} for h in history],
            "cpu_inference_ms": _inference_ms(model, val_set, torch),
            "parameters": int(sum(p.numel() for p in model.parameters())),
            "code": runs_code(invocations),
            "machine": card_machine(),
            "minutes": round(sum(h.get("minutes", 0.0) for h in history), 1),
        }
        if settings.model == "closeness":
            pred = _predict(model, val_set, "cpu", torch)
            card["calibration"] = fit_calibration(pred, val_set.arrays["closeness"])
            card["val"] = {
                **card["val"],
                "cnn_calibrated": closeness_quality(calibrate(pred, card["calibration"]), val_set.arrays["closeness"]),
                "calibration": card["calibration"],
            }
        if settings.model == "autoencoder":
            _reconstructions(model, val_set, out / "reconstructions.png", torch)
            card["reconstructions"] = "autoencoder_reconstructions.png"
        packed = store.pack(settings.model, model, kwargs, card)
        store.save(out / "model.pt", packed)
        summary["model"] = str(out / "model.pt")
        summary["model_bytes"] = (out / "model.pt").stat().st_size
    (out / "val.json").write_text(json.dumps(summary, indent=2) + "\n")
    return summary


def _reconstructions(model, frames: FrameSet, path: Path, torch, n: int = 8) -> None:
    """Val frames spread over the set: RGB inputs, their reconstructions, input depth, reconstructed depth."""
    import cv2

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


def export(name: str, run: Path, command: str, card_path: Path | None, dest: Path | None = None) -> Path:
    """Copy the run's ``model.pt`` into the package (or to ``dest``) and write its card (markdown)."""
    import torch

    from policies.learned import store

    src = run / "model.pt"
    if not src.exists():
        raise FileNotFoundError(f"{src} is missing: the run has not finished its epochs (run the command again)")
    packed = torch.load(src, map_location="cpu", weights_only=True)
    packed["card"]["command"] = command
    dest = store.checkpoint_path(name) if dest is None else Path(dest)
    store.save(dest, packed)
    if card_path is not None:
        from policies.learned.cards import write_card

        if packed["card"].get("reconstructions"):
            card_path.parent.mkdir(parents=True, exist_ok=True)
            (card_path.parent / packed["card"]["reconstructions"]).write_bytes(
                (run / "reconstructions.png").read_bytes()
            )

        write_card(name, packed["card"], dest, card_path)
        card = packed["card"]
        code, machine = card.get("code", {}), card.get("machine", {})
        record = {
            "module": name,
            "command": command,
            "machine": machine.get("machine"),
            "when": machine.get("when"),
            "commit": code.get("commit"),
            "dirty": code.get("dirty"),
            "dirty_paths": code.get("dirty_paths", []),
            "code_id": code.get("code_id"),
            "checkpoint_bytes": dest.stat().st_size,
            "checkpoint_sha": hashlib.sha256(dest.read_bytes()).hexdigest()[:16],
            **{k: card[k] for k in ("epochs", "steps", "batch", "minutes", "parameters", "cpu_inference_ms", "val")},
            "train_data": card["train_data"],
            "val_data": card["val_data"],
        }
        card_path.with_suffix(".json").write_text(json.dumps(record, indent=2) + "\n")
    return dest


# The flat baselines' names (policies.learned.baselines.BASELINES; not imported here: it needs sb3-contrib).
FLAT_BASELINES = ("nomap", "oraclemap-occ", "oraclemap-occobj", "oraclemap-waypoints")


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="mjhot train", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    p.add_argument(
        "module",
        choices=[*sorted(SPECS), "objectnav", "gcn", *FLAT_BASELINES],
        help="which learned module (objectnav: the PPO object-navigation policy, see mjhot train objectnav -h; "
        "gcn: the GCN exploration scorer, see mjhot train gcn -h; nomap, oraclemap-occ, oraclemap-occobj, "
        "oraclemap-waypoints: the paper's learned baselines, see mjhot train nomap -h)",
    )
    p.add_argument(
        "--data",
        nargs="+",
        default=["data/perception/train", "data/perception/train_more"],
        help="folders of train frames (scripts/train_perception.sh collects these)",
    )
    p.add_argument("--val", nargs="+", default=["data/perception/val"], help="folders of val frames")
    p.add_argument("--out", default=None, help="run folder (default runs/train/<module>); a rerun resumes")
    p.add_argument("--epochs", type=int, default=None, help="default: the module's CPU default")
    p.add_argument("--batch", type=int, default=64)
    p.add_argument("--lr", type=float, default=1e-3)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--device", default="cpu", help="cpu or cuda")
    p.add_argument("--max-minutes", type=float, default=55.0, help="checkpoint and stop after this long")
    p.add_argument("--fresh", action="store_true", help="start over instead of resuming")
    p.add_argument("--export", action="store_true", help="ship the finished model in the package, with its card")
    p.add_argument("--card", default=None, help="card path for --export (default docs/models/<module>.md)")
    return p


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if argv[:1] == ["objectnav"]:  # the object-navigation policy: RL, not frames (policies.learned.objectnav)
        from policies.learned import objectnav

        return objectnav.main(argv[1:])
    if argv[:1] == ["gcn"]:  # the GCN exploration scorer: Q-learning in HTP (policies.learned.gcn_train)
        from policies.learned import gcn_train

        return gcn_train.main(argv[1:])
    if argv[:1] and argv[0] in FLAT_BASELINES:  # the flat baselines: RecurrentPPO (policies.learned.flat_train)
        from policies.learned import flat_train

        return flat_train.main(argv[0], argv[1:])
    args = build_parser().parse_args(argv)
    settings = TrainSettings(
        args.module,
        tuple(args.data),
        tuple(args.val),
        args.epochs or SPECS[args.module].epochs,
        args.batch,
        args.lr,
        args.seed,
        args.device,
        args.max_minutes,
    )
    out = Path(args.out or f"runs/train/{args.module}")
    summary = train(settings, out, fresh=args.fresh)
    command = shlex.join(["mjhot", "train", *argv])
    if args.export and summary["finished"]:
        card = Path(args.card or f"docs/models/{args.module}.md")
        dest = export(args.module, out, command, card)
        summary["exported"] = str(dest)
        summary["card"] = str(card)
    shown = (
        "module",
        "finished",
        "epochs",
        "steps",
        "val",
        "minutes_this_run",
        "model",
        "model_bytes",
        "exported",
        "card",
    )
    print(json.dumps({k: summary[k] for k in shown if k in summary}, indent=2))
    if not summary["finished"]:
        print(
            f"stopped after --max-minutes at epoch {summary['epochs']}: run the same command to resume", file=sys.stderr
        )
    return 0
