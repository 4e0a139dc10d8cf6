"""House -> MJCF: assets, default classes and one world geom per solid, written into a PyMJCF root."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np
from dm_control import mjcf

from mjhot.house.materials import ALL_MATERIALS, TEXTURES
from mjhot.house.solids import (
    GROUP_CEILING,
    GROUP_COLLISION_ONLY,
    GROUP_SOLID,
    GROUP_VISUAL,
    MeshAsset,
    Solid,
)

if TYPE_CHECKING:
    from mjhot.house.house import House

# Contact bits shared with the robot MJCF (xml/robot/diffdrive.xml): the floor is bit 0 (wheels), walls and
# furniture bit 1 (the robot's body).
FLOOR_CONTYPE = 1
OBSTACLE_CONTYPE = 2


def world_settings(root: mjcf.RootElement, extent: float = 10.0) -> None:
    """Integrator, rendering quality and clip planes for a house-sized world.

    MuJoCo scales the near and far planes by the model extent: extent 10 with znear 0.002 / zfar 3 gives
    2 cm and 30 m, so a wall 0.3 m ahead stays visible in a 45 m house (see STACK-NOTES).
    """
    root.compiler.angle = "radian"
    root.option.timestep = 0.01
    root.option.integrator = "implicitfast"
    root.option.cone = "pyramidal"
    root.option.noslip_iterations = 0
    root.statistic.extent = extent
    root.visual.quality.offsamples = 0
    root.visual.quality.numslices = 8
    root.visual.quality.numstacks = 4
    root.visual.quality.numquads = 1
    root.visual.map.znear = 0.002
    root.visual.map.zfar = 3.0
    root.visual.headlight.ambient = (0.45, 0.45, 0.45)
    root.visual.headlight.diffuse = (0.45, 0.45, 0.45)
    root.visual.headlight.specular = (0.05, 0.05, 0.05)
    getattr(root.visual, "global").offwidth = 1024
    getattr(root.visual, "global").offheight = 768


def _add_assets(root: mjcf.RootElement, meshes: list[MeshAsset]) -> None:
    for t in TEXTURES:
        kw = {}
        if t.mark != "none":
            kw.update(mark=t.mark, markrgb=t.markrgb)
        if t.random > 0:
            kw.update(random=t.random)
        root.asset.add(
            "texture",
            name=t.name,
            type="2d",
            builtin=t.builtin,
            rgb1=t.rgb1,
            rgb2=t.rgb2,
            width=t.size,
            height=t.size,
            **kw,
        )
    for m in ALL_MATERIALS:
        kw = {}
        if m.texture is not None:
            kw.update(texture=m.texture, texrepeat=m.texrepeat, texuniform=True)
        if m.emission > 0:
            kw.update(emission=m.emission)
        root.asset.add("material", name=m.name, rgba=m.rgba, specular=m.specular, shininess=m.shininess, **kw)
    for mesh in meshes:
        root.asset.add("mesh", name=mesh.name, vertex=mesh.vertices.ravel(), face=mesh.faces.ravel())


def _add_defaults(root: mjcf.RootElement) -> None:
    house = root.default.add("default", dclass="house")
    solid = house.add("default", dclass="solid")
    solid.geom.set_attributes(
        contype=OBSTACLE_CONTYPE, conaffinity=0, group=GROUP_SOLID, friction=(0.3, 0.005, 0.0001)
    )
    visual = house.add("default", dclass="visual")
    visual.geom.set_attributes(contype=0, conaffinity=0, group=GROUP_VISUAL)
    ceiling = house.add("default", dclass="ceiling")
    ceiling.geom.set_attributes(contype=0, conaffinity=0, group=GROUP_CEILING)


_CLASS_OF_GROUP = {GROUP_SOLID: "solid", GROUP_VISUAL: "visual", GROUP_CEILING: "ceiling"}


def _add_solid(body: mjcf.Element, s: Solid, name: str) -> None:
    kw: dict = {"name": name, "dclass": _CLASS_OF_GROUP[s.group], "material": s.material, "pos": s.pos}
    if not s.collide and s.group == GROUP_SOLID:
        kw.update(contype=0, conaffinity=0)
    if s.yaw:
        kw["quat"] = (round(math.cos(s.yaw / 2), 8), 0.0, 0.0, round(math.sin(s.yaw / 2), 8))
    if s.kind == "mesh":
        assert s.mesh is not None
        body.add("geom", type="mesh", mesh=s.mesh.name, **kw)
    else:
        body.add("geom", type=s.kind, size=s.size, **kw)


def build_house_mjcf(house: House, root: mjcf.RootElement) -> None:
    """Add the house's assets, classes, geoms, lights and a top camera to ``root``."""
    _add_assets(root, house.meshes)
    _add_defaults(root)
    wb = root.worldbody
    L, W = house.spec.length, house.spec.width
    wb.add(
        "geom",
        name="floor",
        type="plane",
        pos=(L / 2, W / 2, 0.0),
        size=(L / 2 + 1, W / 2 + 1, 1.0),
        contype=FLOOR_CONTYPE,
        conaffinity=0,
        group=GROUP_COLLISION_ONLY,
        friction=(1.0, 0.005, 0.0001),
        rgba=(0.5, 0.5, 0.5, 1.0),
    )
    counts: dict[str, int] = {}
    for s in house.solids:
        label = s.label or s.kind
        counts[label] = counts.get(label, 0) + 1
        _add_solid(wb, s, f"{label}_{counts[label] - 1}")
    # Two soft lights from above, no shadows (they cost ~15x on a CPU renderer); the headlight does the rest.
    wb.add(
        "light",
        name="sun",
        directional=True,
        pos=(L / 2, W / 2, 10.0),
        dir=(0.3, 0.2, -1.0),
        diffuse=(0.35, 0.35, 0.33),
        specular=(0.05, 0.05, 0.05),
        castshadow=False,
    )
    wb.add(
        "light",
        name="fill",
        directional=True,
        pos=(L / 2, W / 2, 10.0),
        dir=(-0.3, -0.2, -1.0),
        diffuse=(0.2, 0.2, 0.22),
        specular=(0, 0, 0),
        castshadow=False,
    )
    fovy = 60.0
    height = 0.5 * max(L, W * 4 / 3) / math.tan(math.radians(fovy) / 2) + 3.0
    wb.add("camera", name="top", pos=(L / 2, W / 2, height), quat=(1, 0, 0, 0), fovy=fovy)


def house_xml(house: House) -> str:
    """Stand-alone MJCF of the house (no robot), loadable by `mujoco.MjModel.from_xml_string`."""
    root = mjcf.RootElement(model=f"house_{house.spec.size}_{house.spec.seed}")
    world_settings(root)
    build_house_mjcf(house, root)
    return root.to_xml_string(precision=6, zero_threshold=1e-9)


def mesh_vertex_count(house: House) -> int:
    return int(sum(np.asarray(m.vertices).shape[0] for m in house.meshes))
