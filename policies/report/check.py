"""``mjhot report --check``: every generated block is what its JSONs render to, and every agent result is
still what its agent does.

For a results block, each JSON (or each of its rows) records its agent's `mjhot.rollout.Setting` and the
behaviour fingerprint of the code that made it. The check plays each setting again on the fingerprint's
probe (`mjhot.fingerprint`, one run per distinct setting however many blocks show it) and names every block
whose agent now acts differently, with where the actions first part and the command that remakes it. A
refactor that keeps behaviour keeps every table current; a change of behaviour names exactly the blocks of
the agents it changes. Cards are current while they describe the checkpoint that ships; benchmarks are
never stale.
"""

from __future__ import annotations

import hashlib
import json
import re
import time
from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path

from mjhot.bench.common import MODELS_PATH
from mjhot.fingerprint import FingerprintRunner, first_difference
from mjhot.rollout import Setting
from policies.report.pages import BLOCKS, Block
from policies.report.provenance import ROOT


def marker(name: str) -> re.Pattern:
    """A block's markers and what lies between (the body may be empty: a block not rendered yet)."""
    n = re.escape(name)
    return re.compile(rf"(<!-- figures:{n} -->\n)(?P<body>.*?)\n?(<!-- /figures:{n} -->)", re.S)


@dataclass(frozen=True)
class Result:
    """One agent result in a JSON: where it sits, its setting and recorded fingerprint (None: not recorded)."""

    path: Path
    where: str  # "" for the file itself, "row N (label)" for a row
    setting: dict | None
    fingerprint: dict | None
    command: str


def results_in(path: Path) -> list[Result]:
    """The agent results a JSON holds: its rows' where its rows carry settings, else the file's own."""
    d = json.loads(path.read_text())
    rows = [r for r in d.get("rows", []) if isinstance(r, dict) and "setting" in r]
    if rows:
        return [
            Result(
                path,
                f"row {i} ({r.get('label') or r.get('agent')})",
                r["setting"],
                r.get("fingerprint"),
                d.get("command", ""),
            )
            for i, r in enumerate(rows)
        ]
    return [Result(path, "", d.get("setting"), d.get("fingerprint"), d.get("command", ""))]


def _sha16(path: Path) -> str | None:
    return hashlib.sha256(path.read_bytes()).hexdigest()[:16] if path.exists() else None


@dataclass
class Checker:
    """Checks blocks, fingerprinting each distinct setting once.

    :param agents: only replay settings of these agents (None: all); results of other agents are not
        replayed (a quick check of one agent's blocks).
    """

    agents: set[str] | None = None
    runner: FingerprintRunner = field(default_factory=FingerprintRunner)

    def __post_init__(self) -> None:
        self.now: dict[str, dict] = {}
        self.seconds = 0.0

    def fingerprint(self, setting: dict) -> dict:
        s = Setting(**setting)
        key = s.behaviour_key()
        if key not in self.now:
            t0 = time.process_time()
            try:
                self.now[key] = self.runner.fingerprint(s)
            except Exception as e:  # the setting no longer runs: stale, and said why
                self.now[key] = {"error": f"{type(e).__name__}: {e}"}
            self.seconds += time.process_time() - t0
        return self.now[key]

    def stale(self, result: Result) -> str | None:
        """Why ``result`` is no longer what its agent does (None: it is)."""
        rel = result.path.relative_to(ROOT) if result.path.is_relative_to(ROOT) else result.path
        at = f"{rel}{' ' + result.where if result.where else ''}"
        if result.setting is None or result.fingerprint is None:
            return f"{at} records no agent setting and behaviour fingerprint (it was made by `{result.command}`)"
        if self.agents is not None and result.setting["agent"] not in self.agents:
            return None
        now = self.fingerprint(result.setting)
        if "error" in now:
            return f"{at}: its agent no longer runs ({now['error']})"
        if now["digest"] != result.fingerprint.get("digest"):
            why = first_difference(result.fingerprint, now)
            return f"{at}: {result.setting['agent']} now behaves differently ({why})"
        return None

    def problems(self, block: Block, text: str) -> list[str]:
        """Every reason ``block`` of a page whose text is ``text`` is not current."""
        head = f"figures:{block.name} ({block.page})"
        m = marker(block.name).search(text)
        if m is None:
            return [f"{block.page} has no <!-- figures:{block.name} --> block"]
        paths = block.sources()
        if not paths:
            return [f"{head}: no source JSON (run its command)"]
        found = []
        if m.group("body") != block.render():
            found.append(f"{head}: the block differs from what its JSONs render to: run `mjhot report`")
        if block.kind == "cards":
            found += [f"{head}: {p}" for p in _card_problems(paths)]
        elif block.kind == "results":
            for path in paths:
                d = json.loads(path.read_text())
                if d.get("dirty"):
                    found.append(f"{head}: {path.name} was made with uncommitted changes ({d.get('dirty_paths')})")
                remake = f"mjhot report --remake {block.name} --json {path.name} --run"
                found += [f"{head}: {why}; remake it: {remake}" for r in results_in(path) if (why := self.stale(r))]
        return found


def _card_problems(paths: Iterable[Path]) -> list[str]:
    out = []
    for path in paths:
        d = json.loads(path.read_text())
        file = d.get("checkpoint", f"{d['module']}.pt")
        if d.get("checkpoint_sha") != _sha16(ROOT / MODELS_PATH / file):
            out.append(f"{path.name} describes another {file} than the one shipped (export it again)")
    return out


def check(texts: dict[str, str], blocks: Iterable[Block] = BLOCKS, agents: set[str] | None = None) -> list[str]:
    """Every reason a block of the pages ``texts`` (page -> its text) is not current (empty: all are)."""
    checker = Checker(agents)
    try:
        return [p for b in blocks for p in checker.problems(b, texts[b.page])]
    finally:
        checker.runner.close()
