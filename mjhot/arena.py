"""`HouseArena`: a composer Arena holding one generated house and the world settings it needs."""

from __future__ import annotations

from dm_control import composer

from mjhot.house import House
from mjhot.house.emit import world_settings


class HouseArena(composer.Arena):
    """The house's floors, walls, furniture, lights and a top camera, under house-scale world settings."""

    def _build(self, house: House, name: str | None = None) -> None:  # type: ignore[override]
        super()._build(name=name or f"house_{house.size_class}_{house.seed}")
        world_settings(self._mjcf_root)
        house.build_mjcf(self._mjcf_root)
        self._house = house

    @property
    def house(self) -> House:
        return self._house
