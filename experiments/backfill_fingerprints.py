"""Give every published result made before behaviour fingerprints existed the fingerprint of the code that
made it (a one-off migration, kept to show how it was done).

For each result JSON under docs/results (and docs/media/failures.json) it reads the agent settings of the
result or of each of its rows (older paired and sweep rows name only a label: the settings come from the
command that made them), finds the commit of the code that made it (the recorded commit, or the commit of
this history with the same code digest), checks that commit out in a worktree and fingerprints the settings
there with `experiments/fingerprint_at_commit.py`. Each result then records its ``setting`` (in full, as that
code ran it) and its ``fingerprint``. The same settings are fingerprinted under the working tree's code, and
the table printed at the end says which results the working tree's agents still reproduce on the probe: the
others are stale, and ``mjhot report --check`` names them.

    python experiments/backfill_fingerprints.py [--write] [--only PATTERN]
"""

from __future__ import annotations

import argparse
import json
import os
import shlex
import subprocess
import sys
import tempfile
from collections import defaultdict
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PROBE_SCRIPT = ROOT / "experiments" / "fingerprint_at_commit.py"
WORKTREES = Path(tempfile.gettempdir()) / "mjhot-backfill"


def _git(*args: str) -> str:
    return subprocess.run(["git", "-C", str(ROOT), *args], capture_output=True, text=True, check=True).stdout


def _in_history(commit: str) -> bool:
    return subprocess.run(["git", "-C", str(ROOT), "cat-file", "-e", f"{commit}^{{commit}}"]).returncode == 0


def _variants(command: str) -> dict[str, tuple[str, dict]]:
    words = shlex.split(command)
    out = {}
    for i, w in enumerate(words):
        if w == "--variant":
            label, name, text = words[i + 1 : i + 4]
            out[label] = (name, json.loads(text))
    return out


def entries(path: Path, d: dict) -> list[dict]:
    """The results in one JSON: where each sits (``row``: None for the file itself), its commit and code
    digest, and the settings to fingerprint (``config`` None: evaluate's default for the agent then)."""
    if "rows" in d and path.name.startswith("paired_"):
        variants = _variants(d["command"])
        out = []
        for i, row in enumerate(d["rows"]):
            name, kwargs = variants.get(row["agent"], (row["agent"], {}))
            request = {"agent": name, "agent_kwargs": kwargs, "config": None}
            out.append({"row": i, "commit": row["commit"], "code_id": row["code_id"], "request": request})
        return out
    if path.name == "k_sweep.json":
        code = {inv["commit"]: inv["code_id"] for inv in d["invocations"]}
        return [
            {
                "row": i,
                "commit": row["commit"],
                "code_id": code[row["commit"]],
                "request": {"agent": "htp", "agent_kwargs": {"config": row["config"]}, "config": None},
            }
            for i, row in enumerate(d["rows"])
        ]
    if path.name == "failures.json":
        agent = d["run_title"].split(" on ")[0]
        return [
            {"row": None, "commit": d["commit"], "code_id": d["code_id"], "request": {"agent": agent, "config": None}}
        ]
    if "agent" in d and "config" in d and d.get("agent"):
        request = {k: d.get(k) for k in ("agent", "agent_kwargs", "config", "camera", "sensors")}
        return [{"row": None, "commit": d["commit"], "code_id": d["code_id"], "request": request}]
    return []


def sources() -> list[Path]:
    skip = ("calibration_", "objectnav_breakdown_", "tune_")
    found = [p for p in sorted((ROOT / "docs/results").glob("*.json")) if not p.name.startswith(skip)]
    return [*found, ROOT / "docs/media/failures.json"]


def commits_of(code_id: str, commit: str, cache: dict) -> list[str]:
    """Commits of this history whose code has digest ``code_id``: the recorded one first when it is there.
    (A run may have read a checkpoint that was committed only after it, with the same code: the later
    commits of the same code are tried when the first cannot run the setting.)"""
    if code_id not in cache:
        from mjhot.bench.common import code_digest

        cache[code_id] = [
            c for c in _git("rev-list", "--max-count=300", "HEAD").split() if code_digest(ROOT, c) == code_id
        ]
    same = cache[code_id]
    found = ([commit] if _in_history(commit) else []) + [c for c in reversed(same) if c != commit]
    if not found:
        raise SystemExit(f"no commit of this history has code digest {code_id} (recorded commit {commit})")
    return found


