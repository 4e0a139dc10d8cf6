"""A vectorised env whose subprocesses each step a group of envs: SB3's `SubprocVecEnv` with several envs
to a process.

`SubprocVecEnv` gives every env a process and waits at each step for the slowest: with one env a process,
each step pays a round of pipe messages and the gap between the slowest env and the mean, and an env's step
(a few ms here) is short enough for both to cost a share (docs/design.md, "Training throughput"). A process
that steps its envs one after another pays one round of messages for all of them, and the sum of a group's
step times varies less than one env's. Each process runs SB3's own `DummyVecEnv` over its group, so the
auto-reset, the terminal observation and the reset infos are SB3's; the parent only splits the actions,
indices, seeds and options over the groups and joins what comes back, in env order. What comes back is what
the same envs give in one `DummyVecEnv` (SB3's in-process env, the trainers' one-worker case): observations
in the space's dtype, float32 rewards (`SubprocVecEnv` stacks Python floats into float64; PPO's buffer keeps
float32 either way) and lists of infos.
"""

from __future__ import annotations

import multiprocessing as mp
import pickle
import time
import traceback
from collections.abc import Callable, Sequence
from multiprocessing.connection import Connection
from typing import Any

import gymnasium as gym
import numpy as np
from stable_baselines3.common.vec_env.base_vec_env import (
    CloudpickleWrapper,
    VecEnv,
    VecEnvIndices,
    VecEnvObs,
    VecEnvStepReturn,
)


class _Failure:
    """An exception raised in a group's process, sent to the parent to raise there (with its traceback)."""

    def __init__(self, error: BaseException, trace: str) -> None:
        self.error, self.trace = error, trace


def _failure(error: BaseException) -> _Failure:
    """``error`` as it can cross the pipe: itself if it survives pickling both ways, else a RuntimeError
    naming it (an exception whose ``__init__`` takes other arguments than it passes on does not unpickle)."""
    trace = traceback.format_exc()
    try:
        pickle.loads(pickle.dumps(error))
    except Exception:
        error = RuntimeError(f"{type(error).__name__}: {error}")
    return _Failure(error, trace)


def _group_worker(remote: Connection, parent_remote: Connection, env_fns: CloudpickleWrapper) -> None:
    """One process: a `DummyVecEnv` over its group; each message names one of its methods and the arguments.
    An exception goes back to the parent (`_failure`) as the answer, and the process serves on."""
    from stable_baselines3.common.vec_env import DummyVecEnv

    parent_remote.close()
    try:
        envs = DummyVecEnv(env_fns.var)
    except Exception as e:
        try:
            remote.recv()  # the parent's first question (the spaces) gets the error, then the process ends
            remote.send(_failure(e))
        except (EOFError, OSError):
            pass
        remote.close()
        return
    try:
        while True:
            try:
                cmd, args, kwargs = remote.recv()
            except (EOFError, KeyboardInterrupt):
                return
            if cmd == "close":
                return
            try:
                if cmd == "step":
                    obs, rewards, dones, infos = envs.step(*args)
                    answer = (obs, rewards, dones, infos, envs.reset_infos)
                elif cmd == "reset":
                    envs._seeds, envs._options = args  # what `VecEnv.reset` reads, then clears
                    answer = (envs.reset(), envs.reset_infos)
                elif cmd == "spaces":
                    answer = (envs.observation_space, envs.action_space)
                else:
                    answer = getattr(envs, cmd)(*args, **kwargs)
            except Exception as e:
                answer = _failure(e)
            try:
                remote.send(answer)
            except Exception as e:  # an answer that does not pickle
                remote.send(_failure(RuntimeError(f"{cmd}: its answer does not pickle: {e!r}")))
    finally:
        envs.close()
        remote.close()


CLOSE_TIMEOUT_S = 30.0  # for every group's envs to close and its process to end, after which it is terminated


