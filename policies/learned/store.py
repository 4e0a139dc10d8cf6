"""Shipped checkpoints of the learned modules: small files in ``policies/learned/checkpoints/``, loaded by name.

A checkpoint is a torch file of plain data (loaded with ``weights_only=True``): the format version, the model's
name and class, its constructor arguments, the weights in float16, and its card (the command, data, steps and
measured val quality that `mjhot train` wrote). A missing, corrupt or incompatible file is an error that names
the file and the command that rebuilds it.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import torch
from torch import nn

from policies.learned.networks.actors import FlatActor, ObjectNavActor
from policies.learned.networks.gcn import GCNQNet
from policies.learned.networks.perception import AutoEncoder, ClosenessCNN, ExplorationCNN

FORMAT = 1
CHECKPOINT_DIR = Path(__file__).resolve().parent / "checkpoints"
MODEL_CLASSES: dict[str, type[nn.Module]] = {
    "closeness": ClosenessCNN,
    "exploration": ExplorationCNN,
    "autoencoder": AutoEncoder,
    "objectnav": ObjectNavActor,
    "gcn": GCNQNet,
    # The flat baselines (issue 13): one class, the baseline named in its constructor arguments.
    "nomap": FlatActor,
    "oraclemap-occ": FlatActor,
    "oraclemap-occobj": FlatActor,
    "oraclemap-waypoints": FlatActor,
}
# The modules whose checkpoints ship in the package today.
PERCEPTION = ("closeness", "exploration", "autoencoder")
BASELINES_SHIPPED = ("nomap", "oraclemap-occ", "oraclemap-occobj", "oraclemap-waypoints")
SHIPPED = (*PERCEPTION, "objectnav", "gcn", *BASELINES_SHIPPED)
# The file stem of a module's default checkpoint where it is not the module's name: the object-nav policy
# is trained on in-view starts, HTP's hand-over (docs/models/objectnav_inview.md), and its file says so.
DEFAULT_STEMS: dict[str, str] = {"objectnav": "objectnav_inview"}


def rebuild_command(name: str) -> str:
    return f"mjhot train {name} --export"


def default_stem(name: str) -> str:
    """The file stem of module ``name``'s default checkpoint (and of its card in docs/models/)."""
    if name not in MODEL_CLASSES:
        raise ValueError(f"unknown learned module {name!r}: choose from {sorted(MODEL_CLASSES)}")
    return DEFAULT_STEMS.get(name, name)


def checkpoint_path(name: str) -> Path:
    return CHECKPOINT_DIR / f"{default_stem(name)}.pt"


def pack(name: str, model: nn.Module, kwargs: dict[str, Any], card: dict[str, Any]) -> dict[str, Any]:
    """The shippable form of ``model`` (weights in float16: a quarter of the training checkpoint). A tensor
    the model holds under several names (SB3's policy keeps its shared feature extractor three times) is
    stored once, the other names as ``aliases``."""
    state, aliases, first = {}, {}, {}
    for k, v in model.state_dict().items():
        key = (v.data_ptr(), v.dtype, tuple(v.shape), tuple(v.stride()))
        if v.numel() and key in first:
            aliases[k] = first[key]
            continue
        first[key] = k
        state[k] = (v.half() if v.is_floating_point() else v).cpu()
    return {
        "format": FORMAT,
        "name": name,
        "class": type(model).__name__,
        "kwargs": kwargs,
        "state_dict": state,
        "aliases": aliases,
        "card": card,
    }


def save(path: Path, packed: dict[str, Any]) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".tmp")
    torch.save(packed, tmp)
    tmp.replace(path)


def resolve(name: str, path: str | Path | None = None) -> Path:
    """The file of module ``name``: the shipped one, or ``path``, where a bare stem (no folder, no suffix,
    e.g. "gcn") names a checkpoint in the package's checkpoints folder, whatever the cwd."""
    if path is None:
        return checkpoint_path(name)
    path = Path(path)
    return CHECKPOINT_DIR / f"{path}.pt" if path.parent == Path(".") and not path.suffix else path


def load(name: str, path: str | Path | None = None) -> tuple[nn.Module, dict[str, Any]]:
    """The module ``name`` in eval mode on the CPU, and its card; ``path`` overrides the shipped file
    (`resolve`: a path, or a bare stem in the package's checkpoints folder)."""
    path = resolve(name, path)
    fix = f"rebuild it with `{rebuild_command(name)}`"
    if not path.exists():
        raise FileNotFoundError(f"no checkpoint for the learned {name} module at {path}: {fix}")
    try:
        packed = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as e:  # torch raises several kinds for a truncated or foreign file
        first = (str(e).splitlines() or [""])[0][:160]
        raise ValueError(f"{path} is not a readable checkpoint ({type(e).__name__}: {first}): {fix}") from None
    if not isinstance(packed, dict) or packed.get("format") != FORMAT or packed.get("name") != name:
        got = (packed.get("format"), packed.get("name")) if isinstance(packed, dict) else type(packed).__name__
        raise ValueError(f"{path} is not a format-{FORMAT} {name} checkpoint (found {got}): {fix}")
    cls = MODEL_CLASSES[name]
    if packed.get("class") != cls.__name__:
        raise ValueError(f"{path} holds a {packed.get('class')}, this code's {name} module is a {cls.__name__}: {fix}")
    try:
        model = cls(**packed["kwargs"])
        state = {k: v.float() if v.is_floating_point() else v for k, v in packed["state_dict"].items()}
        state.update({k: state[src] for k, src in packed.get("aliases", {}).items()})
        model.load_state_dict(state)
    except (RuntimeError, TypeError, KeyError) as e:
        raise ValueError(f"{path} does not fit this code's {cls.__name__} ({e}): {fix}") from None
    model.eval()
    return model, dict(packed.get("card", {}))
