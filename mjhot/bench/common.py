"""What every benchmark and result file records: the machine, the versions, the time, and the git commit of
the code that made it (with whether that code had uncommitted changes); medians in ms."""

from __future__ import annotations

import hashlib
import os
import platform
import subprocess
from datetime import UTC, datetime
from functools import cache
from pathlib import Path

import mujoco
import numpy as np

from mjhot.house.spec import GENERATOR_VERSION

# The code that makes the results (the packages and the robot's MJCF): a change anywhere else (docs, README,
# tests, scripts) leaves them valid. The one list for the dirty flag, the code's identity, the README check.
CODE_PATHS = ("mjhot", "planners", "policies", "xml")
# The trained weights the learned modules ship: data a result depends on, not code. They stay out of the
# code's identity (else every export would make its own card "other code"); ``models_id`` names them.
MODELS_PATH = "policies/learned/checkpoints"
_NOT_MODELS = f":(exclude){MODELS_PATH}"  # the git pathspec that leaves them out


def median_ms(samples: list[float]) -> float:
    return round(float(np.median(samples)) * 1e3, 3)


def print_json(result: dict, out: str | Path | None = None) -> None:
    """Print a benchmark's ``result`` as indented JSON, and write the same text to ``out`` where given."""
    import json

    text = json.dumps(result, indent=2)
    print(text)
    if out:
        Path(out).parent.mkdir(parents=True, exist_ok=True)
        Path(out).write_text(text + "\n")


def utc_now() -> str:
    """The time to the second, UTC, ISO 8601."""
    return datetime.now(UTC).strftime("%Y-%m-%dT%H:%M:%SZ")


def machine_info() -> dict:
    return {
        **code_version(),
        "when": datetime.now(UTC).strftime("%Y-%m-%d %H:%M UTC"),
        "machine": f"{platform.machine()}, {os.cpu_count()} cores, {platform.system()} {platform.release()}",
        "python": platform.python_version(),
        "mujoco": mujoco.__version__,
        "renderer": os.environ.get("MUJOCO_GL", "default"),
        "generator_version": _generator_version(),
    }


def _generator_version() -> str:
    return GENERATOR_VERSION


@cache
def code_version() -> dict:
    """The code a result comes from: ``commit`` (HEAD of the checkout this package runs from), ``dirty``
    (uncommitted changes under `CODE_PATHS`, tracked or untracked, the first few in ``dirty_paths``) and
    ``code_id``, a digest of the code under `CODE_PATHS` as it is (HEAD's trees, plus the uncommitted
    changes), equal for equal code whatever the commit; all None outside a git checkout (an installed
    wheel); ``models_id``, the digest of the shipped checkpoints (`MODELS_PATH`) together, and ``models``, each
    one's digest by file name (a checkpoint shipped after a run cannot have been read by it, so only a change
    to one of these makes the run's figures stale). Cached per process: a run's code does not change while it
    runs."""
    root = Path(__file__).resolve().parents[2]
    models_id = models_digest(root / MODELS_PATH)
    models = model_digests(root / MODELS_PATH)
    none = {"commit": None, "dirty": None, "dirty_paths": [], "code_id": None, "models_id": models_id, "models": models}
    if not (root / ".git").exists():
        return none
    try:
        commit = _git(root, "rev-parse", "HEAD").strip()
        porcelain = _git(root, "status", "--porcelain", "--", *CODE_PATHS, _NOT_MODELS).splitlines()
        status = [line[3:] for line in porcelain if line]
        code_id = code_digest(root)
    except (OSError, subprocess.CalledProcessError):
        return none
    return {
        "commit": commit,
        "dirty": bool(status),
        "dirty_paths": status[:10],
        "code_id": code_id,
        "models_id": models_id,
        "models": models,
    }


def model_digests(folder: Path) -> dict[str, str]:
    """Each shipped checkpoint's digest (16 hex digits of its SHA-256), by file name."""
    files = sorted(folder.glob("*.pt")) if folder.is_dir() else []
    return {f.name: hashlib.sha256(f.read_bytes()).hexdigest()[:16] for f in files}


def models_digest(folder: Path) -> str | None:
    """A digest of the shipped checkpoints' contents (None when there are none)."""
    files = sorted(folder.glob("*.pt")) if folder.is_dir() else []
    if not files:
        return None
    h = hashlib.sha256()
    for f in files:
        h.update(f.name.encode())
        h.update(f.read_bytes())
    return h.hexdigest()[:16]


def _git(root: Path, *args: str) -> str:
    return subprocess.run(["git", "-C", str(root), *args], capture_output=True, text=True, check=True).stdout


def code_digest(root: Path, commit: str | None = None) -> str:
    """A digest of the code under `CODE_PATHS` in the working tree at ``root``: the trees HEAD holds there,
    the uncommitted changes to them, and untracked files' contents, all but the shipped checkpoints
    (`MODELS_PATH`). A shallow clone computes it too. With ``commit``: that commit's trees alone, the digest
    a clean checkout of it has."""
    h = hashlib.sha256()
    tree = _git(root, "ls-tree", "-r", commit or "HEAD", "--", *CODE_PATHS).splitlines()
    h.update("\n".join(line for line in tree if not line.split("\t", 1)[-1].startswith(MODELS_PATH + "/")).encode())
    if commit is not None:
        return h.hexdigest()[:16]
    h.update(_git(root, "diff", "HEAD", "--binary", "--", *CODE_PATHS, _NOT_MODELS).encode())
    untracked = _git(root, "ls-files", "--others", "--exclude-standard", "--", *CODE_PATHS, _NOT_MODELS).split()
    for rel in sorted(untracked):
        h.update(rel.encode())
        h.update((root / rel).read_bytes())
    return h.hexdigest()[:16]