def group_sizes(n_envs: int, processes: int) -> list[int]:
    """``n_envs`` envs over at most ``processes`` processes, as evenly as lock-step wants: every group
    ``ceil(n_envs / processes)`` envs but the last."""
    if n_envs < 1 or processes < 1:
        raise ValueError(f"need at least one env and one process, got {n_envs} envs and {processes} processes")
    size = -(-n_envs // processes)
    return [min(size, n_envs - start) for start in range(0, n_envs, size)]


class GroupedSubprocVecEnv(VecEnv):
    """``env_fns`` stepped in groups of consecutive envs (`group_sizes`), one subprocess a group (``spawn``
    by default: a forked renderer deadlocks). Env ``i`` is the ``i``-th of ``env_fns`` everywhere: in the
    stacked observations, in ``indices`` and in what `env_method` and `get_attr` return. An exception in a
    group's process is raised in the parent with the process's traceback as a note."""

    def __init__(self, env_fns: list[Callable[[], gym.Env]], processes: int, start_method: str = "spawn") -> None:
        sizes = group_sizes(len(env_fns), processes)
        self.starts = np.cumsum([0, *sizes])
        ctx = mp.get_context(start_method)
        self.remotes: list[Connection] = []
        self.processes: list = []
        self.waiting = self.closed = False
        try:
            for g in range(len(sizes)):
                remote, work_remote = ctx.Pipe()
                self.remotes.append(remote)
                group = env_fns[self.starts[g] : self.starts[g + 1]]
                try:
                    process = ctx.Process(
                        target=_group_worker, args=(work_remote, remote, CloudpickleWrapper(group)), daemon=True
                    )
                    process.start()
                finally:
                    work_remote.close()
                self.processes.append(process)
            for remote in self.remotes:  # every group answers once its envs are built (or with their error)
                remote.send(("spaces", (), {}))
            observation_space, action_space = self._recv(range(len(sizes)))[0]
            super().__init__(len(env_fns), observation_space, action_space)
        except BaseException:
            self.close()
            raise

    def _recv(self, groups: Sequence[int]) -> list[Any]:
        """The answer of each of ``groups``, every one read before a failure among them is raised (the pipes
        stay in step with their questions)."""
        answers: list[Any] = []
        for g in groups:
            try:
                answers.append(self.remotes[g].recv())
            except Exception as e:  # a dead process, or an answer that does not unpickle here
                answers.append(_Failure(e, ""))
        for g, answer in zip(groups, answers, strict=True):
            if isinstance(answer, _Failure):
                where = f"in the process of envs {self.starts[g]}..{self.starts[g + 1] - 1}"
                answer.error.add_note(f"{where}:\n{answer.trace}" if answer.trace else where)
                raise answer.error
        return answers

    def _groups(self, indices: VecEnvIndices) -> list[tuple[int, list[int], list[int]]]:
        """For each group holding some of ``indices``: the group, its local indices, and where their answers
        go in the caller's order."""
        wanted = list(self._get_indices(indices))
        out = []
        for g in range(len(self.remotes)):
            lo, hi = int(self.starts[g]), int(self.starts[g + 1])
            mine = [(pos, i - lo) for pos, i in enumerate(wanted) if lo <= i < hi]
            if mine:
                out.append((g, [local for _, local in mine], [pos for pos, _ in mine]))
        return out

    def _call(self, method: str, indices: VecEnvIndices, args: tuple = (), kwargs: dict | None = None) -> list[Any]:
        """``method`` of each group's `DummyVecEnv` on its share of ``indices``; the answers in their order."""
        groups = self._groups(indices)
        for g, local, _ in groups:
            self.remotes[g].send((method, args, {**(kwargs or {}), "indices": local}))
        out: list[Any] = [None] * sum(len(local) for _, local, _ in groups)
        for (_, local, positions), answers in zip(groups, self._recv([g for g, _, _ in groups]), strict=True):
            for pos, answer in zip(positions, [None] * len(local) if answers is None else answers, strict=True):
                out[pos] = answer  # set_attr answers None
        return out

    def _join(self, parts: Sequence[Any]) -> VecEnvObs:
        if isinstance(parts[0], dict):
            return {k: np.concatenate([p[k] for p in parts]) for k in parts[0]}
        if isinstance(parts[0], tuple):
            return tuple(np.concatenate([p[i] for p in parts]) for i in range(len(parts[0])))
        return np.concatenate(parts)

    def step_async(self, actions: np.ndarray) -> None:
        for g, remote in enumerate(self.remotes):
            remote.send(("step", (actions[self.starts[g] : self.starts[g + 1]],), {}))
        self.waiting = True

    def step_wait(self) -> VecEnvStepReturn:
        self.waiting = False
        results = self._recv(range(len(self.remotes)))
        obs, rewards, dones, infos, reset_infos = zip(*results, strict=True)
        self.reset_infos = [info for part in reset_infos for info in part]
        return (
            self._join(obs),
            np.concatenate(rewards),
            np.concatenate(dones),
            [info for part in infos for info in part],
        )

    def reset(self) -> VecEnvObs:
        for g, remote in enumerate(self.remotes):
            lo, hi = self.starts[g], self.starts[g + 1]
            remote.send(("reset", (self._seeds[lo:hi], self._options[lo:hi]), {}))
        results = self._recv(range(len(self.remotes)))
        obs, reset_infos = zip(*results, strict=True)
        self.reset_infos = [info for part in reset_infos for info in part]
        self._reset_seeds()
        self._reset_options()
        return self._join(obs)

    def close(self) -> None:
        """Close every group's envs and end its process: within `CLOSE_TIMEOUT_S` in all, then terminated."""
        if self.closed:
            return
        self.closed = True
        deadline = time.monotonic() + CLOSE_TIMEOUT_S
        if self.waiting:  # a step was sent: take its answers (or the failure) before closing
            for remote in self.remotes:
                try:
                    if remote.poll(max(0.0, deadline - time.monotonic())):
                        remote.recv()
                except Exception:
                    pass
        for remote in self.remotes:
            try:
                remote.send(("close", (), {}))
            except OSError:
                pass
        for process in self.processes:
            process.join(timeout=max(0.0, deadline - time.monotonic()))
        for process in self.processes:
            if process.is_alive():
                process.terminate()
                process.join(timeout=5)
        for remote in self.remotes:
            remote.close()

    def get_images(self) -> Sequence[np.ndarray | None]:
        for remote in self.remotes:
            remote.send(("get_images", (), {}))
        return [image for part in self._recv(range(len(self.remotes))) for image in part]

    def has_attr(self, attr_name: str) -> bool:
        """Asked in every group's process, so an attribute whose value does not pickle counts too."""
        for remote in self.remotes:
            remote.send(("has_attr", (attr_name,), {}))
        return all(self._recv(range(len(self.remotes))))

    def get_attr(self, attr_name: str, indices: VecEnvIndices = None) -> list[Any]:
        return self._call("get_attr", indices, (attr_name,))

    def set_attr(self, attr_name: str, value: Any, indices: VecEnvIndices = None) -> None:
        self._call("set_attr", indices, (attr_name, value))

    def env_method(
        self, method_name: str, *method_args: Any, indices: VecEnvIndices = None, **method_kwargs: Any
    ) -> list[Any]:
        return self._call("env_method", indices, (method_name, *method_args), method_kwargs)

    def env_is_wrapped(self, wrapper_class: type[gym.Wrapper], indices: VecEnvIndices = None) -> list[bool]:
        return self._call("env_is_wrapped", indices, (wrapper_class,))
