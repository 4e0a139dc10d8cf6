"""Shipped checkpoints of the learned modules: small files in ``policies/learned/checkpoints/``, loaded by name.

A checkpoint is a torch file of plain data (loaded with ``weights_only=True``: nothing in it can run code,
`policies.learned.safe`): the format version, the model's name and class, its constructor arguments, the
weights in float16, its card (the command, data, steps and measured val quality that `mjhot train` wrote),
and the digest of all of it (`policies.learned.safe.digest`: every tensor byte, the arguments and the card),
checked on every load, as is that every weight is finite. A missing, corrupt, altered, non-finite, unsafe or
incompatible file is an error that names the file and the command that rebuilds it.

Format 2 added the digest; a format-1 file (none) is refused: ``python experiments/migrate_checkpoints.py``
moved the shipped ones to format 2, their tensors unchanged.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from torch import nn

from policies.learned import safe
from policies.learned.networks.actors import FlatActor, ObjectNavActor
from policies.learned.networks.gcn import GCNQNet
from policies.learned.networks.perception import AutoEncoder, ClosenessCNN, ExplorationCNN
from policies.learned.networks.potential import PotentialNet

FORMAT = 2  # 2: the file records a digest of its content (1: none)
CHECKPOINT_DIR = Path(__file__).resolve().parent / "checkpoints"
MODEL_CLASSES: dict[str, type[nn.Module]] = {
    "closeness": ClosenessCNN,
    "exploration": ExplorationCNN,
    "autoencoder": AutoEncoder,
    "objectnav": ObjectNavActor,
    "gcn": GCNQNet,
    "potential": PotentialNet,
    # The flat baselines (issue 13): one class, the baseline named in its constructor arguments.
    "nomap": FlatActor,
    "oraclemap-occ": FlatActor,
    "oraclemap-occobj": FlatActor,
    "oraclemap-waypoints": FlatActor,
}
# The modules whose checkpoints ship in the package today.
PERCEPTION = ("closeness", "exploration", "autoencoder")
BASELINES_SHIPPED = ("nomap", "oraclemap-occ", "oraclemap-occobj", "oraclemap-waypoints")
SHIPPED = (*PERCEPTION, "objectnav", "gcn", "potential", *BASELINES_SHIPPED)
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
    bad = safe.non_finite(state)
    if bad:
        raise ValueError(
            f"the {name} model's weights {bad[:3]} hold NaN or infinity (in float16): its training diverged, "
            f"nothing to ship; train it again (`{rebuild_command(name)}`, --fresh)"
        )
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
    """Write ``packed`` atomically, with the digest of its content (`policies.learned.safe.save`)."""
    safe.save(path, packed)


def resolve(name: str, path: str | Path | None = None) -> Path:
    """The file of module ``name``: the shipped one, or ``path``, where a bare stem (no folder, no suffix,
    e.g. "gcn") names a checkpoint in the package's checkpoints folder, whatever the cwd."""
    if path is None:
        return checkpoint_path(name)
    path = Path(path)
    return CHECKPOINT_DIR / f"{path}.pt" if path.parent == Path(".") and not path.suffix else path


def load(name: str, path: str | Path | None = None) -> tuple[nn.Module, dict[str, Any]]:
    """The module ``name`` in eval mode on the CPU, and its card; ``path`` overrides the shipped file
    (`resolve`: a path, or a bare stem in the package's checkpoints folder). Refused, naming the file and the
    command that rebuilds it: a file that is missing, unreadable, holds more than plain data, is not format
    `FORMAT`, does not match its digest, holds non-finite weights or does not fit this code's class."""
    path = resolve(name, path)
    fix = f"rebuild it with `{rebuild_command(name)}`"
    if not path.exists():
        raise FileNotFoundError(f"no checkpoint for the learned {name} module at {path}: {fix}")
    packed = safe.read_torch(path, fix)
    if not isinstance(packed, dict) or packed.get("format") != FORMAT or packed.get("name") != name:
        got = (packed.get("format"), packed.get("name")) if isinstance(packed, dict) else type(packed).__name__
        if isinstance(packed, dict) and packed.get("format") == 1 and packed.get("name") == name:
            fix = f"move it to format {FORMAT} with `python experiments/migrate_checkpoints.py {path}`, or {fix}"
        raise safe.CorruptFileError(f"{path} is not a format-{FORMAT} {name} checkpoint (found {got}): {fix}")
    safe.check_digest(path, packed, fix)
    cls = MODEL_CLASSES[name]
    if packed.get("class") != cls.__name__:
        raise ValueError(f"{path} holds a {packed.get('class')}, this code's {name} module is a {cls.__name__}: {fix}")
    bad = safe.non_finite(packed["state_dict"])
    if bad:
        raise safe.CorruptFileError(f"{path}'s weights {bad[:3]} hold NaN or infinity: {fix}")
    try:
        model = cls(**packed["kwargs"])
        state = {k: v.float() if v.is_floating_point() else v for k, v in packed["state_dict"].items()}
        state.update({k: state[src] for k, src in packed.get("aliases", {}).items()})
        model.load_state_dict(state)
    except (RuntimeError, TypeError, KeyError) as e:
        raise ValueError(f"{path} does not fit this code's {cls.__name__} ({e}): {fix}") from None
    model.eval()
    LOADED.append((name, str(path.resolve()), packed[safe.DIGEST]))
    return model, dict(packed.get("card", {}))


def digest_of(name: str, path: str | Path | None = None) -> str:
    """The digest checkpoint ``name`` (`resolve`) records of its content, checked (`load`)."""
    load(name, path)
    return LOADED[-1][2]


# Every checkpoint `load` accepted in this process, in order: (module, resolved path, digest); what a training
# run that loads checkpoints records (`policies.learned.training.base.Trainer.loaded_checkpoints`).
LOADED: list[tuple[str, str, str]] = []
