"""The agent contract (`mjhot.agents`): what the environment hands an agent, the defaults a bare policy
gets, `bind` running the contract in a plain loop, and errors that name the problem."""

from __future__ import annotations

import pytest

from mjhot.agents import AgentBase, EnvInfo, as_agent, bind, episode_seed, make_agent
from mjhot.env import make_longhot_env, make_roam_env
from mjhot.episodes.dataset import load_dataset
from mjhot.robot import CameraConfig
from mjhot.tasks.longhot import ACTION_NAMES, LongHOTConfig


class Recorder(AgentBase):
    """Records the contract's calls in order."""

    def __init__(self) -> None:
        self.calls: list[tuple] = []

    def seed(self, seed: int) -> None:
        self.calls.append(("seed", seed))

    def configure(self, info: EnvInfo) -> None:
        super().configure(info)
        self.calls.append(("configure", info.max_steps))

    def reset(self) -> None:
        self.calls.append(("reset",))

    def __call__(self, time_step) -> int:
        self.calls.append(("call",))
        return self.require_info().action("TURN_LEFT")


class Bare:
    def reset(self) -> None: ...

    def __call__(self, time_step) -> int:
        return 0

    extra = "mine"


class Broken:
    def __init__(self) -> None:
        raise TypeError("a bug inside the constructor")


def test_env_info_is_what_the_task_fixes() -> None:
    episode = load_dataset("standard").episodes[0]
    env = make_longhot_env(episodes=[episode], config=LongHOTConfig(max_steps=77), camera=CameraConfig(64, 48))
    try:
        info = env.task.env_info()
        assert info.max_steps == 77 and info.actions == ACTION_NAMES
        assert (info.camera.width, info.camera.height) == (64, 48)
        assert info.forward_m == pytest.approx(0.25) and info.turn_deg == pytest.approx(30.0)
        assert (info.pick_radius, info.capacity) == (1.5, 2)
        assert not info.privileged and info.house is None  # the house only reaches privileged agents
        assert info.sensors == "paper"  # the noise preset: the paper's noiseless sensors by default
        assert info.action("DROP") == 4
        with pytest.raises(ValueError, match="no action 'JUMP'"):
            info.action("JUMP")
    finally:
        env.close()
    roam = make_roam_env(0, "small", max_steps=9, action_mode="wheel_velocity", sensors="noisy")
    try:
        info = roam.task.env_info()
        assert info.max_steps == 9 and info.actions == ("LEFT_WHEEL", "RIGHT_WHEEL") and info.capacity is None
        assert info.sensors == "noisy"
    finally:
        roam.close()


def test_bind_runs_the_contract_once_per_episode() -> None:
    episodes = load_dataset("standard").episodes[:2]
    env = make_longhot_env(episodes=episodes, config=LongHOTConfig(max_steps=3))
    agent = Recorder()
    policy = bind(agent, env)
    try:
        for ep in episodes:
            env.task.set_next_episode(ep)
            ts = env.reset()
            while not ts.last():
                ts = env.step(policy(ts))
    finally:
        env.close()
    expected = []
    for ep in episodes:  # seeded from the episode's id, configured, reset: then one call per step
        expected += [
            ("seed", episode_seed(ep.episode_id)),
            ("configure", 3),
            ("reset",),
            ("call",),
            ("call",),
            ("call",),
        ]
    assert agent.calls == expected


def test_a_bare_policy_gets_the_defaults_and_junk_is_named() -> None:
    agent = as_agent(Bare())
    assert not agent.requires_privileged and agent.render(64) is None and agent.extra == "mine"
    agent.seed(3)  # a no-op, not an error
    info = EnvInfo(10, ACTION_NAMES, 0.25, 30.0, CameraConfig())
    agent.configure(info)
    assert agent.info is info
    recorder = Recorder()
    assert as_agent(recorder) is recorder  # the whole contract already: taken as it is
    with pytest.raises(TypeError, match=r"str is not an agent .*lacks \['reset', '__call__'\]"):
        as_agent("oracle")
    with pytest.raises(RuntimeError, match="not been told what the environment fixes.*bind"):
        Recorder()(None)


def test_make_agent_names_bad_arguments_but_not_a_constructor_bug() -> None:
    with pytest.raises(ValueError, match="does not take these arguments \\['speed'\\]"):
        make_agent("tests.mjhot.test_agents:Recorder", {"speed": 3})
    with pytest.raises(ValueError, match="unknown navigation options \\['speed'\\]"):
        make_agent("oracle", {"margins": (0.1,), "speed": 3})  # **navigator takes it; the config names it
    with pytest.raises(TypeError, match="a bug inside the constructor"):
        make_agent("tests.mjhot.test_agents:Broken")
    assert make_agent("oracle", {"approach": 0.8}).requires_privileged


def test_the_files_an_agent_reads_when_built_are_named_with_their_digests():
    """Shipped checkpoints included, and nothing else: not code, package metadata or a library's own data."""
    import hashlib
    from pathlib import Path

    from mjhot.agents import make_agent_reading

    agent, files = make_agent_reading("oraclemap-occ")
    shipped = Path(__file__).resolve().parents[2] / "policies" / "learned" / "checkpoints" / "oraclemap-occ.pt"
    assert files == {"policies/learned/checkpoints/oraclemap-occ.pt": hashlib.sha256(shipped.read_bytes()).hexdigest()}
    assert callable(agent) and make_agent_reading("oracle")[1] == {}
