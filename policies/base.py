"""The agent protocol: a dm_control-style policy, ``agent(time_step) -> action`` plus ``reset()``.

It runs in plain dm_env loops, in `mjhot evaluate`, and in `dm_control.viewer.launch(env, policy=agent)`.
An agent that needs the oracle observations (``privileged/*``) says so with ``requires_privileged``.
"""

from __future__ import annotations

from typing import Protocol, runtime_checkable

import dm_env


@runtime_checkable
class Agent(Protocol):
    requires_privileged: bool

    def reset(self) -> None: ...

    def __call__(self, time_step: dm_env.TimeStep) -> int: ...
