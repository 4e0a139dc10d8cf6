"""The oracle solves episodes through the discrete actions: a check of the world and of the planners."""

from mjhot.env import make_longhot_env
from mjhot.episodes.dataset import load_dataset
from mjhot.tasks.longhot import LongHOTConfig
from policies.oracle import OracleAgent


def test_oracle_solves_standard_episodes():
    ds = load_dataset("standard")
    episodes = ds.episodes[:4]
    env = make_longhot_env(episodes=episodes, config=LongHOTConfig(privileged=True, reward_shaping=False))
    agent = OracleAgent()
    for ep in episodes:
        env.set_next_episode(ep) if hasattr(env, "set_next_episode") else env.task.set_next_episode(ep)
        ts = env.reset()
        agent.reset()
        while not ts.last():
            ts = env.step(agent(ts))
        m = env.task.episode_metrics()
        assert m.success, m
        assert m.spl > 0.8, m
    env.close()
