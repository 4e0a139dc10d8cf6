"""Room culling: send the renderer only the rooms the camera can see, so a frame costs the same in any house.

A house's rooms are rectangles that meet at walls as high as the ceiling; one room sees another only through
doorways. From the camera's floor position and heading, `RoomCulling` walks the rooms it can see: its own
room(s), then, through each doorway whose span falls inside the horizontal field of view, the room behind,
with the view narrowed to that doorway (portal culling in the floor plane). The camera has no pitch, so the
horizontal field of view is an exact wedge in the floor plane; a doorway's centre line passes every ray
that passes the opening, so the narrowed views are supersets and nothing visible is dropped.

Every static geom of the house belongs to the rooms its world bounding box touches (walls to the rooms on
both sides); geoms of rooms not seen are moved to a geom group the camera does not draw for the one render,
and put back right after (geom groups matter to nothing else while the physics is not stepping; the robot,
the props and anything outside every room are always drawn).
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

from mjhot.geometry import wrap_angle
from mjhot.house.floorplan import Floorplan

HIDDEN_GROUP = 5  # a geom group no camera of mjhot draws
_MARGIN = math.radians(2.0)  # added to each side of the field of view, against round-off at the edges
_TOUCH = 0.02  # m beyond a wall's face that still counts as touching a room
_MAX_DEPTH = 24  # doorways in a row; far more than any house has in one line of sight


def _through(
    xy: np.ndarray, yaw: float, p: np.ndarray, q: np.ndarray, lo: float, hi: float
) -> list[tuple[float, float]]:
    """The part of the view [lo, hi] (bearings relative to ``yaw``, within (-pi, pi)) that passes the segment
    p-q. The segment subtends the short way round from p's bearing to q's, which may run through the
    direction behind the camera (bearing +-pi): that sweep is tried as it is and shifted by a full turn."""
    a = wrap_angle(math.atan2(p[1] - xy[1], p[0] - xy[0]) - yaw)
    sweep = wrap_angle(math.atan2(q[1] - xy[1], q[0] - xy[0]) - math.atan2(p[1] - xy[1], p[0] - xy[0]))
    s, e = (a, a + sweep) if sweep >= 0 else (a + sweep, a)
    out = []
    for shift in (0.0, -2 * math.pi, 2 * math.pi):
        new_lo, new_hi = max(lo, s + shift - _MARGIN), min(hi, e + shift + _MARGIN)
        if new_lo < new_hi:
            out.append((new_lo, new_hi))
    return out


class RoomCulling:
    """Which static geoms of one house the camera cannot see from its current pose.

    ``plan``: the house's floorplan; ``thickness``: the wall thickness (a doorway sits on the wall's centre
    line). Binds lazily to the first model it renders (the house's world-body geoms)."""

    def __init__(self, plan: Floorplan, thickness: float) -> None:
        self.plan = plan
        self.thickness = float(thickness)
        self._rects = np.array([(r.rect.x0, r.rect.y0, r.rect.x1, r.rect.y1) for r in plan.rooms])
        self._doors: list[list[tuple[int, np.ndarray, np.ndarray]]] = [[] for _ in plan.rooms]
        for d in plan.doors:
            a, b = d.span
            p, q = ((a, d.line), (b, d.line)) if d.axis == "x" else ((d.line, a), (d.line, b))
            i, j = d.rooms
            self._doors[i].append((j, np.array(p), np.array(q)))
            self._doors[j].append((i, np.array(p), np.array(q)))
        self._model: mujoco.MjModel | None = None
        self.last_visible: set[int] = set()  # rooms seen at the last `hidden` call (for tests and plots)

    # -- binding ------------------------------------------------------------------------------------
    def _bind(self, model: mujoco.MjModel, data: mujoco.MjData) -> None:
        """Room membership of every static, drawn geom of the world body, from its world bounding box."""
        static = np.nonzero((model.geom_bodyid == 0) & (model.geom_group != HIDDEN_GROUP))[0]
        rot = data.geom_xmat[static].reshape(-1, 3, 3)
        aabb = model.geom_aabb[static]
        centre = data.geom_xpos[static] + np.einsum("gij,gj->gi", rot, aabb[:, :3])
        half = np.einsum("gij,gj->gi", np.abs(rot), aabb[:, 3:])
        pad = _TOUCH
        lo, hi = centre[:, :2] - half[:, :2], centre[:, :2] + half[:, :2]
        r = self._rects
        touches = (
            (lo[:, None, 0] <= r[None, :, 2] + pad)
            & (hi[:, None, 0] >= r[None, :, 0] - pad)
            & (lo[:, None, 1] <= r[None, :, 3] + pad)
            & (hi[:, None, 1] >= r[None, :, 1] - pad)
        )
        in_some_room = touches.any(axis=1)
        # Geoms outside every room (the physics floor plane, anything beyond the footprint) are always drawn.
        self._geoms = static[in_some_room]
        self._touches = touches[in_some_room]  # (geoms, rooms)
        lo, hi = lo[in_some_room], hi[in_some_room]
        self._corners = np.stack(
            [
                np.stack([lo[:, 0], lo[:, 1]], 1),
                np.stack([hi[:, 0], lo[:, 1]], 1),
                np.stack([hi[:, 0], hi[:, 1]], 1),
                np.stack([lo[:, 0], hi[:, 1]], 1),
            ],
            axis=1,
        )  # (geoms, 4, 2): the floor-plane bounding box
        self._lo, self._hi = lo, hi
        self._model = model

    # -- visibility ---------------------------------------------------------------------------------
    def rooms_at(self, xy: np.ndarray) -> list[int]:
        """The rooms whose rectangle (grown by half a wall) holds ``xy``: two in a doorway."""
        r, h = self._rects, self.thickness / 2 + _TOUCH
        inside = (r[:, 0] - h <= xy[0]) & (xy[0] <= r[:, 2] + h) & (r[:, 1] - h <= xy[1]) & (xy[1] <= r[:, 3] + h)
        return [int(i) for i in np.nonzero(inside)[0]]

    def visible_rooms(self, xy: np.ndarray, yaw: float, half_fov: float) -> dict[int, list[tuple[float, float]]] | None:
        """Rooms seen from ``xy`` looking along ``yaw`` with horizontal half-angle ``half_fov``, each with
        the bearings (relative to ``yaw``, radians) it is seen through; None when the camera stands outside
        every room (draw everything)."""
        start = self.rooms_at(xy)
        if not start:
            return None
        lo0, hi0 = -half_fov - _MARGIN, half_fov + _MARGIN
        seen: dict[int, list[tuple[float, float]]] = {room: [(lo0, hi0)] for room in start}
        stack = [(room, -1, lo0, hi0, 0) for room in start]
        while stack:
            room, came_from, lo, hi, depth = stack.pop()
            if depth >= _MAX_DEPTH:
                continue
            for other, p, q in self._doors[room]:
                if other == came_from:
                    continue
                for new_lo, new_hi in _through(xy, yaw, p, q, lo, hi):
                    seen.setdefault(other, []).append((new_lo, new_hi))
                    stack.append((other, room, new_lo, new_hi, depth + 1))
        return seen

    def hidden(
        self, model: mujoco.MjModel, data: mujoco.MjData, cam_id: int, fovy_deg: float, aspect: float
    ) -> np.ndarray:
        """Ids of the static geoms the camera ``cam_id`` cannot see now."""
        if model is not self._model:
            self._bind(model, data)
        xy = data.cam_xpos[cam_id, :2]
        # The camera looks along its -z axis; its heading is that axis in the floor plane.
        look = -data.cam_xmat[cam_id].reshape(3, 3)[:, 2]
        yaw = math.atan2(look[1], look[0])
        half_fov = math.atan(math.tan(math.radians(fovy_deg) / 2) * aspect)
        rooms = self.visible_rooms(xy, yaw, half_fov)
        if rooms is None:
            self.last_visible = set(range(len(self._rects)))
            return np.zeros(0, dtype=np.int64)
        self.last_visible = set(rooms)
        spans = [(room, lo, hi) for room, seen in rooms.items() for lo, hi in seen]
        room_of = np.array([r for r, _, _ in spans])
        # Only a geom of a seen room can be drawn: the bearings below are worked out for those alone, so the
        # cost follows the rooms in view rather than the house (the same geoms hidden as testing them all).
        touches = self._touches[:, room_of]  # (geoms, spans): the geom lies in the span's room
        near = np.nonzero(touches.any(axis=1))[0]
        # Each geom's bearings from the camera: the span of its bounding box's corners, or all round when
        # the box holds the camera or spans the direction behind it.
        rel = self._corners[near] - xy[None, None, :]
        ang = np.arctan2(rel[..., 1], rel[..., 0]) - yaw
        ang = (ang + math.pi) % (2 * math.pi) - math.pi
        amin, amax = ang.min(axis=1), ang.max(axis=1)
        box_lo, box_hi = self._lo[near], self._hi[near]
        holds = (box_lo[:, 0] <= xy[0]) & (xy[0] <= box_hi[:, 0]) & (box_lo[:, 1] <= xy[1]) & (xy[1] <= box_hi[:, 1])
        everywhere = holds | (amax - amin > math.pi)
        lo = np.array([v for _, v, _ in spans]) - _MARGIN
        hi = np.array([v for _, _, v in spans]) + _MARGIN
        overlaps = everywhere[:, None] | ((amin[:, None] <= hi[None, :]) & (amax[:, None] >= lo[None, :]))
        drawn = np.zeros(len(self._geoms), dtype=bool)
        drawn[near] = (touches[near] & overlaps).any(axis=1)
        return self._geoms[~drawn]

    def render_culled(self, model: mujoco.MjModel, hide: np.ndarray, render) -> None:
        """Run ``render()`` with the geoms ``hide`` moved to `HIDDEN_GROUP`, then put them back."""
        if len(hide) == 0:
            render()
            return
        saved = model.geom_group[hide].copy()
        model.geom_group[hide] = HIDDEN_GROUP
        try:
            render()
        finally:
            model.geom_group[hide] = saved
