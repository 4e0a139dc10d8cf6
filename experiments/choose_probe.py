"""How the behaviour fingerprints' probe episodes were chosen (`mjhot.fingerprint.PROBE_EPISODES`).

A fingerprint can only tell two agents apart if they act differently within the probe. The agents that act
most alike are the paper's three HTP variants (the same modules but the frontier scorer), HTP with the
oracle scorer and HTP-NearestFrontier: on the first probe tried (the first episode of the first small and
large houses, 40 steps) the first four acted alike. This plays those five on the first two episodes of
every small and medium house of the standard set and of the first eight large houses of the large default
set, for 50 steps each, and prints for each episode the step at which each pair first acts differently (99:
not within 50 steps). Chosen: test-large-2000001-default-k4-001 (every pair by step 25), alone, cut at 32
steps (probe version 2; version 1 added test-small-2000003-default-k4-001, every pair by step 32, and cost
the check 70-80 s of CPU, over its minute).

    python experiments/choose_probe.py > probe_search.txt     # about 40 minutes on 2 cores
"""

from __future__ import annotations

import itertools
import json
from dataclasses import asdict

from mjhot.agents import make_agent
from mjhot.episodes.dataset import load_dataset
from mjhot.fingerprint import FingerprintRunner
from mjhot.rollout import Observer, Setting, play
from mjhot.tasks.longhot import LongHOTConfig

STEPS = 50
CONFIG = asdict(LongHOTConfig())
PRIVILEGED = asdict(LongHOTConfig(privileged=True))
AGENTS = [
    ("htp-nearest-paper", {}, CONFIG),
    ("htp-cnn", {}, CONFIG),
    ("htp-gcn", {}, CONFIG),
    ("htp", {"config": {"preset": "nearest_paper", "scorer": "oracle"}}, PRIVILEGED),
    ("htp-nearest", {}, CONFIG),
]


class Actions(Observer):
    def __init__(self) -> None:
        self.actions: list[int] = []

    def before_step(self, time_step, action: int) -> None:
        self.actions.append(int(action))


def candidates() -> list:
    by_house: dict[tuple, list] = {}
    for e in load_dataset("standard").episodes:
        if e.house_size in ("small", "medium"):
            by_house.setdefault((e.house_size, e.house_seed), []).append(e)
    for e in load_dataset("large_default").episodes:
        by_house.setdefault((e.house_size, e.house_seed), []).append(e)
    large = sorted(k for k in by_house if k[0] == "large")[8:]
    return [e for key, eps in by_house.items() if key not in large for e in eps[:2]]


def main() -> int:
    agents = {name + json.dumps(kw): (make_agent(name, kw), Setting(name, kw, cfg)) for name, kw, cfg in AGENTS}
    for episode in candidates():
        runner = FingerprintRunner()
        actions = {}
        for key, (agent, setting) in agents.items():
            seen = Actions()
            play(runner._env(setting, episode), agent, episode, step_limit=STEPS, observer=seen)
            actions[key] = seen.actions
        runner.close()
        parts = {
            f"{a}|{b}": next((k for k, (x, y) in enumerate(zip(actions[a], actions[b], strict=True)) if x != y), 99)
            for a, b in itertools.combinations(actions, 2)
        }
        print(episode.episode_id, sorted(parts.values()), json.dumps(parts), flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
