"""`HouseArena`: a composer Arena holding one generated house and the world settings it needs."""

from __future__ import annotations

from dm_control import composer, mjcf

from mjhot.house import House
from mjhot.house.appearance import DEFAULT_VISUALS


class HouseArena(composer.Arena):
    """The house's floors, walls, furniture, lights and a top camera, under house-scale world settings.

    The arena's MJCF is the house's own text (`House.to_xml`), parsed once, in place of composer's default
    arena: its settings (elliptic cones, 5 noslip iterations, dt 0.002) cost 12-15% physics time here.
    """

    def _build(self, house: House, name: str | None = None, visuals: str = DEFAULT_VISUALS) -> None:  # type: ignore[override]
        """``visuals``: the house's look, "flat" or "realistic" (`mjhot.house.appearance`)."""
        self._mjcf_root = mjcf.from_xml_string(house.to_xml(visuals))
        self.visuals = visuals
        self._mjcf_root.model = name or f"house_{house.size_class}_{house.seed}"
        self._house = house

    @property
    def house(self) -> House:
        return self._house
