"""The geometry a house is made of: boxes, vertical cylinders and convex meshes, in world coordinates.

Every part of a house (walls, floors, furniture, lamps) is a `Solid`. The MJCF emitter and the occupancy
rasterizer both read the same list, so what the robot can hit and what the grid marks cannot drift apart.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

# Geom groups. Group 0 is what the robot's body can hit; the others never collide. MuJoCo's viewers show
# groups 0-2 by default, so the ceiling sits in 3: a viewer looks into the house from above, while the
# robot's camera (mjhot.render.camera) shows 0-3.
GROUP_SOLID = 0  # walls, furniture: rendered and colliding
GROUP_VISUAL = 1  # floors, rugs, trim, decor above the robot: rendered only
GROUP_PROPS = 2  # task objects (targets, container, goal)
GROUP_CEILING = 3  # ceiling and lamps
GROUP_COLLISION_ONLY = 4  # the physics floor plane and the robot's collision shapes


@dataclass(frozen=True)
class MeshAsset:
    """A convex triangle mesh in its own frame (vertices in metres, faces index vertices)."""

    name: str
    vertices: np.ndarray = field(compare=False)
    faces: np.ndarray = field(compare=False)


@dataclass(frozen=True)
class Solid:
    """One geom. ``size`` follows MuJoCo: box half-extents (3); cylinder (radius, half-height); mesh ()."""

    kind: str  # "box" | "cylinder" | "mesh"
    pos: tuple[float, float, float]
    size: tuple[float, ...]
    material: str
    yaw: float = 0.0
    mesh: MeshAsset | None = None
    collide: bool = True
    group: int = GROUP_SOLID
    label: str = ""  # what it is part of, e.g. "wall", "sofa"; becomes part of the geom name

    def z_range(self) -> tuple[float, float]:
        """Lowest and highest z of the solid."""
        if self.kind == "box":
            return self.pos[2] - self.size[2], self.pos[2] + self.size[2]
        if self.kind == "cylinder":
            return self.pos[2] - self.size[1], self.pos[2] + self.size[1]
        assert self.mesh is not None
        z = self.mesh.vertices[:, 2]
        return self.pos[2] + float(z.min()), self.pos[2] + float(z.max())

    def footprint_in_band(self, band: tuple[float, float]) -> np.ndarray | None:
        """The solid's cross-section between heights ``band`` projected on the floor.

        Returns a convex polygon (K, 2), counter-clockwise, in world xy, or ``None`` if the solid does not
        reach into the band. Cylinders return a 64-gon; callers that want the exact disc use ``pos``/``size``.
        """
        lo, hi = self.z_range()
        if hi <= band[0] or lo >= band[1]:
            return None
        c, s = np.cos(self.yaw), np.sin(self.yaw)
        rot = np.array([[c, -s], [s, c]])
        if self.kind == "box":
            hx, hy = self.size[0], self.size[1]
            local = np.array([[-hx, -hy], [hx, -hy], [hx, hy], [-hx, hy]])
        elif self.kind == "cylinder":
            t = np.linspace(0.0, 2 * np.pi, 64, endpoint=False)
            local = self.size[0] * np.stack([np.cos(t), np.sin(t)], axis=1)
        else:
            assert self.mesh is not None
            local = _convex_slice_xy(self.mesh.vertices + np.array([0.0, 0.0, self.pos[2]]), self.mesh.faces, band)
            if local is None:
                return None
        return local @ rot.T + np.array(self.pos[:2])


def _convex_slice_xy(vertices: np.ndarray, faces: np.ndarray, band: tuple[float, float]) -> np.ndarray | None:
    """xy hull of a convex mesh clipped to ``band[0] <= z <= band[1]``: kept vertices plus edge crossings."""
    z = vertices[:, 2]
    pts = [vertices[(z >= band[0]) & (z <= band[1]), :2]]
    edges = np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]])
    a, b = vertices[edges[:, 0]], vertices[edges[:, 1]]
    for plane in band:
        za, zb = a[:, 2] - plane, b[:, 2] - plane
        cross = (za * zb) < 0
        if np.any(cross):
            t = za[cross] / (za[cross] - zb[cross])
            pts.append(a[cross, :2] + t[:, None] * (b[cross, :2] - a[cross, :2]))
    allpts = np.concatenate(pts)
    if len(allpts) < 3:
        return None
    return convex_hull_2d(allpts)


def convex_hull_2d(points: np.ndarray) -> np.ndarray:
    """Counter-clockwise convex hull (Andrew's monotone chain) of (N, 2) points."""
    pts = np.unique(np.round(points, 9), axis=0)
    if len(pts) < 3:
        return pts

    def half(seq: np.ndarray) -> list[np.ndarray]:
        out: list[np.ndarray] = []
        for p in seq:
            while len(out) >= 2:
                o, a = out[-2], out[-1]
                if (a[0] - o[0]) * (p[1] - o[1]) - (a[1] - o[1]) * (p[0] - o[0]) <= 0:
                    out.pop()
                else:
                    break
            out.append(p)
        return out

    lower, upper = half(pts), half(pts[::-1])
    return np.array(lower[:-1] + upper[:-1])
