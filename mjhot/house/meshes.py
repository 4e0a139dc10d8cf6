"""Convex furniture meshes built with trimesh (rounded cushions, frusta, foliage), cached by their dimensions.

Meshes stay convex on purpose: MuJoCo collides a mesh as its convex hull but ray-casts its triangles, so a
convex mesh is the one shape for which the robot's contacts, `mj_ray` and the occupancy grid all agree.
"""

from __future__ import annotations

import numpy as np
import trimesh

from mjhot.house.solids import MeshAsset

QUANTUM = 0.02  # mesh dimensions are rounded to this (m) so pieces share assets


def _q(x: float) -> float:
    return round(round(x / QUANTUM) * QUANTUM, 4)


def _asset(name: str, mesh: trimesh.Trimesh) -> MeshAsset:
    verts = np.round(np.asarray(mesh.vertices, dtype=np.float64), 4)
    faces = np.asarray(mesh.faces, dtype=np.int32)
    return MeshAsset(name, verts, faces)


class MeshLibrary:
    """Makes each distinct mesh once per house; ``assets`` lists them in creation order."""

    def __init__(self) -> None:
        self._by_name: dict[str, MeshAsset] = {}

    @property
    def assets(self) -> list[MeshAsset]:
        return list(self._by_name.values())

    def _get(self, name: str, build) -> MeshAsset:
        asset = self._by_name.get(name)
        if asset is None:
            asset = _asset(name, build())
            self._by_name[name] = asset
        return asset

    def rounded_box(self, sx: float, sy: float, sz: float, radius: float = 0.05) -> MeshAsset:
        """A box of full extents (sx, sy, sz) with rounded edges; origin at the centre of its base."""
        sx, sy, sz, radius = _q(sx), _q(sy), _q(sz), _q(min(radius, sx / 2, sy / 2, sz / 2))
        name = f"rbox_{sx:g}x{sy:g}x{sz:g}_r{radius:g}"

        def build() -> trimesh.Trimesh:
            ball = trimesh.creation.icosphere(subdivisions=1, radius=max(radius, 1e-3))
            corners = [
                (x, y, z)
                for x in (-sx / 2 + radius, sx / 2 - radius)
                for y in (-sy / 2 + radius, sy / 2 - radius)
                for z in (radius, sz - radius)
            ]
            pts = np.concatenate([ball.vertices + np.array(c) for c in corners])
            return trimesh.convex.convex_hull(pts)

        return self._get(name, build)

    def frustum(
        self, r_bottom: float, r_top: float, height: float, sections: int = 20, squash: float = 1.0
    ) -> MeshAsset:
        """A truncated cone standing on its base; ``squash`` < 1 flattens it along y (an oval)."""
        r_bottom, r_top, height = _q(r_bottom), _q(r_top), _q(height)
        name = f"frustum_{r_bottom:g}_{r_top:g}_{height:g}_{squash:g}"

        def build() -> trimesh.Trimesh:
            t = np.linspace(0, 2 * np.pi, sections, endpoint=False)
            ring = np.stack([np.cos(t), np.sin(t) * squash], axis=1)
            bottom = np.concatenate([ring * r_bottom, np.zeros((sections, 1))], axis=1)
            top = np.concatenate([ring * r_top, np.full((sections, 1), height)], axis=1)
            return trimesh.convex.convex_hull(np.concatenate([bottom, top]))

        return self._get(name, build)

    def blob(self, radius: float, height_scale: float = 1.0, subdivisions: int = 1) -> MeshAsset:
        """A faceted ellipsoid (foliage, cushions); origin at its centre."""
        radius = _q(radius)
        name = f"blob_{radius:g}_{height_scale:g}_{subdivisions}"

        def build() -> trimesh.Trimesh:
            sphere = trimesh.creation.icosphere(subdivisions=subdivisions, radius=radius)
            sphere.vertices[:, 2] *= height_scale
            return trimesh.convex.convex_hull(sphere.vertices)

        return self._get(name, build)
