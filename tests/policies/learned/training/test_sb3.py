"""`policies.learned.training.sb3` and the base's run provenance: the pieces every SB3 trainer here shares."""

import gymnasium
import torch
from stable_baselines3 import PPO
from stable_baselines3.common.callbacks import BaseCallback, CallbackList

from policies.learned.training import sb3
from policies.learned.training.base import cores, invocation_code, runs_code, usable_cores
from policies.learned.training.sb3 import phase_threads


def test_phase_threads_one_while_collecting_every_given_core_for_updates() -> None:
    seen: dict[str, set[int]] = {"collecting": set(), "updating": set()}

    class Spy(BaseCallback):
        def _on_step(self) -> bool:
            seen["collecting"].add(torch.get_num_threads())
            return True

        def _on_rollout_end(self) -> None:  # after phase_threads' own, just before the update
            seen["updating"].add(torch.get_num_threads())

    before = torch.get_num_threads()
    model = PPO("MlpPolicy", gymnasium.make("CartPole-v1"), n_steps=32, batch_size=32, n_epochs=1, seed=0, device="cpu")
    model.learn(64, callback=CallbackList([phase_threads(3), Spy()]))
    assert seen == {"collecting": {1}, "updating": {3}}
    assert torch.get_num_threads() == before


def test_the_trainers_take_omp_num_threads_as_their_cap(monkeypatch) -> None:
    import os

    monkeypatch.setenv("OMP_NUM_THREADS", "1")
    assert cores() == 1
    monkeypatch.delenv("OMP_NUM_THREADS")
    assert cores() == usable_cores() == len(os.sched_getaffinity(0))  # the cores this process may run on


def test_a_run_is_credited_to_the_code_its_first_invocation_started_with() -> None:
    a = {"commit": "a" * 40, "dirty": False, "code_id": "x"}
    b = {"commit": "b" * 40, "dirty": True, "code_id": "y"}
    assert runs_code([{"code": a}, {"code": a}]) == a
    assert runs_code([{"code": a}, {"code": b}, {"code": a}]) == {
        **a,
        "dirty": True,
        "commits": [a["commit"], b["commit"]],
    }
    # Rows from before runs recorded their code are counted; with none recorded, this process's stands in.
    assert runs_code([{"run": "old"}, {"code": b}]) == {**b, "unrecorded": 1}
    assert runs_code([{"run": "old"}]) == {**invocation_code(), "unrecorded": 1, "stand_in": True}
    assert runs_code([]) == invocation_code()


def test_several_envs_share_one_process_a_core(monkeypatch) -> None:
    from tests.policies.learned.training.test_grouped_vec_env import _fns

    monkeypatch.setenv("OMP_NUM_THREADS", "1")  # torch's cap, not the env processes'
    monkeypatch.setattr(sb3, "usable_cores", lambda: 2)
    env = sb3.vec_env(_fns(5), info_keywords=())
    try:
        assert [len(env.venv.remotes), env.num_envs] == [2, 5]
    finally:
        env.close()
