"""Find agent classes by name without importing them: the `mjhot.agents` entry-point group (our agents are
registered by the `policies` package in pyproject.toml), or ``package.module:Class`` for a user's own."""

from __future__ import annotations

import importlib
from importlib.metadata import entry_points

GROUP = "mjhot.agents"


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
