"""`PropScene`: the props of a Long-HOT scene in one house -- K target objects, the container, the goal marker
and the distractor slots -- attached to the arena once and placed per episode.

Long-HOT (`mjhot.tasks.longhot`) moves them as the transport goes on; ObjectNav (`mjhot.tasks.objectnav`)
leaves every one where its scene put it. Both see the same world: the same props, paints, lights and
distractors, and the same line-of-sight test for the reach rule.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np
from dm_control import composer

from mjhot.episodes.distractors import SHAPES
from mjhot.episodes.episode import Episode
from mjhot.props import (
    CONTAINER_SHAPE,
    GOAL_SHAPE,
    TARGET_SHAPE,
    Prop,
    container,
    distractor_prop,
    goal_marker,
    target_object,
)
from mjhot.tasks.sight import prop_points, sees_any

LightAt = Callable[[float, float], "np.ndarray | None"]


class PropScene:
    """The props of ``k``-object scenes: distractor slots per shape, as many as the most any of ``episodes``
    has (none when ``distractors`` is off)."""

    def __init__(self, arena: composer.Arena, k: int, episodes: Sequence[Episode], distractors: bool = True) -> None:
        self.k = int(k)
        self.distractors = bool(distractors)
        self.targets: list[Prop] = [target_object(i) for i in range(self.k)]
        self.container = container()
        self.goal = goal_marker()
        self.distractor_slots: dict[str, list[Prop]] = {}
        for shape in SHAPES:
            most = max((sum(d.shape == shape for d in self.distractors_of(e)) for e in episodes), default=0)
            self.distractor_slots[shape] = [distractor_prop(i, shape) for i in range(most)]
        slots = [p for props in self.distractor_slots.values() for p in props]
        for prop in [*self.targets, self.container, self.goal, *slots]:
            prop.attach_to(arena)

    @property
    def objects(self) -> list[Prop]:
        """The targets, the container and the goal: the object order of closeness vectors (K + 2)."""
        return [*self.targets, self.container, self.goal]

    def distractors_of(self, episode: Episode) -> tuple:
        return episode.distractors if self.distractors else ()

    def place_distractors(self, physics, episode: Episode, light_at: LightAt) -> None:
        used = {shape: 0 for shape in SHAPES}
        for d in self.distractors_of(episode):
            prop = self.distractor_slots[d.shape][used[d.shape]]
            used[d.shape] += 1
            prop.resize(physics, d.radius, d.height)
            prop.paint(d.rgb)
            prop.move_to(physics, *d.xy)
            # Under flat visuals distractors glow like the targets, so the colour is all that tells them apart.
            prop.set_light(physics, light_at(*d.xy))
        for shape, props in self.distractor_slots.items():
            for prop in props[used[shape] :]:
                prop.hide(physics)

    def place(self, physics, episode: Episode, light_at: LightAt) -> None:
        """Every prop where ``episode`` puts it at the start (targets, container and goal on the floor)."""
        for prop, xy in zip([*self.targets, self.container], [*episode.objects, episode.container], strict=True):
            prop.move_to(physics, *xy)
            prop.set_light(physics, light_at(*xy))
        self.goal.move_to(physics, *episode.goal)
        self.goal.set_light(physics, light_at(*episode.goal))
        self.place_distractors(physics, episode, light_at)

    def geom_ids(self, physics) -> np.ndarray:
        """(K + 2,) geom ids of the targets, the container and the goal in ``physics`` (a segmentation
        render's ids map to object indices through this)."""
        return np.array([int(physics.bind(p.geom).element_id) for p in self.objects], dtype=np.int32)

    def positions(self, physics) -> np.ndarray:
        """(K + 2, 3) where the targets, the container and the goal are drawn now."""
        return np.array([p.position(physics) for p in self.objects], dtype=np.float64)


def object_shape(index: int, k: int) -> tuple[float, float]:
    """(radius, height) of object ``index`` of a K-object scene: a target, the container (K) or the goal (K + 1)."""
    if index == k + 1:
        return GOAL_SHAPE
    return CONTAINER_SHAPE if index == k else TARGET_SHAPE


def sees_object(physics, eye_height: float, robot_xy: Sequence[float], xy: Sequence[float], shape: tuple) -> bool:
    """The reach rule's line-of-sight test (`mjhot.tasks.sight`): a clear line from the camera at
    ``eye_height`` above ``robot_xy`` to some point of the prop of ``shape`` standing at ``xy``."""
    eye = np.array([robot_xy[0], robot_xy[1], eye_height])
    return sees_any(physics.model.ptr, physics.data.ptr, eye, prop_points(robot_xy, xy, *shape))
