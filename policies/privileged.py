"""The one way an oracle agent learns its house: regenerate it from the ``privileged/house`` observation.

The house generator is a pure function of (seed, size), so ``[seed, size index]`` is all an oracle needs to
rebuild the ground-truth grid itself; no simulator internals cross into the agent.
"""

from __future__ import annotations

from mjhot.house import House, generate_house
from mjhot.house.spec import SIZE_CLASSES


class GroundTruthHouse:
    """Caches the last house, so consecutive episodes in one house regenerate nothing."""

    def __init__(self, who: str = "this agent", flag: str = "privileged=True") -> None:
        self._who, self._flag = who, flag
        self._key: tuple[int, str] | None = None
        self.house: House | None = None

    def __call__(self, obs: dict) -> House:
        if "privileged/house" not in obs:
            raise ValueError(f"{self._who} needs the privileged/house observation: build the task with {self._flag}")
        seed, size_index = (int(v) for v in obs["privileged/house"])
        key = (seed, sorted(SIZE_CLASSES)[size_index])
        if key != self._key or self.house is None:
            self.house = generate_house(*key)
            self._key = key
        return self.house
