"""The agent contract: what an agent is, what the environment tells it, and how the harness finds it.

An agent is a dm_control-style policy, ``agent(time_step) -> action``, with ``reset()``, and optionally
``seed``, ``configure``, ``render`` and ``requires_privileged`` (`Agent` is the whole contract). Whoever
runs it (``mjhot evaluate``, or `bind` for a plain dm_env loop or the dm_control viewer) calls, for every
episode and in this order:

1. ``agent.seed(episode_seed(episode_id))`` -- each episode's randomness follows from its id;
2. ``agent.configure(info)`` -- `EnvInfo`, what the environment fixes and the agent must not guess: the
   step limit, the camera, the action set and its move sizes, the task's pick radius and capacity, and,
   where the environment is privileged, the house's full `HouseSpec`;
3. ``agent.reset()``, then ``agent(time_step)`` until the episode ends.

`AgentBase` gives every optional part a default (no seeding, no panel, not privileged, ``configure``
keeps the info), so an agent writes ``__call__`` and what it needs. An object with only ``__call__`` and
``reset`` is taken too: `as_agent` gives it those defaults, once, when the harness takes it in (the
harness never probes an agent afterwards). ``requires_privileged`` makes the harness build the
environment with the oracle observations (``privileged/*``) and hand over the house.

Agents are found by name without importing them: the ``mjhot.agents`` entry-point group (ours are
registered by the ``policies`` package in pyproject.toml), or ``package.module:Class`` for a user's own.

An agent reads the files it needs (checkpoints, configurations) when it is built. `make_agent_reading`
builds one and names every data file its construction read, with its SHA-256 (``mjhot evaluate`` keeps them
in a run's manifest, so that a resume under other weights is refused), whatever the agent and however it
names them: shipped checkpoints, a path in its keyword arguments, a path in a configuration file.
"""

from __future__ import annotations

import hashlib
import importlib
import inspect
import os
import site
import sys
from dataclasses import dataclass
from importlib.metadata import entry_points
from pathlib import Path
from typing import TYPE_CHECKING, Any, Protocol, runtime_checkable

import dm_env
import numpy as np

if TYPE_CHECKING:
    from mjhot.house.spec import HouseSpec
    from mjhot.robot import CameraConfig

GROUP = "mjhot.agents"


@dataclass(frozen=True)
class EnvInfo:
    """What the environment fixes, as the agent receives it through ``configure``.

    ``actions`` are the action names in index order (Long-HOT: FORWARD, TURN_LEFT, TURN_RIGHT, PICKUP,
    DROP); ``forward_m`` and ``turn_deg`` the size of one FORWARD and one TURN. ``pick_radius`` and
    ``capacity`` are the transport rules (None for tasks without pick and drop), ``reach`` the reach rule
    (``"line_of_sight"`` or the paper's ``"distance"``, see `mjhot.tasks.rules`). ``house`` is the full
    specification of the current house, only where the environment is privileged (None otherwise).
    ``sensors`` names the robot's noise preset (``"paper"``: noiseless depth, moves and odometry, as in the
    paper; ``"noisy"``; see `mjhot.robot.noise`), so an agent can tell which world it acts in.
    ``goal_range`` is the episode's level's geodesic goal range in metres (Table 1: every object, the container
    and the start lie this far from the goal), where the task has levels and its next episode's is known.
    """

    max_steps: int
    actions: tuple[str, ...]
    forward_m: float
    turn_deg: float
    camera: CameraConfig
    privileged: bool = False
    pick_radius: float | None = None
    capacity: int | None = None
    reach: str | None = None
    visuals: str | None = None
    house: HouseSpec | None = None
    sensors: str = "paper"
    goal_range: tuple[float, float] | None = None

    def action(self, name: str) -> int:
        """The index of the action called ``name``."""
        try:
            return self.actions.index(name)
        except ValueError:
            raise ValueError(f"this environment has no action {name!r}: its actions are {self.actions}") from None


def episode_seed(episode_id: str) -> int:
    """The seed of an episode's agent: a pure function of the episode id, so a rerun repeats itself."""
    return int.from_bytes(hashlib.sha256(episode_id.encode()).digest()[:4], "little")


@runtime_checkable
class Policy(Protocol):
    """The least an agent is: an action per time step, and a reset between episodes."""

    def reset(self) -> None: ...

    def __call__(self, time_step: dm_env.TimeStep) -> int: ...


@runtime_checkable
class Agent(Protocol):
    """The whole contract (`AgentBase` implements all but ``__call__``; `as_agent` completes a `Policy`)."""

    requires_privileged: bool

    def seed(self, seed: int) -> None: ...

    def configure(self, info: EnvInfo) -> None: ...

    def reset(self) -> None: ...

    def __call__(self, time_step: dm_env.TimeStep) -> int: ...

    def render(self, size_px: int) -> np.ndarray | None: ...


