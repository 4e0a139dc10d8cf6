"""Where a figure comes from, in one line: the command, machine, time and commit its JSON records."""

from __future__ import annotations

import subprocess
from functools import cache
from pathlib import Path

# The checkout whose README and docs the report writes (the report runs from a git checkout, not a wheel).
ROOT = Path(__file__).resolve().parents[2]


def git(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run(["git", "-C", str(ROOT), *args], capture_output=True, text=True)


@cache  # git's answer does not change while one report is made
def in_history(commit: str) -> bool:
    return git("cat-file", "-e", f"{commit}^{{commit}}").returncode == 0


def commit_text(d: dict) -> str:
    """The short commit a result was made at. A commit this history lacks (made by work that landed later as
    one commit of the same code) is said so, with the code digest it recorded."""
    c = d.get("commit")
    if not c:
        return "commit unknown"
    dirty = " with uncommitted changes" if d.get("dirty") else ""
    if in_history(c) or not d.get("code_id"):
        return f"commit `{c[:7]}`{dirty}"
    return f"commit `{c[:7]}`{dirty} (not in this history; code digest `{d['code_id']}`)"


def machine(d: dict) -> str:
    """The machine without its kernel build: ``x86_64, 2 cores``."""
    return ", ".join(d.get("machine", "?").split(", ")[:2])


def made(d: dict, default_command: str = "") -> str:
    """``command`` on machine, time, commit (and whether the run was resumed): one JSON's provenance."""
    resumed = " (resumed)" if d.get("resumed") else ""
    return f"`{d.get('command') or default_command}` on {machine(d)}, {d.get('when', '?')}, {commit_text(d)}{resumed}"


def sources_line(ds: list[dict], where: str) -> str:
    """One line for a table made from several JSONs: how many, when, on which machines, at which commits;
    each JSON under ``where`` holds its own command, machine, time, commit, code digest and fingerprint."""
    if not ds:
        return ""
    days = sorted({d.get("when", "?")[:10] for d in ds})
    when = days[0] if len(days) == 1 else f"{days[0]} to {days[-1]}"
    machines = sorted({machine(d) for d in ds})
    commits = list(dict.fromkeys(str(d.get("commit") or "?")[:7] for d in sorted(ds, key=lambda d: d.get("when", ""))))
    shown = ", ".join(f"`{c}`" for c in commits[:4]) + (f" and {len(commits) - 4} more" if len(commits) > 4 else "")
    runs = "1 run" if len(ds) == 1 else f"{len(ds)} runs"
    return (
        f"Made by {runs} on {'; '.join(machines)}, {when}, at commits {shown} (command, time, commit, code digest "
        f"and behaviour fingerprint in each of `{where}`)."
    )
