"""Behaviour fingerprints: what an agent does, in a few seconds, so that a published result is current while
its agent behaves as it did when the result was made (whatever the code around it became).

A fingerprint plays the agent, with its `Setting` (keyword arguments, task config, camera, sensors), on a
fixed probe -- the first `PROBE_STEPS` steps of a large-house episode of a shipped set -- through the
evaluation's own episode loop (`mjhot.rollout.play`) and hashes, step by step, the action and its outcome:
the robot's true pose (mm, mrad), whether it collided, and what a PICKUP or DROP did. The reward is left
out: no agent reads it while it is evaluated and no table shows it, so settings that differ only in the
task's reward weights or shaping act alike (`Setting.behaviour_key`). Two codes that make the agent act
alike on the probe give one fingerprint; a change of behaviour on the probe gives another, and the actions
show where the two first part.

    from mjhot.fingerprint import fingerprint
    from mjhot.rollout import Setting
    fingerprint(Setting("oracle", config={"privileged": True}))  # {"probe": ..., "digest": ..., "actions": [...]}

`FingerprintRunner` fingerprints many settings in one process and shares the environments of those with
the same task config, camera and sensors (an environment is reset to the episode for each agent, as an
evaluation worker does between episodes).
"""

from __future__ import annotations

import hashlib
import json
import sys
from dataclasses import dataclass

from mjhot.agents import make_agent
from mjhot.episodes.dataset import EpisodeDataset, load_dataset
from mjhot.rollout import Observer, Setting, make_env, play

# The probe: one large-house episode of the large default set, cut at PROBE_STEPS steps. It was chosen
# (experiments/choose_probe.py) among the first two episodes of every small and medium house of the standard
# set and eight large houses of the large default set as one where the agents that act most alike (the
# paper's three HTP variants, HTP with the oracle scorer and HTP-NearestFrontier) part soonest, every pair
# within 25 steps; its robot picks an object up in its first 15 steps. One episode of one house keeps the
# check of every shown agent within a minute of CPU (an environment per task config, not per house and
# config). Changing any of these makes every recorded fingerprint another probe's: the version names the
# probe, and a fingerprint of another probe version is never compared.
PROBE_VERSION = 2
PROBE_EPISODES: tuple[tuple[str, str], ...] = (("large_default", "test-large-2000001-default-k4-001"),)
PROBE_STEPS = 32


def probe_name() -> str:
    return f"v{PROBE_VERSION}: {PROBE_STEPS} steps of " + ", ".join(e for _, e in PROBE_EPISODES)


class _Trace(Observer):
    """Hashes each step's action and outcome; keeps the actions (where two traces first part)."""

    def __init__(self, threads: _OneTorchThread) -> None:
        self.hash = hashlib.sha256()
        self.actions: list[int] = []
        self.threads = threads

    def start(self, time_step) -> None:
        self.threads.pin()

    def before_step(self, time_step, action: int) -> None:
        self.threads.pin()

    def after_step(self, env, action: int, time_step) -> None:
        task = env.task
        x, y, yaw = task.robot.true_pose(env.physics)
        info = task.last_info
        record = [
            int(action),
            round(float(x), 3),
            round(float(y), 3),
            round(float(yaw), 3),
            bool(info.get("collided")),
            str(info.get("outcome", "")),
            info.get("picked"),
            [int(i) for i in info.get("delivered", [])],
        ]
        self.hash.update(json.dumps(record).encode())
        self.actions.append(int(action))


class _OneTorchThread:
    """Networks run on one thread while fingerprinting, so that a machine's core count cannot change a sum's
    rounding and with it an action. Agents may import torch late (when their networks load), so it is
    pinned again before every step, and the count restored afterwards."""

    def __init__(self) -> None:
        self.before: int | None = None

    def pin(self) -> None:
        torch = sys.modules.get("torch")
        if torch is not None and torch.get_num_threads() != 1:
            self.before = self.before or torch.get_num_threads()
            torch.set_num_threads(1)

    def restore(self) -> None:
        torch = sys.modules.get("torch")
        if torch is not None and self.before is not None:
            torch.set_num_threads(self.before)
        self.before = None


@dataclass
class FingerprintRunner:
    """Fingerprints settings one after another, sharing datasets and environments between them."""

    def __post_init__(self) -> None:
        self._datasets: dict[str, EpisodeDataset] = {}
        self._envs: dict[tuple, object] = {}

    def _episode(self, dataset: str, episode_id: str):
        if dataset not in self._datasets:
            self._datasets[dataset] = load_dataset(dataset)
        for ep in self._datasets[dataset].episodes:
            if ep.episode_id == episode_id:
                return ep
        raise ValueError(f"the probe episode {episode_id} is not in the shipped {dataset} set (PROBE_EPISODES)")

    def _env(self, setting: Setting, episode):
        key = (setting.env_key(), episode.house_size, episode.house_seed)
        if key not in self._envs:
            self._envs[key] = make_env(setting, [episode])
        return self._envs[key]

    def fingerprint(self, setting: Setting) -> dict:
        """The fingerprint of ``setting``: ``{"probe", "digest", "actions"}`` (actions as digit strings, one
        per probe episode)."""
        threads = _OneTorchThread()
        digest = hashlib.sha256()
        actions = []
        try:
            threads.pin()
            agent = make_agent(setting.agent, setting.agent_kwargs)
            for dataset, episode_id in PROBE_EPISODES:
                episode = self._episode(dataset, episode_id)
                trace = _Trace(threads)
                play(self._env(setting, episode), agent, episode, step_limit=PROBE_STEPS, observer=trace)
                digest.update(trace.hash.digest())
                actions.append("".join(str(a) for a in trace.actions))
        finally:
            threads.restore()
        return {"probe": probe_name(), "digest": digest.hexdigest()[:16], "actions": actions}

    def close(self) -> None:
        for env in self._envs.values():
            env.close()
        self._envs.clear()


def fingerprint(setting: Setting) -> dict:
    """The behaviour fingerprint of one setting (see the module's docstring)."""
    runner = FingerprintRunner()
    try:
        return runner.fingerprint(setting)
    finally:
        runner.close()


def first_difference(recorded: dict, now: dict) -> str:
    """Where two fingerprints' actions first part, in words."""
    if recorded.get("probe") != now.get("probe"):
        return f"recorded on another probe ({recorded.get('probe')})"
    for (_, episode_id), a, b in zip(PROBE_EPISODES, recorded.get("actions", []), now["actions"], strict=False):
        if a != b:
            step = next((i for i, (x, y) in enumerate(zip(a, b, strict=False)) if x != y), min(len(a), len(b)))
            return f"acts differently from step {step} of {episode_id}"
    return "the same actions, other outcomes (poses, collisions or pick/drop results)"