class AgentBase:
    """Defaults for the parts of `Agent` an agent may leave out."""

    requires_privileged: bool = False
    info: EnvInfo | None = None

    def seed(self, seed: int) -> None:
        """Re-seed the agent's randomness (evaluation seeds each episode); nothing to do by default."""

    def configure(self, info: EnvInfo) -> None:
        """Take what the environment fixes; called before every episode's reset."""
        self.info = info

    def reset(self) -> None:
        """Forget the last episode."""

    def render(self, size_px: int = 384) -> np.ndarray | None:
        """An RGB panel of the agent's own state for episode videos (None: no panel)."""
        return None

    def __call__(self, time_step: dm_env.TimeStep) -> int:
        raise NotImplementedError

    def require_info(self) -> EnvInfo:
        """The configured `EnvInfo`, or an error saying how to provide it."""
        if self.info is None:
            name = type(self).__name__
            raise RuntimeError(
                f"{name} has not been told what the environment fixes (step limit, camera, actions): run it "
                "through mjhot.agents.bind(agent, env), or call agent.configure(mjhot.agents.env_info(env)) after "
                "each env.reset() (mjhot evaluate does this)"
            )
        return self.info


def env_info(env: Any) -> EnvInfo:
    """The `EnvInfo` of an mjhot environment's current task (a composer Environment or the house-switching
    one; after a reset, as a new house may come with it)."""
    task = getattr(env, "task", None)
    if task is None or not callable(getattr(task, "env_info", None)):
        raise TypeError(f"{type(env).__name__} is not an mjhot environment (its task has no env_info())")
    return task.env_info()


class BoundAgent:
    """``agent`` as a plain policy over ``env``: on each episode's first step it seeds the agent from the
    episode's id (where the task has episodes), configures it with the environment's `EnvInfo` and resets
    it, as ``mjhot evaluate`` does. For dm_env loops and ``dm_control.viewer.launch``."""

    def __init__(self, agent: Policy, env: Any) -> None:
        self.agent = as_agent(agent)
        self.env = env

    def __call__(self, time_step: dm_env.TimeStep) -> int:
        if time_step.first():
            episode = self.env.task.episode  # None for a task without episodes (Roam)
            if episode is not None:
                self.agent.seed(episode_seed(episode.episode_id))
            self.agent.configure(env_info(self.env))
            self.agent.reset()
        return self.agent(time_step)


def bind(agent: Policy, env: Any) -> BoundAgent:
    """``policy = bind(agent, env)``: see `BoundAgent`."""
    return BoundAgent(agent, env)


class _WithDefaults(AgentBase):
    """A bare `Policy` with `AgentBase`'s defaults for what it leaves out; everything else is its own."""

    def __init__(self, policy: Policy) -> None:
        self.policy = policy
        self.requires_privileged = bool(getattr(policy, "requires_privileged", False))
        for name in ("seed", "configure", "render"):  # the policy's own, where it has them
            if callable(getattr(policy, name, None)):
                setattr(self, name, getattr(policy, name))

    def reset(self) -> None:
        self.policy.reset()

    def __call__(self, time_step: dm_env.TimeStep) -> int:
        return self.policy(time_step)

    def __getattr__(self, name: str) -> Any:
        return getattr(self.policy, name)


def as_agent(agent: Any) -> Agent:
    """``agent`` as the whole `Agent` contract (a bare `Policy` gets `AgentBase`'s defaults), or an error
    naming what it lacks."""
    if isinstance(agent, Agent):
        return agent
    if isinstance(agent, Policy):
        return _WithDefaults(agent)
    missing = [m for m in ("reset", "__call__") if not callable(getattr(agent, m, None))]
    raise TypeError(
        f"{type(agent).__name__} is not an agent (mjhot.agents.Agent): it lacks {missing}; an agent needs "
        "__call__(time_step) -> action and reset(), and may subclass mjhot.agents.AgentBase for the rest"
    )


def registered_agents() -> dict[str, str]:
    """Name -> ``module:Class`` of every registered agent."""
    return {ep.name: ep.value for ep in entry_points(group=GROUP)}


def load_agent_class(spec: str) -> type:
    if ":" in spec:
        module_name, _, attr = spec.partition(":")
        try:
            module = importlib.import_module(module_name)
        except ImportError as e:
            raise ValueError(f"agent {spec!r}: cannot import module {module_name!r} ({e})") from None
        try:
            return getattr(module, attr)
        except AttributeError:
            raise ValueError(f"agent {spec!r}: module {module_name!r} has no attribute {attr!r}") from None
    found = [ep for ep in entry_points(group=GROUP) if ep.name == spec]
    if not found:
        names = ", ".join(sorted(registered_agents())) or "(none: is mjhot installed with `pip install -e .`?)"
        raise ValueError(f"unknown agent {spec!r}: registered agents are {names}; or pass package.module:Class")
    return found[0].load()


