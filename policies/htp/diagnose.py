"""`mjhot diagnose RUN`: where an HTP run's failed episodes spend their steps, and why they fail.

Each episode is played again with the run's own agent, settings and episode seed (`mjhot.rollout`; it must
end as the recorded row did) while a `StepLedger` watches it:

* every step goes to one phase of the agent: ``scan`` (the initial look around), ``explore`` (to the chosen
  frontier), ``revisit`` (no frontier left: back to an old node to look again), ``approach`` (pick-drop on
  its way to an object: driving to its view, turning to it, object navigation) and ``act`` (PICKUP or DROP);
  ``wedged`` counts the FORWARD steps that collided and moved the robot less than 2 cm, in any phase;
* the frontier goals the explorer chose: how many, and how many of them it came back to after leaving them
  (``returns``);
* per object (targets, container, goal): the first step the camera showed it within the discovery distance
  (the segmentation render, `policies.learned.frames.true_view`, closeness above HTP's ``discover_threshold``),
  the first step HTP's memory counted it discovered, picked, delivered.

  For each registration, how far from the object's true position the memory placed it (``misplaced_m``, at the
  first step it counted the object discovered: the best view's sighting, else its node).

A failed episode then gets its first cause, in the order the task needs them: ``not found`` (an object it
still needed neither came into view within the discovery distance nor was counted discovered: exploration),
``misplaced`` (never in view within that distance, and counted discovered only more than `MISPLACED_M` from
where it is: a closeness estimate from afar or a phantom of the closeness module), ``seen, not registered``
(in view, but the closeness module never made it discovered: perception), ``found, not transported``
(discovered, yet not picked or not delivered: pick-drop, object navigation or the time left).
``RUN/diagnosis.json`` holds the rows and the summary (with the run's setting and provenance), and the
summary is printed.

    mjhot diagnose runs/val_nearest                 # the failed episodes
    mjhot diagnose runs/val_nearest --all --workers 2
"""

from __future__ import annotations

import argparse
import json
import shlex
from collections import Counter
from contextlib import ExitStack
from pathlib import Path

import numpy as np
from tqdm import tqdm

from mjhot.bench.common import code_version, machine_info
from mjhot.evaluate import RESULTS
from mjhot.failures import run_setting
from mjhot.parallel import process_pool
from mjhot.rollout import EpisodeWorker, Observer, play
from policies.htp.fsm import Kind
from policies.htp.modules import DROP, FORWARD, PICKUP
from policies.learned.frames import true_view

PHASES = ("scan", "explore", "revisit", "approach", "act")
CAUSES = ("not found", "misplaced", "seen, not registered", "found, not transported")
MISPLACED_M = 2.0  # a registration this far from the object's true position is a wrong one
WEDGED_M = 0.02  # a FORWARD that collided and moved less than this is a wedged step
RETURN_M = 0.75  # a frontier goal this close to an earlier one (left in between) is a return to it


