"""Behaviour fingerprints of settings under the code of another commit: how the results made before
fingerprints existed (0.1.0's docs/results) got theirs, from the code that made them.

It hashes the probe exactly as `mjhot.fingerprint` does (version 2), but imports nothing of it, so it runs
against a checkout of any commit since the agent contract of `mjhot.agents` (2026-12-10). Run it with that
checkout first on the path (`experiments/backfill_fingerprints.py` makes the worktrees and calls it):

    PYTHONPATH=/tmp/wt/087fa8d python experiments/fingerprint_at_commit.py settings.json > fingerprints.json

``settings.json``: a list of ``{"agent", "agent_kwargs", "config" (None: what ``mjhot evaluate`` takes for
this agent at that code), "camera", "sensors"}``; the output, one ``{"setting", "fingerprint"}`` each, the
setting resolved (its config in full) as that code ran it.
"""

from __future__ import annotations

import hashlib
import inspect
import json
import os
import sys
from dataclasses import asdict

os.environ.setdefault("MUJOCO_GL", "egl")

# mjhot.fingerprint's probe, version 2.
PROBE_EPISODES = (("large_default", "test-large-2000001-default-k4-001"),)
PROBE_STEPS = 32
PROBE = "v2: 32 steps of test-large-2000001-default-k4-001"


def registered(name: str) -> str:
    """The ``module:Class`` this checkout's own pyproject registers ``name`` as (the installed entry points
    may be a later commit's, whose module paths this code does not have); ``name`` itself if unregistered."""
    import tomllib
    from pathlib import Path

    pyproject = Path.cwd() / "pyproject.toml"
    if not pyproject.exists():
        return name
    agents = tomllib.loads(pyproject.read_text()).get("project", {}).get("entry-points", {}).get("mjhot.agents", {})
    return agents.get(name, name)


def make(setting: dict):
    from mjhot.agents import make_agent

    return make_agent(registered(setting["agent"]), setting.get("agent_kwargs") or {})


def resolve(setting: dict) -> dict:
    from mjhot.tasks.longhot import LongHOTConfig

    out = dict(setting)
    if out.get("config") is None:
        config = LongHOTConfig()
        if make(out).requires_privileged:
            config = LongHOTConfig(**{**asdict(config), "privileged": True})
        out["config"] = asdict(config)
    out.setdefault("agent_kwargs", {})
    out["camera"] = out.get("camera") or {}
    if not out.get("sensors"):
        try:
            from mjhot.robot.noise import sensor_noise

            out["sensors"] = sensor_noise("paper").as_dict()
        except ImportError:
            out["sensors"] = None
    return out


def make_env(setting: dict, episode):
    from mjhot.env import make_longhot_env
    from mjhot.robot import CameraConfig
    from mjhot.tasks.longhot import LongHOTConfig, RewardWeights

    cfg = dict(setting["config"])
    cfg["reward"] = RewardWeights(**cfg.get("reward", {}))
    kwargs = {"episodes": [episode], "config": LongHOTConfig(**cfg)}
    if setting["camera"]:
        kwargs["camera"] = CameraConfig(**setting["camera"])
    if "sensors" in inspect.signature(make_longhot_env).parameters and setting["sensors"]:
        from mjhot.robot.noise import sensor_noise

        kwargs["sensors"] = sensor_noise(setting["sensors"])
    return make_longhot_env(**kwargs)


def pin_torch() -> None:
    torch = sys.modules.get("torch")
    if torch is not None:
        torch.set_num_threads(1)


def fingerprint(setting: dict, envs: dict, datasets: dict) -> dict:
    from mjhot.agents import episode_seed
    from mjhot.episodes.dataset import load_dataset

    pin_torch()
    agent = make(setting)
    digest = hashlib.sha256()
    actions = []
    for name, episode_id in PROBE_EPISODES:
        ds = datasets.setdefault(name, load_dataset(name))
        episode = next(e for e in ds.episodes if e.episode_id == episode_id)
        key = (json.dumps([setting["config"], setting["camera"], setting["sensors"]], sort_keys=True), episode_id)
        env = envs.get(key) or envs.setdefault(key, make_env(setting, episode))
        h, acts = hashlib.sha256(), []
        # mjhot.rollout.play, with the fingerprint's trace
        agent.seed(episode_seed(episode.episode_id))
        env.task.set_next_episode(episode)
        env.random_state.seed(episode_seed(episode.episode_id))
        agent.configure(env.task.env_info())
        ts = env.reset()
        agent.reset()
        pin_torch()
        steps = 0
        while not ts.last() and steps < PROBE_STEPS:
            action = agent(ts)
            pin_torch()
            ts = env.step(action)
            steps += 1
            x, y, yaw = env.task.robot.true_pose(env.physics)
            info = env.task.last_info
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
            h.update(json.dumps(record).encode())
            acts.append(int(action))
        digest.update(h.digest())
        actions.append("".join(map(str, acts)))
    return {"probe": PROBE, "digest": digest.hexdigest()[:16], "actions": actions}


def main() -> int:
    settings = json.loads(open(sys.argv[1]).read())
    envs: dict = {}
    datasets: dict = {}
    out = []
    for s in settings:
        try:
            resolved = resolve(s)
            out.append({"setting": resolved, "fingerprint": fingerprint(resolved, envs, datasets)})
        except Exception as e:  # a setting this code cannot run: said, not hidden
            out.append({"setting": s, "error": f"{type(e).__name__}: {e}"})
        print(json.dumps(out[-1].get("fingerprint", out[-1].get("error")))[:200], file=sys.stderr)
    print(json.dumps(out))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
