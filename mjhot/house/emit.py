"""House -> MJCF text: assets, default classes and one world geom per solid.

Written as text rather than through PyMJCF, which costs ~0.2 ms an element (0.35 s for a large house);
the composer arena parses this text once.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from mjhot.house.appearance import FLAT, Look, house_look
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


def _f(v: float) -> str:
    """Deterministic, exact-to-the-micrometre number formatting (the MJCF text is hashed by tests)."""
    text = f"{float(v):.6f}".rstrip("0").rstrip(".")
    return "0" if text in ("-0", "") else text


def _v(values) -> str:
    return " ".join(_f(x) for x in values)


def _attrs(**kw: object) -> str:
    parts = []
    for key, value in kw.items():
        if value is None:
            continue
        if isinstance(value, bool):
            text = "true" if value else "false"
        elif isinstance(value, (int, float, np.integer, np.floating)):
            text = _f(value) if isinstance(value, (float, np.floating)) else str(value)
        elif isinstance(value, str):
            text = value
        else:
            text = _v(value)
        parts.append(f'{key.rstrip("_")}="{text}"')
    return " ".join(parts)


def world_settings_xml(center: tuple[float, float, float] = (0.0, 0.0, 0.0), extent: float = 10.0) -> str:
    """Integrator, rendering quality and clip planes for a house-sized world.

    MuJoCo scales the near and far planes by the model extent: extent 10 with znear 0.002 / zfar 3 gives
    2 cm and 30 m, so a wall 0.3 m ahead stays visible in a 45 m house.

    The sleep flag is on for what comes with it: MuJoCo poses the static geoms (the world body's, every
    wall and piece of furniture) once instead of in every substep's kinematics, which in a large house cost
    more than the rest of the substep's kinematics together. Nothing here can fall asleep: the robot's tree
    never sleeps (it is actuated, and its MJCF says so), the props are mocap bodies, which count as awake,
    and there is no other moving body. So every substep, contact and frame is the same as without the flag
    (tests/mjhot/house/test_emit.py).
    """
    return "\n".join(
        [
            '  <compiler angle="radian" autolimits="true"/>',
            '  <option timestep="0.01" integrator="implicitfast" cone="pyramidal" noslip_iterations="0">',
            '    <flag sleep="enable"/>',
            "  </option>",
            f'  <statistic extent="{_f(extent)}" center="{_v(center)}"/>',
            "  <visual>",
            '    <global offwidth="1024" offheight="768"/>',
            '    <quality offsamples="0" numslices="8" numstacks="4" numquads="1"/>',
            '    <map znear="0.002" zfar="3"/>',
            '    <headlight ambient="0.45 0.45 0.45" diffuse="0.45 0.45 0.45" specular="0.05 0.05 0.05"/>',
            "  </visual>",
        ]
    )


def _assets_xml(meshes: list[MeshAsset], look: Look) -> list[str]:
    out = ["  <asset>"]
    for t in look.textures:
        extra = {}
        if t.mark != "none":
            extra.update(mark=t.mark, markrgb=t.markrgb)
        if t.random > 0:
            extra.update(random=t.random)
        attrs = _attrs(
            name=t.name,
            type="2d",
            builtin=t.builtin,
            rgb1=t.rgb1,
            rgb2=t.rgb2,
            width=t.size,
            height=t.size,
            **extra,
        )
        out.append(f"    <texture {attrs}/>")
    for m in look.materials:
        extra = {}
        if m.texture is not None:
            extra.update(texture=m.texture, texrepeat=m.texrepeat, texuniform=True)
        if m.emission > 0:
            extra.update(emission=m.emission)
        attrs = _attrs(name=m.name, rgba=m.rgba, specular=m.specular, shininess=m.shininess, **extra)
        out.append(f"    <material {attrs}/>")
    for mesh in meshes:
        out.append(f"    <mesh {_attrs(name=mesh.name, vertex=mesh.vertices.ravel(), face=mesh.faces.ravel())}/>")
    out.append("  </asset>")
    return out


def _defaults_xml() -> list[str]:
    return [
        "  <default>",
        '    <default class="house">',
        '      <default class="solid">',
        f'        <geom contype="{OBSTACLE_CONTYPE}" conaffinity="0" group="{GROUP_SOLID}"'
        ' friction="0.3 0.005 0.0001"/>',
        "      </default>",
        '      <default class="visual">',
        f'        <geom contype="0" conaffinity="0" group="{GROUP_VISUAL}"/>',
        "      </default>",
        '      <default class="ceiling">',
        f'        <geom contype="0" conaffinity="0" group="{GROUP_CEILING}"/>',
        "      </default>",
        "    </default>",
        "  </default>",
    ]


_CLASS_OF_GROUP = {GROUP_SOLID: "solid", GROUP_VISUAL: "visual", GROUP_CEILING: "ceiling"}


def _solid_xml(s: Solid, name: str, material: str) -> str:
    kw: dict = {"name": name, "class_": _CLASS_OF_GROUP[s.group]}
    if s.kind == "mesh":
        assert s.mesh is not None
        kw.update(type="mesh", mesh=s.mesh.name)
    else:
        kw.update(type=s.kind, size=s.size)
    kw.update(material=material, pos=s.pos)
    if not s.collide and s.group == GROUP_SOLID:
        kw.update(contype=0, conaffinity=0)
    if s.yaw:
        kw["quat"] = (math.cos(s.yaw / 2), 0.0, 0.0, math.sin(s.yaw / 2))
    return f"    <geom {_attrs(**kw)}/>"


def house_body_xml(house: House, visuals: str = FLAT) -> str:
    """Everything of the house inside <mujoco>: assets, classes, world geoms, lights and a top camera, with
    the look ``visuals`` (`mjhot.house.appearance`)."""
    L, W = house.spec.length, house.spec.width
    look = house_look(house, visuals)
    lines = _assets_xml(house.meshes, look) + _defaults_xml() + ["  <worldbody>"]
    lines.append(
        "    <geom "
        + _attrs(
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
        + "/>"
    )
    counts: dict[str, int] = {}
    for s, material in zip(house.solids, look.solid_materials, strict=True):
        label = s.label or s.kind
        counts[label] = counts.get(label, 0) + 1
        lines.append(_solid_xml(s, f"{label}_{counts[label] - 1}", material))
    # Two soft lights from above, no shadows (they cost ~15x on a CPU renderer); the headlight does the rest.
    lines.append(
        "    <light "
        + _attrs(
            name="sun",
            directional=True,
            pos=(L / 2, W / 2, 10.0),
            dir=(0.3, 0.2, -1.0),
            diffuse=(0.35, 0.35, 0.33),
            specular=(0.05, 0.05, 0.05),
            castshadow=False,
        )
        + "/>"
    )
    lines.append(
        "    <light "
        + _attrs(
            name="fill",
            directional=True,
            pos=(L / 2, W / 2, 10.0),
            dir=(-0.3, -0.2, -1.0),
            diffuse=(0.2, 0.2, 0.22),
            specular=(0, 0, 0),
            castshadow=False,
        )
        + "/>"
    )
    fovy = 60.0
    height = 0.5 * max(L, W * 4 / 3) / math.tan(math.radians(fovy) / 2) + 3.0
    lines.append("    <camera " + _attrs(name="top", pos=(L / 2, W / 2, height), quat=(1, 0, 0, 0), fovy=fovy) + "/>")
    lines.append("  </worldbody>")
    return "\n".join(lines)


def house_xml(house: House, visuals: str = FLAT) -> str:
    """Stand-alone MJCF of the house (no robot), loadable by `mujoco.MjModel.from_xml_string`."""
    name = f"house_{house.spec.size}_{house.spec.seed}"
    center = (house.spec.length / 2, house.spec.width / 2, 1.0)
    return f'<mujoco model="{name}">\n{world_settings_xml(center)}\n{house_body_xml(house, visuals)}\n</mujoco>\n'


def mesh_vertex_count(house: House) -> int:
    return int(sum(np.asarray(m.vertices).shape[0] for m in house.meshes))