def worktree(commit: str) -> Path:
    wt = WORKTREES / commit[:10]
    if not wt.exists():
        WORKTREES.mkdir(parents=True, exist_ok=True)
        _git("worktree", "add", "--detach", str(wt), commit)
        # The package maps mjhot.xml to xml/ (pyproject's package-dir): give the checkout the same layout, so
        # its own robot MJCF is the one imported.
        if not (wt / "mjhot" / "xml").exists():
            (wt / "mjhot" / "xml").symlink_to("../xml")
    return wt


def run_probe(root: Path, requests: list[dict]) -> list[dict]:
    with tempfile.NamedTemporaryFile("w", suffix=".json", delete=False) as f:
        json.dump(requests, f)
    env = {**os.environ, "PYTHONPATH": str(root), "MUJOCO_GL": "egl", "OMP_NUM_THREADS": "1"}
    done = subprocess.run(
        [sys.executable, str(PROBE_SCRIPT), f.name], cwd=root, env=env, capture_output=True, text=True
    )
    if done.returncode != 0:
        raise SystemExit(f"probe at {root} failed:\n{done.stderr[-3000:]}")
    return json.loads(done.stdout.splitlines()[-1])


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--write", action="store_true", help="write setting and fingerprint into the JSONs")
    ap.add_argument("--only", nargs="+", default=[""], help="only JSONs whose name contains one of these")
    args = ap.parse_args()
    todo = []
    for path in sources():
        if not any(pattern in path.name for pattern in args.only):
            continue
        d = json.loads(path.read_text())
        for e in entries(path, d):
            todo.append({**e, "path": path})
    cache: dict = {}
    for e in todo:
        e["candidates"] = commits_of(e["code_id"], e["commit"], cache)
    for attempt in range(3):
        by_commit: dict[str, list[dict]] = defaultdict(list)
        for e in todo:
            if ("old" not in e or "error" in e["old"]) and attempt < len(e["candidates"]):
                e["at"] = e["candidates"][attempt]
                by_commit[e["at"]].append(e)
        for commit, group in by_commit.items():
            unique = {json.dumps(e["request"], sort_keys=True): e["request"] for e in group}
            print(f"{commit[:10]}: {len(unique)} settings for {len(group)} results", file=sys.stderr, flush=True)
            got = dict(zip(unique, run_probe(worktree(commit), list(unique.values())), strict=True))
            for e in group:
                e["old"] = got[json.dumps(e["request"], sort_keys=True)]
    # The same settings under this working tree's code (the package's own fingerprint).
    from mjhot.fingerprint import FingerprintRunner
    from mjhot.rollout import Setting

    runner = FingerprintRunner()
    now: dict[str, dict] = {}
    for e in todo:
        if "error" in e["old"]:
            continue
        s = e["old"]["setting"]
        key = json.dumps(s, sort_keys=True)
        if key not in now:
            try:
                setting = Setting(s["agent"], s["agent_kwargs"], s["config"], s["camera"], s["sensors"])
                now[key] = runner.fingerprint(setting)
            except Exception as err:  # this code cannot run it any more: stale, said below
                now[key] = {"digest": f"error: {type(err).__name__}: {err}"}
            print(f"now: {s['agent']} {json.dumps(s['agent_kwargs'])[:60]}: {now[key]['digest']}", file=sys.stderr)
        e["now"] = now[key]
    report = []
    for e in todo:
        rel = f"{e['path'].relative_to(ROOT)}" + (f" row {e['row']}" if e["row"] is not None else "")
        if "error" in e["old"]:
            report.append((rel, e["at"][:7], "error", e["old"]["error"][:120]))
            continue
        same = e["now"]["digest"] == e["old"]["fingerprint"]["digest"]
        report.append((rel, e["at"][:7], "same" if same else "DIFFERS", e["old"]["fingerprint"]["digest"]))
    for r in report:
        print(" | ".join(r))
    out = ROOT / "runs" / "backfill_fingerprints.json"
    out.parent.mkdir(exist_ok=True)
    out.write_text(json.dumps([{k: (str(v) if k == "path" else v) for k, v in e.items()} for e in todo], indent=1))
    if args.write:
        for path in {e["path"] for e in todo}:
            d = json.loads(path.read_text())
            for e in (e for e in todo if e["path"] == path and "error" not in e["old"]):
                target = d if e["row"] is None else d["rows"][e["row"]]
                target["setting"] = e["old"]["setting"]
                # computed_at: the commit whose code ran the probe (the result's own, or one of the same code)
                by = f"experiments/{Path(__file__).name}"
                target["fingerprint"] = {**e["old"]["fingerprint"], "computed_at": e["at"], "by": by}
            path.write_text(json.dumps(d, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