class StepLedger(Observer):
    """Counts where an HTP agent's steps go in one episode (module docstring); ``row()`` gives the result.

    :param agent: the `policies.htp.agent.HTPAgent` playing (read, never changed).
    :param env: the environment it plays in (its task's ground truth: true pose, segmentation, outcomes).
    """

    def __init__(self, agent, env) -> None:
        self.agent, self.env = agent, env
        self.phases: Counter[str] = Counter()
        self.wedged = 0
        self.acts = {"PICKUP": 0, "DROP": 0}
        self.done = {"PICKUP": 0, "DROP": 0}
        self.goals: list[np.ndarray] = []
        self.returns = 0
        self.travelled = 0.0
        self.first: dict[str, list[int | None]] = {}
        self.misplaced_m: list[float | None] = []
        self._pose: np.ndarray | None = None
        self._held = 0
        self._t = 0

    def _true_pose(self) -> np.ndarray:
        return np.asarray(self.env.task.robot.true_pose(self.env.physics), dtype=np.float64)

    def start(self, time_step) -> None:
        k = int(np.asarray(time_step.observation["goal_state"]).shape[0])
        self.first = {key: [None] * (k + 2) for key in ("seen", "registered", "picked", "delivered")}
        self.misplaced_m = [None] * (k + 2)
        self._pose = self._true_pose()
        self._see(k)

    def _note(self, key: str, flags: np.ndarray) -> None:
        for obj in np.flatnonzero(flags):
            if self.first[key][obj] is None:
                self.first[key][obj] = self._t

    def _see(self, k: int) -> None:
        threshold = self.agent.config.discover_threshold
        self._note("seen", true_view(self.env.task, self.env.physics, k).closeness > threshold)

    def phase(self, action: int) -> str:
        """The phase of the step the agent just chose ``action`` for."""
        agent = self.agent
        if action in (PICKUP, DROP):
            return "act"
        if agent.subtask is None or agent.subtask.kind is Kind.EXPLORE:
            if agent.subtask is None and agent.config.initial_scan and agent.t <= agent.full_turn - 1:
                return "scan"
            explorer = agent.explorer
            revisiting = explorer.goal is None and (explorer._revisit is not None or explorer._scan > 0)
            return "revisit" if revisiting else "explore"
        return "approach"

    def before_step(self, time_step, action: int) -> None:
        agent = self.agent
        name = self.phase(action)
        self.phases[name] += 1
        if action in (PICKUP, DROP):
            self.acts["PICKUP" if action == PICKUP else "DROP"] += 1
        self._held = int((np.asarray(time_step.observation["hand_state"]) > 0.5).sum())
        goal = agent.explorer.goal
        if name == "explore" and goal is not None and (not self.goals or np.hypot(*(goal - self.goals[-1])) > RETURN_M):
            if any(np.hypot(*(goal - g)) <= RETURN_M for g in self.goals[:-1]):
                self.returns += 1
            self.goals.append(goal.copy())
        if agent.ctx is not None:
            known = np.asarray(agent.memory.discovered(agent.ctx, agent.config.discover_threshold)[0], dtype=bool)
            new = [o for o in np.flatnonzero(known) if self.first["registered"][o] is None]
            self._note("registered", known)
            if new:
                truth = np.asarray(self.env.task.prop_positions(self.env.physics))[:, :2]
                for o in new:
                    guess = self._where(int(o))
                    if guess is not None:
                        self.misplaced_m[o] = round(float(np.hypot(*(guess - truth[o]))), 2)

    def _where(self, obj: int) -> np.ndarray | None:
        """Where the agent's graph places ``obj`` (its best view's sighting, else that view's node), None if
        it holds none (the memory of the "w/o graph" ablation). The agent's map frame is the house's while the
        sensors are noiseless (odometry starts at the true start pose)."""
        g = self.agent.graph
        if g is None:
            return None
        xy, score = g.seen_at(obj)
        return xy if score > 0 else None

    def after_step(self, env, action: int, time_step) -> None:
        self._t += 1
        pose = self._true_pose()
        assert self._pose is not None
        moved = float(np.hypot(*(pose[:2] - self._pose[:2])))
        self.travelled += moved
        self._pose = pose
        info = env.task.last_info
        if action == FORWARD and info.get("collided") and moved < WEDGED_M:
            self.wedged += 1
        obs = time_step.observation
        hand, delivered = np.asarray(obs["hand_state"]) > 0.5, np.asarray(obs["goal_state"]) > 0.5
        k = delivered.shape[0]
        if action == PICKUP and info.get("picked") is not None:
            self.done["PICKUP"] += 1
        if action == DROP and int(hand.sum()) < self._held:  # something left the hand
            self.done["DROP"] += 1
        self._note("picked", np.concatenate([hand[: k + 1], [False]]))
        self._note("delivered", np.concatenate([delivered, [False, False]]))
        self._see(k)

    def row(self, metrics: dict) -> dict:
        """The episode's ledger and, if it failed, its first cause (module docstring)."""
        k = len(self.first["seen"]) - 2
        needed = [o for o in range(k) if self.first["delivered"][o] is None]
        if needed:  # the container is needed only while targets wait, and the goal for any delivery
            needed += [k, k + 1]
        cause = None
        if not metrics["success"]:
            seen, registered, off = self.first["seen"], self.first["registered"], self.misplaced_m
            if any(seen[o] is None and registered[o] is None for o in needed):
                cause = CAUSES[0]
            elif any(seen[o] is None and off[o] is not None and off[o] > MISPLACED_M for o in needed):
                cause = CAUSES[1]
            elif any(registered[o] is None for o in needed):
                cause = CAUSES[2]
            else:
                cause = CAUSES[3]
        return {
            "success": bool(metrics["success"]),
            "steps": int(metrics["steps"]),
            "phases": {p: int(self.phases[p]) for p in PHASES},
            "wedged": self.wedged,
            "acts": dict(self.acts),
            "acts_done": dict(self.done),
            "frontier_goals": len(self.goals),
            "frontier_returns": self.returns,
            "travelled_m": round(self.travelled, 2),
            "first": self.first,
            "misplaced_m": self.misplaced_m,
            "cause": cause,
        }


_WORKER: EpisodeWorker | None = None


def _open(dataset: str, manifest: dict) -> None:
    global _WORKER
    _WORKER = EpisodeWorker(dataset, run_setting(manifest))


def _close() -> None:
    global _WORKER
    if _WORKER is not None:
        _WORKER.close()
    _WORKER = None


def diagnose_episode(index: int) -> dict:
    """Play dataset episode ``index`` again with a `StepLedger`; returns its row (in a worker process)."""
    assert _WORKER is not None
    episode = _WORKER.dataset.episodes[index]
    env = _WORKER.env_for(episode)
    agent = _WORKER.agent
    ledger = StepLedger(agent, env)
    play(env, agent, episode, observer=ledger)
    metrics = env.task.episode_metrics().as_dict()
    return {"episode_id": episode.episode_id, "index": index, **ledger.row(metrics)}


