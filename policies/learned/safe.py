"""Reading the files the learned modules train and run from without running code from them.

A pickle can run any code while it loads, so nothing here unpickles objects: torch files load with
``weights_only=True`` (tensors, numbers, strings, lists, tuples, dicts) and carry a digest of that content
(`digest`, written by `save`, checked by `load`); numpy archives load with ``allow_pickle=False``; settings and
records are JSON. A file that holds anything else is refused with an `UnsafeFileError` naming it and what
rebuilds it; a file whose content no longer matches its digest, with a `CorruptFileError`.
"""

from __future__ import annotations

import hashlib
import re
import zipfile
from pathlib import Path
from typing import Any

import numpy as np

DIGEST = "digest"  # the key of a torch file's digest of the rest of its content


class UnsafeFileError(ValueError):
    """A file that holds Python objects beyond plain data (loading them could run code), or of a kind that
    does (an SB3 ``.zip``)."""


class CorruptFileError(ValueError):
    """A file that is not what it claims to be: unreadable, truncated, its digest missing or not its content's,
    or non-finite weights."""


def first_line(e: BaseException) -> str:
    return (str(e).splitlines() or [""])[0][:160]


def read_torch(path: str | Path, fix: str, map_location: Any = "cpu", what: str = "checkpoint") -> Any:
    """The plain data of torch file ``path`` (``weights_only=True``), a ``what`` (for the errors); ``fix``
    (what rebuilds it) ends every error."""
    import pickle

    import torch

    path = Path(path)
    if not path.exists():
        raise FileNotFoundError(f"no file {path}: {fix}")
    try:
        return torch.load(path, map_location=map_location, weights_only=True)
    except pickle.UnpicklingError as e:
        refused = _refused_global(e)
        if refused:
            raise UnsafeFileError(
                f"{path} holds Python objects beyond tensors and plain data, and loading them could run code: "
                f"refused ({refused}); {fix}"
            ) from None
        raise CorruptFileError(f"{path} is not a readable {what} ({_weights_only_error(e)}): {fix}") from None
    except Exception as e:  # torch raises several kinds for a truncated or foreign file
        raise CorruptFileError(
            f"{path} is not a readable {what} ({type(e).__name__}: {first_line(e)}): {fix}"
        ) from None


def _refused_global(e: BaseException) -> str | None:
    """What torch's weights-only unpickler refused to import, from its message (e.g. "it imports
    posix.system"); None where it refused something else (bytes that are no pickle)."""
    found = re.search(r"GLOBAL ([\w.]+)", str(e))
    return f"it imports {found.group(1)}" if found else None


def _weights_only_error(e: BaseException) -> str:
    lines = [line.strip() for line in str(e).splitlines() if line.strip()]
    detail = next((line for line in lines if line.startswith("Unsupported")), lines[0] if lines else "")
    return f"{type(e).__name__}: {detail[:160]}"


def digest(obj: Any) -> str:
    """The sha256 of plain data (dicts, lists, tuples, tensors, numbers, strings, None): the same for the same
    content, whatever its file's bytes; a tensor counts by dtype, shape and every byte of its values."""
    h = hashlib.sha256()
    _feed(h, obj)
    return h.hexdigest()


def _feed(h, x: Any) -> None:
    import torch

    if isinstance(x, torch.Tensor):
        t = x.detach().cpu().contiguous()
        h.update(f"T{t.dtype}{tuple(t.shape)}:".encode())
        h.update(t.reshape(-1).view(torch.uint8).numpy().tobytes())
    elif isinstance(x, dict):
        h.update(f"D{len(x)}:".encode())
        for k in sorted(x, key=lambda k: (type(k).__name__, repr(k))):
            _feed(h, k)
            _feed(h, x[k])
    elif isinstance(x, list | tuple):
        h.update(f"{'L' if isinstance(x, list) else 'U'}{len(x)}:".encode())
        for v in x:
            _feed(h, v)
    elif x is None or isinstance(x, bool | int | float | str | bytes):
        text = repr(x).encode()
        h.update(f"{type(x).__name__}{len(text)}:".encode() + text)
    else:
        raise TypeError(f"a checkpoint holds plain data only, not a {type(x).__name__}")


def save(path: str | Path, obj: dict) -> None:
    """Write ``obj`` (plain data) to torch file ``path`` atomically, with its `digest` under `DIGEST`."""
    import torch

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    body = {k: v for k, v in obj.items() if k != DIGEST}
    tmp = path.with_name(path.name + ".tmp")
    torch.save({**body, DIGEST: digest(body)}, tmp)
    tmp.replace(path)


def load(path: str | Path, fix: str, map_location: Any = "cpu", what: str = "checkpoint") -> dict:
    """A torch file `save` wrote: its plain data, checked against the digest it records."""
    obj = read_torch(path, fix, map_location, what)
    if not isinstance(obj, dict):
        raise CorruptFileError(f"{path} holds a {type(obj).__name__}, not a {what}: {fix}")
    check_digest(path, obj, fix)
    return obj


def check_digest(path: str | Path, obj: dict, fix: str) -> None:
    if DIGEST not in obj:
        raise CorruptFileError(f"{path} records no digest of its content, so its weights cannot be checked: {fix}")
    body = {k: v for k, v in obj.items() if k != DIGEST}
    if digest(body) != obj[DIGEST]:
        raise CorruptFileError(f"{path}'s content does not match the digest it records (corrupt or altered): {fix}")


def non_finite(state: dict) -> list[str]:
    """The names of the floating tensors in ``state`` holding NaN or infinity."""
    import torch

    return [
        k
        for k, v in state.items()
        if isinstance(v, torch.Tensor) and v.is_floating_point() and not torch.isfinite(v).all()
    ]


def _starts_like_a_pickle(path: Path) -> bool:
    with open(path, "rb") as f:
        return f.read(1) == b"\x80"  # a pickle's PROTO opcode (numpy reads any other non-archive bytes as one)


def read_npz(path: str | Path, fix: str, keys: Any = None) -> dict[str, np.ndarray]:
    """The arrays ``keys`` (all where None) of numpy archive ``path``, read now, no object arrays
    (``allow_pickle=False``)."""
    path = Path(path)
    if not path.exists():
        raise FileNotFoundError(f"no file {path}: {fix}")
    try:
        with np.load(path, allow_pickle=False) as z:
            if not isinstance(z, np.lib.npyio.NpzFile):
                raise ValueError("a single array, not an archive")
            names = z.files if keys is None else list(keys)
            out = {k: z[k] for k in names if k in z.files}  # every array read (and checked) first
            missing = [k for k in names if k not in z.files]
            if missing:
                raise KeyError(f"no array {missing[0]!r}")
            return out
    except ValueError as e:
        if "allow_pickle" in str(e) and ("Object arrays" in str(e) or _starts_like_a_pickle(path)):
            raise UnsafeFileError(
                f"{path} holds pickled Python objects, and loading them could run code: refused; {fix}"
            ) from None
        raise CorruptFileError(f"{path} is not a readable numpy archive ({first_line(e)}): {fix}") from None
    except (OSError, EOFError, KeyError, zipfile.BadZipFile) as e:
        raise CorruptFileError(
            f"{path} is not a readable numpy archive ({type(e).__name__}: {first_line(e)}): {fix}"
        ) from None
