"""The one base of `mjhot train NAME`: what every trainable module's training does around its own loop.

A trainable module is a subclass of `Trainer` (listed by name in `policies.learned.training.registry`): its
``name`` (the command's and the store's), a one-line ``description`` (`mjhot train --help`), its ``Settings``
(a frozen dataclass; each field is an option of `mjhot train NAME`), its loop (`fit`) and what it ships
(`shippable`, `card_lines`). The base owns the rest, the same for every module:

* the run folder (``--out``, default ``runs/train/NAME``): ``settings.json`` (a rerun resumes; a run with other
  settings is refused unless ``--fresh``, which empties the folder first), ``inputs.json`` (what the settings
  name, resolved to content: the digests of the datasets, frames and checkpoints the run reads, the resolved
  config of a module it runs; a resume whose inputs differ is refused too, `Trainer.inputs`), the checkpoint
  (plain data with a digest, written through `policies.learned.safe.save`), ``runs.jsonl`` (each invocation's steps,
  minutes, device and the code it started with, rewritten at every checkpoint), TensorBoard logs in ``tb/``;
* seeding and torch's threads before the model is built (`seed`), ``--device`` (CUDA is checked), the time
  budget (``--max-minutes``: checkpoint and stop) and the progress bar;
* ``--export``: the finished run's checkpoint into the package (or ``--checkpoint``), and its card: the
  markdown at ``--card`` (default docs/models/<stem>.md), its curve PNG and its JSON record beside it;
* the command line: `build_parser` (the settings' options and the common ones) and `main`.

Torch and the other heavy dependencies load inside the methods that need them: `mjhot train --help` lists the
modules without them.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import shlex
import shutil
import statistics
import sys
import time
import typing
from collections.abc import Iterable, Sequence
from dataclasses import asdict, fields
from pathlib import Path
from typing import Any, ClassVar

from tqdm import tqdm

from mjhot.bench.common import code_version, machine_info
from mjhot.episodes.dataset import load_dataset, split_of
from policies.learned import safe
from policies.learned.cards import checkpoint_text

SETTINGS = "settings.json"
RUNS = "runs.jsonl"
INPUTS = "inputs.json"
START_OVER = "use another --out, or --fresh to start over"


# -- a run's files ---------------------------------------------------------------------------------------
def jsonl(path: Path) -> list[dict]:
    if not path.exists():
        return []
    return [json.loads(line) for line in path.read_text().splitlines() if line.strip()]


def bytes_sha(paths: list[Path]) -> str:
    """The sha256 (16 hex) of the files ``paths``, names and bytes, in order: their content, wherever they are."""
    h = hashlib.sha256()
    for path in paths:
        h.update(f"{Path(path).name}\0{Path(path).stat().st_size}\0".encode())
        with open(path, "rb") as f:
            for block in iter(lambda: f.read(1 << 20), b""):
                h.update(block)
    return h.hexdigest()[:16]


def dataset_sha(name: str) -> str:
    """The content of episode dataset ``name`` (a shipped name or a file), as `bytes_sha`."""
    from mjhot.episodes.dataset import resolve_dataset_path

    return bytes_sha([resolve_dataset_path(name)])


def same_run(settings: Any, other: dict, resumable: tuple[str, ...]) -> bool:
    """Whether saved settings ``other`` describe the run ``settings`` would continue: the same values (compared
    as JSON) but for ``resumable`` ones, a setting added since the run was made counting as its default, and no
    saved setting this code no longer knows (but a resumable one)."""
    defaults = {f.name: f.default for f in fields(settings)}
    mine = {k: v for k, v in json.loads(json.dumps(asdict(settings))).items() if k not in resumable}
    return mine == {k: other.get(k, defaults[k]) for k in mine} and not set(other) - set(defaults) - set(resumable)


def invocation_code() -> dict:
    """The code this process runs (commit, uncommitted changes, digest), to be taken when a training
    invocation starts: `code_version` is cached per process, so the first call fixes it, and a commit made
    while the run trains must not be credited with it."""
    code = code_version()
    return {k: code[k] for k in ("commit", "dirty", "code_id")}


def runs_code(rows: list[dict]) -> dict:
    """The code a run was trained with, from its invocations' rows (``runs.jsonl``, ``imitation.jsonl`` or
    any rows with a ``code``), in order: the first recorded, with ``commits`` listing each recorded commit in
    order when a resumed run changed code, and ``unrecorded`` counting rows written before runs recorded
    their code (with none recorded, this process's code stands in, flagged so)."""
    codes = [r["code"] for r in rows if r.get("code")]
    unrecorded = len(rows) - len(codes)
    if not codes:
        return {**invocation_code(), "unrecorded": unrecorded, "stand_in": True} if unrecorded else invocation_code()
    commits = list(dict.fromkeys(c["commit"] for c in codes))
    code = dict(codes[0], dirty=any(c["dirty"] for c in codes))
    if len(commits) > 1:
        code["commits"] = commits
    return {**code, "unrecorded": unrecorded} if unrecorded else code


def card_machine() -> dict:
    """The machine a card's export ran on, without `code_version`'s keys: a card's code is its run's
    (`runs_code`), not the export's."""
    return {k: v for k, v in machine_info().items() if k not in code_version()}


def inference_ms(model, x, repeats: int = 30) -> float:
    """Median CPU milliseconds of ``model`` on the input ``x`` (one torch thread, no gradients): a card's
    inference cost, the thread count restored after."""
    import torch

    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    try:
        times = []
        with torch.no_grad():
            for _ in range(repeats):
                t0 = time.perf_counter()
                model(x)
                times.append(time.perf_counter() - t0)
        return round(statistics.median(times) * 1e3, 2)
    finally:
        torch.set_num_threads(threads)


def minutes(out: Path) -> float:
    """The training minutes of every invocation of the run in ``out``, summed (the card's figure)."""
    return round(sum(r["minutes"] for r in jsonl(Path(out) / RUNS)), 1)


def usable_cores() -> int:
    """The cores this process may run on (its CPU affinity where the OS has one): the vectorised env's
    processes. Not capped by ``OMP_NUM_THREADS``, which caps torch's threads a process (`cores`): a user who
    sets it to 1 to keep torch off the env workers' cores still wants a process a core."""
    return max(1, len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1)


def cores() -> int:
    """Torch threads for the heavy phases (policy updates, fits): ``OMP_NUM_THREADS`` where it is set (the
    usual cap, e.g. for test workers sharing the cores), else `usable_cores`."""
    cap = os.environ.get("OMP_NUM_THREADS", "").strip()
    return max(1, int(cap)) if cap.isdigit() else usable_cores()


# -- settings and data a run is given ------------------------------------------------------------------------
def check_types(settings: Any) -> None:
    """Each field of a settings dataclass of the type it is declared (an int, a float (an int will do), a
    string, a bool, a tuple of strings (a list will do), or None where the type allows it): else a one-line
    error naming the setting, what it got and what it takes."""
    hints = typing.get_type_hints(type(settings))
    for f in fields(settings):
        value, want = getattr(settings, f.name), hints[f.name]
        options = typing.get_args(want) if typing.get_origin(want) in (typing.Union, type(int | None)) else (want,)
        if not any(_is_a(value, t) for t in options):
            takes = " or ".join(_type_words(t) for t in options)
            flag = f"--{f.name.replace('_', '-')}"
            raise ValueError(
                f"setting {f.name} = {value!r} is a {type(value).__name__}; {f.name} takes {takes} "
                f"({flag} on the command line, {f.name}= in Python or settings.json)"
            )


def _is_a(value: Any, t: Any) -> bool:
    if t is type(None):
        return value is None
    if t is bool:
        return isinstance(value, bool)
    if t is int:
        return isinstance(value, int) and not isinstance(value, bool)
    if t is float:
        return isinstance(value, int | float) and not isinstance(value, bool)
    if t is str:
        return isinstance(value, str)
    if typing.get_origin(t) is tuple:
        inner = typing.get_args(t)[0]
        return isinstance(value, tuple | list) and all(_is_a(v, inner) for v in value)
    return True  # a type these checks do not know: the settings' own __post_init__ says


def _type_words(t: Any) -> str:
    if typing.get_origin(t) is tuple:
        inner = typing.get_args(t)[0]
        return "a list of " + {int: "whole numbers", float: "numbers", str: "strings", bool: "bools"}.get(
            inner, "values"
        )
    return {int: "a whole number", float: "a number", str: "a string", bool: "true or false"}.get(t, "None")


def check_houses(ds, split: str | None, what: str) -> None:
    """That every episode of dataset ``ds`` is in a house of the split the dataset claims (`split_of` of its
    house seed: a test set relabelled ``"split": "train"`` is refused), and that split is ``split`` (None: train
    or val; no trainer reads a test house); ``what`` reads it (for the errors)."""
    wrong = [e for e in ds.episodes if split_of(e.house_seed) != ds.split]
    if wrong:
        e = wrong[0]
        raise ValueError(
            f"{ds.name} claims the {ds.split!r} split, but {len(wrong)} of its {len(ds.episodes)} episodes are in "
            f"houses of another (episode {e.episode_id}: house seed {e.house_seed}, a {split_of(e.house_seed)} house): "
            f"{what} reads {split or 'train and val'} houses only; use a dataset of them (`mjhot generate --split`)"
        )
    if ds.split not in ((split,) if split else ("train", "val")):
        raise ValueError(
            f"{ds.name} is a {ds.split}-split dataset: {what} reads {split or 'train and val'} houses only"
        )


def check_disjoint(train: Iterable[tuple[str, int]], val: Iterable[tuple[str, int]], what: str) -> None:
    """That the houses (size, seed) a run trains on and those it validates on are apart."""
    shared = sorted(set(train) & set(val), key=lambda h: (h[1], h[0]))
    if shared:
        named = ", ".join(f"{size} {seed}" for size, seed in shared[:3])
        raise ValueError(
            f"{what}: the train and val data share {len(shared)} house(s) ({named}): validate on houses the run "
            "does not train on (a val-split dataset, or frames collected from one)"
        )


def houses_of(episodes: Iterable) -> set[tuple[str, int]]:
    return {(e.house_size, e.house_seed) for e in episodes}


def spread_episodes(dataset: str, n: int, per_house: int = 1) -> list:
    """The first ``per_house`` episodes of ``n`` houses of a val-split dataset spread evenly over its house
    list (which runs small to large: every size class is in the figure)."""
    ds = load_dataset(dataset)
    if ds.split != "val":
        raise ValueError(f"{dataset} is a {ds.split}-split dataset: val figures come from val houses")
    check_houses(ds, "val", "a run's val figures")
    houses: dict[tuple[str, int], list] = {}
    for ep in ds.episodes:
        houses.setdefault((ep.house_size, ep.house_seed), [])
        if len(houses[(ep.house_size, ep.house_seed)]) < per_house:
            houses[(ep.house_size, ep.house_seed)].append(ep)
    groups = list(houses.values())
    picks = sorted({int(i * len(groups) / max(n, 1)) for i in range(min(n, len(groups)))})
    return [ep for i in picks for ep in groups[i]]


# -- the base ----------------------------------------------------------------------------------------------
class Trainer:
    """One trainable module of `mjhot train NAME` (module docstring). A subclass sets the class attributes
    and overrides `fit` (the loop: train or resume from the checkpoint, return the summary), `shippable` (the
    finished run as the store packs it) and `card_lines` (the card's markdown, its curve drawn); where its
    options are not one per settings field, `add_settings` and `settings_from`; where its seeding is its
    library's, `seed`."""

    name: ClassVar[str] = ""
    description: ClassVar[str] = ""  # one line, for `mjhot train --help`
    Settings: ClassVar[type]  # a frozen dataclass with ``seed`` and ``device``
    CHECKPOINT: ClassVar[str] = "checkpoint.pt"
    RESUMABLE: ClassVar[tuple[str, ...]] = ("device",)  # settings a resumed run may change (the budget, ...)
    RUN_FILES: ClassVar[tuple[str, ...]] = ()  # what --fresh deletes besides the checkpoint and runs.jsonl
    RUN_FOLDERS: ClassVar[tuple[str, ...]] = ()
    RESUME_FROM: ClassVar[tuple[str, ...]] = ()  # besides the checkpoint: files a rerun resumes from
    MAX_MINUTES: ClassVar[float] = 85.0
    UNIT: ClassVar[str] = "step"  # of the progress bar
    HELP: ClassVar[dict[str, str]] = {}  # an option's help, by settings field
    CHOICES: ClassVar[dict[str, Sequence[str]]] = {}  # an option's choices, by settings field
    QUIET: ClassVar[tuple[str, ...]] = ()  # summary keys `main` does not print
    RECORD_KEYS: ClassVar[tuple[str, ...]] = ()  # card keys the JSON record beside the markdown holds

    def __init__(
        self, settings: Any, out: str | Path | None = None, fresh: bool = False, max_minutes: float | None = None
    ) -> None:
        self.settings = settings
        self.out = Path(out) if out is not None else self.default_out()
        self.fresh = bool(fresh)
        self.max_minutes = self.MAX_MINUTES if max_minutes is None else float(max_minutes)
        self.progress = True

    @classmethod
    def default_out(cls) -> Path:
        return Path("runs/train") / cls.name

    @classmethod
    def stem(cls) -> str:
        """The file stem of the module's shipped checkpoint and card."""
        from policies.learned.store import default_stem

        return default_stem(cls.name)

    @classmethod
    def of_run(cls, out: str | Path) -> Trainer:
        """The trainer of the run in ``out``, with the settings it saved (for `export`)."""
        saved = Path(out) / SETTINGS
        if not saved.exists():
            raise FileNotFoundError(f"{out} holds no {cls.name} run ({SETTINGS}): train it first")
        known = {f.name for f in fields(cls.Settings)}
        values = {k: v for k, v in json.loads(saved.read_text()).items() if k in known or k not in cls.RESUMABLE}
        unknown = sorted(set(values) - known)
        if unknown:
            raise ValueError(f"{saved} holds settings this code does not know ({', '.join(unknown)}): retrain the run")
        settings = cls.Settings(**values)
        return cls.trainer_of(settings)(settings, out)

    @classmethod
    def trainer_of(cls, settings: Any) -> type[Trainer]:
        """The trainer of a run with ``settings`` (a subclass where one base serves several modules)."""
        return cls

    # -- a run --------------------------------------------------------------------------------------------
    def train(self, progress: bool = True) -> dict:
        """Train (or resume) in the run folder until the settings' budget or ``max_minutes``; the summary."""
        self.progress = bool(progress)
        self.started = time.monotonic()
        self.deadline = self.started + 60.0 * self.max_minutes
        self.run_id = time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())
        self.code = invocation_code()  # taken when the invocation starts (see invocation_code)
        self.open()
        self.seed()
        return self.fit()

    def open(self) -> None:
        """The run folder: emptied with ``fresh``, refused when it holds a run with other settings or other
        inputs (`inputs`), the settings and inputs written; a CUDA device checked."""
        import torch

        self.out.mkdir(parents=True, exist_ok=True)
        saved = self.out / SETTINGS
        resuming = False
        if self.fresh:
            for name in (self.CHECKPOINT, RUNS, INPUTS, *self.RUN_FILES):
                (self.out / name).unlink(missing_ok=True)
            for name in self.RUN_FOLDERS:
                shutil.rmtree(self.out / name, ignore_errors=True)
        elif saved.exists() and any((self.out / n).exists() for n in (self.CHECKPOINT, *self.RESUME_FROM)):
            resuming = True
            old = json.loads(saved.read_text())
            if not same_run(self.settings, old, self.RESUMABLE):
                new = json.loads(json.dumps(asdict(self.settings)))
                diff = {k: (old.get(k), v) for k, v in new.items() if old.get(k) != v and k not in self.RESUMABLE}
                other = f"{self.out} holds a {self.name} run with other settings {diff} (old, new)"
                raise ValueError(f"{other}: {START_OVER}")
            if not (self.out / INPUTS).exists():
                raise ValueError(
                    f"{self.out} holds a {self.name} run from before runs recorded their inputs ({INPUTS}): what it "
                    f"trained on cannot be checked; {START_OVER}"
                )
        if self.settings.device.startswith("cuda") and not torch.cuda.is_available():
            raise ValueError("--device cuda: torch sees no CUDA device here; use --device cpu")
        if not resuming:
            (self.out / INPUTS).unlink(missing_ok=True)
        self.check_inputs(self.inputs())
        saved.write_text(json.dumps(asdict(self.settings), indent=2))

    def inputs(self) -> dict[str, Any]:
        """What the run reads that its settings name but do not hold, resolved to content, by what it is
        (e.g. ``"dataset train"``: the file's sha; ``"checkpoint init"``: the checkpoint's digest): recorded in
        ``inputs.json`` when the run starts and compared when it resumes (`check_inputs`). None by default."""
        return {}

    def check_inputs(self, found: dict[str, Any]) -> None:
        """Record ``found`` (`inputs`, or what the run loaded once set up, e.g. the checkpoints of the modules it
        runs) in ``inputs.json``, refusing a resume whose inputs differ from what the run recorded, each
        difference named."""
        path = self.out / INPUTS
        old = json.loads(path.read_text()) if path.exists() else {}
        found = json.loads(json.dumps(found))
        diff = [f"{k}: {old[k]} then, {v} now" for k, v in found.items() if k in old and old[k] != v]
        if diff:
            other = f"{self.out} holds a {self.name} run made with other inputs ({'; '.join(diff)})"
            raise ValueError(f"{other}: {START_OVER}")
        if any(k not in old for k in found):
            path.write_text(json.dumps({**old, **found}, indent=2) + "\n")

    def loaded_checkpoints(self, since: int = 0) -> dict[str, str]:
        """The checkpoints this process loaded through the store since its ``since``-th load
        (`policies.learned.store.LOADED`), as `check_inputs` records them: ``"checkpoint NAME"`` -> digest."""
        from policies.learned.store import LOADED

        out: dict[str, list[str]] = {}
        for name, _, digest in LOADED[since:]:
            out.setdefault(f"checkpoint {name}", [])
            if digest not in out[f"checkpoint {name}"]:
                out[f"checkpoint {name}"].append(digest)
        return {k: ", ".join(sorted(v)) for k, v in out.items()}

    def seed(self) -> None:
        """Seed torch and set its threads (`threads`) before the model is built."""
        import torch

        torch.manual_seed(self.settings.seed)
        torch.set_num_threads(self.threads())

    def threads(self) -> int:
        return cores()

    def fit(self) -> dict:
        """The module's loop: train, or resume from the checkpoint, to the budget; the run's summary (with
        ``finished``)."""
        raise NotImplementedError

    @property
    def checkpoint(self) -> Path:
        return self.out / self.CHECKPOINT

    @property
    def tb_dir(self) -> Path:
        return self.out / "tb"

    def resuming(self) -> bool:
        return self.checkpoint.exists() and not self.fresh

    def save_checkpoint(self, state: dict) -> None:
        from policies.learned.store import save

        save(self.checkpoint, state)

    def load_checkpoint(self) -> dict:
        """The run's checkpoint, as plain data checked against its digest (`policies.learned.safe.load`)."""
        fix = "start the run over with --fresh (or use another --out)"
        return safe.load(self.checkpoint, fix, map_location=self.settings.device, what="training checkpoint")

    def tensorboard(self):
        from torch.utils.tensorboard import SummaryWriter

        return SummaryWriter(str(self.tb_dir))

    def progress_bar(self, total: int, initial: int = 0) -> tqdm:
        return tqdm(total=total, initial=initial, desc=f"train {self.name}", unit=self.UNIT, disable=not self.progress)

    def out_of_time(self) -> bool:
        return time.monotonic() > self.deadline

    def minutes_so_far(self) -> float:
        return (time.monotonic() - self.started) / 60.0

    def log_invocation(self, start: int, to: int) -> None:
        """This invocation's row of ``runs.jsonl`` (steps from, to, minutes so far, the code it started
        with), rewritten at every checkpoint: a run stopped by a kill keeps the time it trained up to its last
        checkpoint."""
        path = self.out / RUNS
        rows = [r for r in jsonl(path) if r.get("run") != self.run_id]
        row = {"run": self.run_id, "from": int(start), "to": int(to), "minutes": round(self.minutes_so_far(), 2)}
        rows.append({**row, "device": self.settings.device, "code": self.code})
        tmp = path.with_name(path.name + ".tmp")
        tmp.write_text("".join(json.dumps(r) + "\n" for r in rows))
        tmp.replace(path)

    # -- shipping -----------------------------------------------------------------------------------------
    def export(self, command: str, card: str | Path | None = None, dest: str | Path | None = None) -> Path:
        """Ship the finished run: its checkpoint (`shippable`) into the package (or to ``dest``) and, with
        ``card``, its card (`write_card`)."""
        from policies.learned.store import checkpoint_path, save

        packed = self.shippable(command)
        dest = checkpoint_path(self.name) if dest is None else Path(dest)
        save(dest, packed)
        if card is not None:
            self.write_card(packed["card"], dest, Path(card))
        return dest

    def shippable(self, command: str) -> dict:
        """The finished run as the store packs it (`policies.learned.store.pack`), its card naming ``command``;
        an error saying what to run first where the run is not finished."""
        raise NotImplementedError

    def write_card(self, card: dict, checkpoint: Path, path: Path) -> None:
        """The card of ``checkpoint``: the markdown at ``path`` (`card_lines`), the curve PNG and the JSON record
        (`record`) beside it."""
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        lines = self.card_lines(card, checkpoint, path.with_name(f"{path.stem}_curve.png"))
        path.write_text("\n".join(lines) + "\n")
        path.with_suffix(".json").write_text(json.dumps(self.record(card, checkpoint), indent=2) + "\n")

    def card_lines(self, card: dict, checkpoint: Path, curve: Path) -> list[str]:
        """The card's markdown lines; draws its curve at ``curve``."""
        raise NotImplementedError

    def card_header(self, title: str, card: dict, checkpoint: Path, weights: str = "float16") -> list[str]:
        """The lines every card opens with: the title, what wrote it, the command, the checkpoint's file."""
        return [
            f"# {title}",
            "",
            f"Written by `mjhot train {self.name} --export` from the checkpoint's own card; do not edit by hand.",
            "",
            f"- Command: `{card.get('command', '?')}`",
            f"- Checkpoint: `{checkpoint_text(checkpoint)}`, "
            f"{checkpoint.stat().st_size / 1e6:.2f} MB ({weights}), {card['parameters']:,} parameters",
        ]

    def record(self, card: dict, checkpoint: Path) -> dict:
        """The card's figures as JSON beside its markdown (what the README's models table and test_shipped
        read): `RECORD_KEYS`, then the module, tied to the checkpoint file by its sha, and the code that made it."""
        code = card.get("code", {})
        machine = card.get("machine", {})
        return {
            **{k: card[k] for k in self.record_keys(card)},
            "module": self.name,
            "checkpoint": checkpoint.name,
            "checkpoint_sha": file_sha(checkpoint),
            "machine": machine.get("machine"),
            "when": machine.get("when"),
            "commit": code.get("commit"),
            "dirty": code.get("dirty"),
            "code_id": code.get("code_id"),
            **{k: code[k] for k in ("commits", "unrecorded", "stand_in") if k in code},  # a resumed run's commits
            "checkpoint_bytes": checkpoint.stat().st_size,
        }

    def record_keys(self, card: dict) -> tuple[str, ...]:
        """The card keys the JSON record holds (before the module, checkpoint and code)."""
        return self.RECORD_KEYS

    # -- the command line ---------------------------------------------------------------------------------
    @classmethod
    def defaults(cls) -> Any:
        """The settings the command's options default to."""
        return cls.Settings()

    @classmethod
    def add_settings(cls, parser: argparse.ArgumentParser) -> None:
        """One option a settings field (``--per-house`` for ``per_house``), defaulting to `defaults`: a flag
        pair for a bool, `CHOICES` and `HELP` where given."""
        defaults = asdict(cls.defaults())
        for f in fields(cls.Settings):
            if f.name not in defaults or f.name in cls.fixed():
                continue
            value, flag = defaults[f.name], f"--{f.name.replace('_', '-')}"
            extra: dict[str, Any] = {"help": cls.HELP[f.name]} if f.name in cls.HELP else {}
            if f.name in cls.CHOICES:
                extra["choices"] = cls.CHOICES[f.name]
            if isinstance(value, bool):
                parser.add_argument(flag, action=argparse.BooleanOptionalAction, default=value, **extra)
            else:
                parser.add_argument(flag, type=type(value), default=value, **extra)

    @classmethod
    def fixed(cls) -> dict[str, Any]:
        """Settings the command does not take, by field: the trainer's own (a flat baseline's name)."""
        return {}

    @classmethod
    def settings_from(cls, args: argparse.Namespace) -> Any:
        values = {k: v for k, v in vars(args).items() if k in {f.name for f in fields(cls.Settings)}}
        return cls.Settings(**{**values, **cls.fixed()})

    @classmethod
    def build_parser(cls) -> argparse.ArgumentParser:
        p = argparse.ArgumentParser(
            prog=f"mjhot train {cls.name}",
            description=sys.modules[cls.__module__].__doc__,
            formatter_class=argparse.RawDescriptionHelpFormatter,
        )
        cls.add_settings(p)
        p.add_argument("--max-minutes", type=float, default=cls.MAX_MINUTES, help="checkpoint and stop after this long")
        p.add_argument("--out", default=str(cls.default_out()), help="run folder; a rerun resumes")
        p.add_argument("--fresh", action="store_true", help="start over instead of resuming")
        p.add_argument("--export", action="store_true", help="ship the finished model in the package, with its card")
        p.add_argument("--card", default=f"docs/models/{cls.stem()}.md", help="card path for --export")
        p.add_argument(
            "--checkpoint",
            default=None,
            help=f"where --export writes the checkpoint (default: the package's {cls.stem()}.pt, what the agents "
            "load); another path ships a candidate that the modules load with checkpoint=...",
        )
        return p

    @classmethod
    def main(cls, argv: list[str] | None = None) -> int:
        argv = sys.argv[1:] if argv is None else argv
        summary = cls.command(cls.build_parser().parse_args(argv), argv)
        print(json.dumps({k: v for k, v in summary.items() if k not in cls.QUIET}, indent=2))
        if not summary.get("finished", True):
            print("stopped after --max-minutes: run the same command to resume", file=sys.stderr)
        return 0

    @classmethod
    def command(cls, args: argparse.Namespace, argv: list[str]) -> dict:
        """What `mjhot train NAME` runs: train (or resume), then ``--export`` a finished run."""
        trainer = cls(cls.settings_from(args), args.out, fresh=args.fresh, max_minutes=args.max_minutes)
        summary = trainer.train()
        if args.export and summary["finished"]:
            command = shlex.join(["mjhot", "train", cls.name, *argv])
            dest = trainer.export(command, args.card, args.checkpoint or None)
            summary.update(exported=str(dest), card=args.card)
        return summary


def file_sha(path: Path) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()[:16]