def summarise(rows: list[dict]) -> dict:
    """Means of the ledgers, failed episodes and successes apart, and the failures' causes."""
    out: dict = {}
    for name, solved in (("failed", False), ("solved", True)):
        group = [r for r in rows if r["success"] is solved]
        if not group:
            continue
        steps = sum(r["steps"] for r in group)
        out[name] = {
            "episodes": len(group),
            "mean_steps": round(steps / len(group), 1),
            "phase_share": {p: round(sum(r["phases"][p] for r in group) / steps, 3) for p in PHASES},
            "wedged_share": round(sum(r["wedged"] for r in group) / steps, 3),
            "mean_travelled_m": round(float(np.mean([r["travelled_m"] for r in group])), 1),
            "mean_frontier_goals": round(float(np.mean([r["frontier_goals"] for r in group])), 1),
            "mean_frontier_returns": round(float(np.mean([r["frontier_returns"] for r in group])), 1),
            "pick_success": _ratio(group, "PICKUP"),
            "drop_success": _ratio(group, "DROP"),
        }
    failed = [r for r in rows if not r["success"]]
    out["causes"] = {c: sum(r["cause"] == c for r in failed) for c in CAUSES}
    lags = [
        r["first"]["registered"][o] - r["first"]["seen"][o]
        for r in rows
        for o in range(len(r["first"]["seen"]))
        if r["first"]["seen"][o] is not None and r["first"]["registered"][o] is not None
    ]
    missed = sum(
        r["first"]["seen"][o] is not None and r["first"]["registered"][o] is None
        for r in rows
        for o in range(len(r["first"]["seen"]))
    )
    seen = sum(s is not None for r in rows for s in r["first"]["seen"])
    out["perception"] = {
        "objects_seen": seen,
        "seen_never_registered": missed,
        "median_steps_seen_to_registered": float(np.median(lags)) if lags else None,
    }
    return out


def _ratio(group: list[dict], act: str) -> float | None:
    tried = sum(r["acts"][act] for r in group)
    return round(sum(r["acts_done"][act] for r in group) / tried, 3) if tried else None


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="mjhot diagnose", description=__doc__.split("\n\n")[0])
    p.add_argument("run", type=Path, help="an evaluation folder mjhot evaluate wrote (run.json, results.jsonl)")
    p.add_argument("--all", action="store_true", help="every episode of the run, not only the failed ones")
    p.add_argument("--workers", type=int, default=1, help="processes (default 1)")
    return p


def main(argv: list[str]) -> int:
    args = build_parser().parse_args(argv)
    if args.workers < 1:
        raise ValueError(f"--workers must be at least 1, got {args.workers}")
    run: Path = args.run
    for name in ("run.json", RESULTS):
        if not (run / name).is_file():
            raise FileNotFoundError(f"{run} holds no {name}: give a folder mjhot evaluate wrote (its --out)")
    manifest = json.loads((run / "run.json").read_text())
    if not str(manifest["agent"]).startswith("htp"):
        raise ValueError(f"mjhot diagnose reads HTP's phases; {run} evaluated {manifest['agent']!r}")
    recorded = {
        r["index"]: r for r in (json.loads(line) for line in (run / RESULTS).read_text().splitlines() if line.strip())
    }
    chosen = sorted(i for i, r in recorded.items() if args.all or not r["success"])
    rows: list[dict] = []
    with ExitStack() as stack:
        if args.workers == 1:  # in this process
            _open(manifest["dataset"], manifest)
            stack.callback(_close)
            played = map(diagnose_episode, chosen)
        else:
            pool = stack.enter_context(
                process_pool(args.workers, initializer=_open, initargs=(manifest["dataset"], manifest))
            )
            played = pool.map(diagnose_episode, chosen)
        for row in tqdm(played, total=len(chosen), desc=f"diagnose {run}", unit="ep"):
            was = recorded[row["index"]]
            row["repeated"] = (row["success"], row["steps"]) == (bool(was["success"]), int(was["steps"]))
            if not row["repeated"]:
                tqdm.write(f"warning: {row['episode_id']} did not repeat ({row['steps']} steps, {was['steps']})")
            rows.append(row)
    summary = json.loads((run / "summary.json").read_text()) if (run / "summary.json").exists() else {}
    report = {
        "benchmark": "diagnosis",
        **machine_info(),
        **code_version(),
        "command": shlex.join(["mjhot", "diagnose", *argv]),
        "run": str(run),
        "episodes": len(recorded),
        "diagnosed": len(rows),
        "summary": summarise(rows) if rows else {},
        "rows": rows,
        **{k: summary[k] for k in ("setting", "fingerprint") if k in summary},
    }
    (run / "diagnosis.json").write_text(json.dumps(report, indent=2) + "\n")
    print(json.dumps(report["summary"], indent=2))
    return 0
