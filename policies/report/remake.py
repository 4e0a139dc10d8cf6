"""``mjhot report --remake NAME``: make a block's JSONs again with the code in the tree, from what each JSON
records (a stale block's fix, and how every table is reproduced).

- An evaluation summary (`mjhot evaluate`) is run again with its recorded setting (agent, keyword
  arguments, task config, camera, sensors), dataset and stride, in process (`mjhot.evaluate.evaluate`), into
  ``runs/remake/<name>``, and its summary replaces the JSON.
- A comparison (`mjhot compare`, or the paired runs before it) runs each row's setting on the recorded
  dataset and stride, then compares the runs into the JSON.
- A JSON made by another ``mjhot`` command (a benchmark, a card) is made by running that command again.
- Anything else (a one-off experiment) is named with its command, to run by hand.

Without ``--run`` it only prints what it would do.
"""

from __future__ import annotations

import json
import shlex
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

from mjhot.bench.common import machine_info
from mjhot.compare import compare
from mjhot.evaluate import evaluate
from mjhot.tasks.longhot import LongHOTConfig, RewardWeights
from policies.report.pages import BLOCKS
from policies.report.provenance import ROOT

RUNS = Path("runs/remake")
# Commands of scripts that became mjhot commands or experiments: what a JSON they made is remade with now.
RENAMED = {
    "python scripts/readme_media.py": "mjhot media world",
    "python scripts/path_length_histogram.py": "mjhot media paths",
    "python scripts/failure_videos.py": "mjhot failures",
    "python scripts/calibrate_htp.py": "mjhot calibrate",
    "python scripts/k_sweep.py": "python experiments/k_sweep.py",
    "python scripts/objectnav_breakdown.py": "python experiments/objectnav_breakdown.py",
}


# What --remake runs itself; any other command is named, to run by hand.
RUNNABLE = ("mjhot ", "python experiments/", "python -m ")


def current(command: str, path: Path) -> str:
    """``command`` as it is run today (a renamed script's new command; PointNav's table now comes from
    ``mjhot evaluate --task pointnav``, written to ``path``)."""
    if command.startswith("python scripts/pointnav_eval.py"):
        rest = command.removeprefix("python scripts/pointnav_eval.py")
        return f"mjhot evaluate --task pointnav{rest} --out {path.relative_to(ROOT)}"
    for old, new in RENAMED.items():
        if command.startswith(old):
            return new + command.removeprefix(old)
    return command


@dataclass(frozen=True)
class Step:
    """One thing to do to remake one JSON: ``what`` in words, ``run()`` to do it."""

    what: str
    run: object  # a callable of no arguments


def _option(command: str, name: str) -> str | None:
    words = shlex.split(command)
    return words[words.index(name) + 1] if name in words[:-1] else None


def _evaluate(setting: dict, dataset: str, out: Path, stride: int, episodes: int | None, workers: int, command: str):
    config = dict(setting["config"])
    config["reward"] = RewardWeights(**config.get("reward", {}))
    return evaluate(
        setting["agent"],
        dataset,
        out,
        episodes=episodes,
        stride=stride,
        workers=workers,
        agent_kwargs=setting.get("agent_kwargs") or {},
        config=LongHOTConfig(**config),
        camera=setting.get("camera") or None,
        sensors=setting.get("sensors") or "paper",
        command=command,
        fingerprint=True,
    )


def _summary_step(path: Path, d: dict, workers: int, command: str) -> Step:
    stride = int(_option(d.get("command", ""), "--stride") or d.get("stride") or 1)
    episodes = _option(d.get("command", ""), "--episodes")
    out = ROOT / RUNS / path.stem
    what = f"{path.name}: {d['agent']} on {d['dataset']} (one in {stride}) into {out.relative_to(ROOT)}"

    def run() -> None:
        _evaluate(d["setting"], d["dataset"], out, stride, int(episodes) if episodes else None, workers, command)
        path.write_text((out / "summary.json").read_text())

    return Step(what, run)


def _paired_step(path: Path, d: dict, workers: int, command: str) -> Step:
    runs = [ROOT / RUNS / path.stem / row["agent"] for row in d["rows"]]
    labels = [row["agent"] for row in d["rows"]]
    what = f"{path.name}: {', '.join(labels)} on {d['dataset']} (one in {d['stride']}), then mjhot compare"

    def run() -> None:
        for row, out in zip(d["rows"], runs, strict=True):
            _evaluate(row["setting"], d["dataset"], out, int(d["stride"]), None, workers, command)
        result = compare(runs, labels)
        made = {"command": command, **machine_info(), "stride": d["stride"], **result}
        path.write_text(json.dumps(made, indent=2) + "\n")

    return Step(what, run)


def _command_step(path: Path, command: str) -> Step:
    def run() -> None:
        words = shlex.split(command)
        program = [sys.executable, "-m", "mjhot.cli"] if words[0] == "mjhot" else [sys.executable]
        subprocess.run([*program, *words[1:]], cwd=ROOT, check=True)

    return Step(f"{path.name}: {command}", run)


def plan(name: str, workers: int = 2, only: list[str] | None = None) -> tuple[list[Step], list[str]]:
    """What remaking block ``name`` takes: the steps, and what must be run by hand.

    :param only: remake only these of the block's JSONs (paths or file names).
    """
    block = next((b for b in BLOCKS if b.name == name), None)
    if block is None:
        raise ValueError(f"no block {name!r}: the blocks are {', '.join(b.name for b in BLOCKS)}")
    paths = block.sources()
    if only:
        wanted = {Path(p).name for p in only}
        unknown = wanted - {p.name for p in paths}
        if unknown:
            raise ValueError(
                f"{sorted(unknown)} are not JSONs of block {name}: its JSONs are {[p.name for p in paths]}"
            )
        paths = [p for p in paths if p.name in wanted]
    # What the remade JSONs record as their command: this remake.
    remade = shlex.join(["mjhot", "report", "--remake", name, *(["--json", *only] if only else []), "--run"])
    steps, by_hand = [], []
    for path in paths:
        d = json.loads(path.read_text())
        command = current(d.get("command", ""), path)
        if d.get("per_episode") and d.get("rows") and all("setting" in r for r in d["rows"]):
            steps.append(_paired_step(path, d, workers, remade))
        elif "setting" in d and "dataset" in d and command.startswith("mjhot evaluate"):
            steps.append(_summary_step(path, d, workers, remade))
        elif command.startswith(("mjhot ", "python experiments/", "python -m ")) and not command.startswith(
            "mjhot report"
        ):
            steps.append(_command_step(path, command))
        else:
            by_hand.append(f"{path.relative_to(ROOT)}: made by `{command or 'an unrecorded command'}`")
    return steps, by_hand