def make_agent(spec: str, kwargs: dict | None = None) -> Agent:
    """Build the agent ``spec`` names with ``kwargs``, as the whole contract (`as_agent`); errors name the
    problem."""
    return _build(spec, load_agent_class(spec), kwargs)


def _build(spec: str, cls: type, kwargs: dict | None) -> Agent:
    kwargs = dict(kwargs or {})
    try:
        inspect.signature(cls).bind(**kwargs)
    except TypeError as e:
        raise ValueError(f"agent {spec!r} does not take these arguments {sorted(kwargs)}: {e}") from None
    except ValueError:  # no signature to read (a builtin): let the call say what is wrong
        pass
    return as_agent(cls(**kwargs))


# ------------------------------------------------------------------------------------------------------
# The files an agent reads while it is built: an audit hook (`sys.addaudithook`, installed on first use and
# a no-op while no capture is open) sees every ``open`` the interpreter makes, whoever makes it (torch.load,
# a zip reader, a JSON config), so no agent has to list its files and mjhot never imports the agents'
# packages. Only data files count: not Python code or extension modules, not the interpreter's and the
# installed packages' own files (those are the code, which `mjhot.bench.common.code_version` names), not
# package metadata, not /proc, /dev or /sys, not files opened for writing.

_CAPTURES: list[list[str]] = []
_HOOKED = False
_WRITE_FLAGS = os.O_WRONLY | os.O_RDWR | os.O_APPEND | os.O_CREAT | os.O_TRUNC
_CODE_SUFFIXES = (".py", ".pyc", ".pyo", ".so", ".pyd", ".pth")
ROOT = Path(__file__).resolve().parents[1]  # the checkout (or site-packages) mjhot runs from


def _audit(event: str, args: tuple) -> None:
    if event != "open" or not _CAPTURES:
        return
    path, mode, flags = args
    if not isinstance(path, str | bytes | os.PathLike):
        return  # a file descriptor
    if (mode is not None and any(c in mode for c in "wax+")) or (mode is None and flags & _WRITE_FLAGS):
        return
    _CAPTURES[-1].append(os.path.abspath(os.fsdecode(path)))


def _is_under(path: str, folder: str | None) -> bool:
    return bool(folder) and (path == folder or path.startswith(folder.rstrip(os.sep) + os.sep))


def _is_data(path: str, home: str | None) -> bool:
    """Whether ``path`` is one of the agent's data files: not code, package metadata or a special file, and
    either in the agent's own package (``home``: shipped checkpoints, also in an installed wheel) or
    outside the interpreter's and the installed packages' folders."""
    if path.endswith(_CODE_SUFFIXES) or any(p.endswith((".dist-info", ".egg-info")) for p in Path(path).parts):
        return False
    if any(_is_under(path, s) for s in ("/proc", "/dev", "/sys")) or not os.path.isfile(path):
        return False
    system = {sys.prefix, sys.base_prefix, sys.exec_prefix, sys.base_exec_prefix, *site.getsitepackages()}
    system.add(site.getusersitepackages())
    return _is_under(path, home) or not any(_is_under(path, s) for s in system)


def _home(cls: type) -> str | None:
    """The folder of the top-level package ``cls`` comes from (or its module file)."""
    top = sys.modules.get(cls.__module__.partition(".")[0])
    file = getattr(top, "__file__", None)
    if not file:
        return None
    file = os.path.abspath(file)
    return os.path.dirname(file) if os.path.basename(file) == "__init__.py" else file


def file_digest(path: str | Path) -> str:
    """The SHA-256 of a file's contents (hex)."""
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def display_path(path: str | Path) -> str:
    """``path`` relative to the checkout mjhot runs from where it is inside it (the same in every clone),
    else absolute."""
    path = Path(path).resolve()
    return str(path.relative_to(ROOT)) if path.is_relative_to(ROOT) else str(path)


def make_agent_reading(spec: str, kwargs: dict | None = None) -> tuple[Agent, dict[str, str]]:
    """`make_agent`, and the data files the agent's construction read: ``{path: sha256}`` (paths as
    `display_path` gives them, sorted). Files an agent reads later (in ``configure`` or on a step) are not
    seen: an agent reads its checkpoints when it is built."""
    global _HOOKED
    if not _HOOKED:
        sys.addaudithook(_audit)
        _HOOKED = True
    cls = load_agent_class(spec)  # the imports' own reads are code, not the agent's files
    seen: list[str] = []
    _CAPTURES.append(seen)
    try:
        agent = _build(spec, cls, kwargs)
    finally:
        _CAPTURES.remove(seen)
        if _CAPTURES:  # an agent built inside another's construction: its files are the outer one's too
            _CAPTURES[-1].extend(seen)
    home = _home(cls)
    files = {display_path(p): file_digest(p) for p in dict.fromkeys(seen) if _is_data(p, home)}
    return agent, dict(sorted(files.items()))
