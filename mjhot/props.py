"""Task props as composer entities: target cylinders in distinct colours, the yellow container and the green
goal marker (their colours: `mjhot.palette`). Each is attached to the arena on a mocap frame, so moving one
needs no recompile.

Props do not collide (the pick and drop are abstract, as in the paper and MultiON): the robot can pass
through them, and geodesic distances never route around them.
"""

from __future__ import annotations

import numpy as np
from dm_control import composer, mjcf

from mjhot.house.solids import GROUP_PROPS
from mjhot.palette import CONTAINER_RGB, GOAL_RGB, TARGET_PALETTE

GLOW = 0.25  # the flat look's emission: props stand out from any room light
HIDDEN_Z = -5.0  # where a carried prop waits, below the floor and out of every camera's view
# (radius, height) in metres of each kind of prop.
TARGET_SHAPE = (0.12, 0.5)
CONTAINER_SHAPE = (0.22, 0.35)
GOAL_SHAPE = (0.18, 1.0)


class Prop(composer.Entity):
    """A vertical cylinder (or a box or a sphere: distractors) standing on the floor."""

    def _build(
        self, name: str, radius: float, height: float, rgb: tuple[float, float, float], shape: str = "cylinder"
    ) -> None:
        root = mjcf.RootElement(model=name)
        self._material = root.asset.add("material", name="paint", rgba=(*rgb, 1.0), emission=GLOW, specular=0.3)
        body = root.worldbody.add("body", name="body")
        size = {"cylinder": (radius, height / 2), "box": (radius, radius, height / 2), "sphere": (radius,)}
        if shape not in size:
            raise ValueError(f"prop shape must be one of {', '.join(size)}, got {shape!r}")
        self._geom = body.add(
            "geom",
            name="shape",
            type=shape,
            size=size[shape],
            pos=(0.0, 0.0, height / 2),
            material="paint",
            contype=0,
            conaffinity=0,
            group=GROUP_PROPS,
        )
        self._root = root
        self.radius, self.height, self.rgb = radius, height, rgb
        self._frame: mjcf.Element | None = None

    @property
    def mjcf_model(self) -> mjcf.RootElement:
        return self._root

    @property
    def geom(self) -> mjcf.Element:
        """The prop's one geom (segmentation renders name objects by it)."""
        return self._geom

    def position(self, physics) -> np.ndarray:
        """Where the prop stands now, (x, y, z) of its base (z = HIDDEN_Z while hidden)."""
        if self._frame is None:
            raise RuntimeError(f"prop {self._root.model} is not attached to an arena")
        return np.array(physics.bind(self._frame).mocap_pos, dtype=np.float64)

    def attach_to(self, arena: composer.Arena) -> None:
        self._frame = arena.attach(self)
        self._frame.mocap = True

    def move_to(self, physics, x: float, y: float, z: float = 0.0) -> None:
        if self._frame is None:
            raise RuntimeError(f"prop {self._root.model} is not attached to an arena")
        physics.bind(self._frame).mocap_pos = np.array([x, y, z])

    def resize(self, physics, radius: float, height: float) -> None:
        """Give the shape another size (distractors take each episode's); no recompile."""
        geom = physics.bind(self._geom)
        kind = self._geom.type
        geom.size[:] = {"cylinder": (radius, height / 2, 0), "box": (radius, radius, height / 2)}.get(
            kind, (radius, 0, 0)
        )
        geom.pos[2] = radius if kind == "sphere" else height / 2
        self.radius, self.height = radius, height

    def paint(self, rgb: tuple[float, float, float]) -> None:
        """Change the base colour (before `set_light`): distractors take each episode's colour."""
        self.rgb = tuple(float(c) for c in rgb)

    def set_light(self, physics, light_rgb: np.ndarray | None) -> None:
        """Show the prop under a room's light colour, without the flat look's glow (None: the flat look)."""
        paint = physics.bind(self._material)
        if light_rgb is None:
            paint.rgba = (*self.rgb, 1.0)
            paint.emission = GLOW
        else:
            paint.rgba = (*np.clip(np.asarray(self.rgb) * light_rgb, 0.0, 1.0), 1.0)
            paint.emission = 0.0

    def hide(self, physics) -> None:
        self.move_to(physics, 0.0, 0.0, HIDDEN_Z)


def distractor_prop(index: int, shape: str) -> Prop:
    """A distractor slot of one shape; its size and colour come from each episode (`Distractor`)."""
    return Prop(name=f"distractor_{index}_{shape}", radius=1.0, height=1.0, rgb=(0.5, 0.5, 0.5), shape=shape)


def target_object(index: int) -> Prop:
    if not 0 <= index < len(TARGET_PALETTE):
        raise ValueError(f"target index {index} out of range: the palette has {len(TARGET_PALETTE)} colours (K <= 8)")
    name, rgb = TARGET_PALETTE[index]
    return Prop(name=f"object_{index}_{name}", radius=TARGET_SHAPE[0], height=TARGET_SHAPE[1], rgb=rgb)


def container() -> Prop:
    return Prop(name="container", radius=CONTAINER_SHAPE[0], height=CONTAINER_SHAPE[1], rgb=CONTAINER_RGB)


def goal_marker() -> Prop:
    return Prop(name="goal", radius=GOAL_SHAPE[0], height=GOAL_SHAPE[1], rgb=GOAL_RGB)
