"""Room culling: the culled frame equals the full one, and most of a large house is not sent to the renderer."""

import math

import numpy as np
import pytest

from mjhot.env import make_roam_env
from mjhot.robot import CameraConfig


def _poses(house, rng, n_random: int, n_doors: int):
    """Random reachable poses, and poses in and around doorways facing along and across them."""
    rows, cols = np.nonzero(house.reachable)
    out = []
    for i in rng.choice(len(rows), n_random, replace=False):
        x, y = house.grid.cell_to_world((rows[i], cols[i]))
        out.append((x, y, rng.uniform(-math.pi, math.pi)))
    doors = list(house.plan.doors)
    for d in (doors[i] for i in rng.choice(len(doors), min(n_doors, len(doors)), replace=False)):
        cx, cy = d.center
        for off in (-0.6, 0.0, 0.6):
            x, y = (cx, cy + off) if d.axis == "x" else (cx + off, cy)
            if house.is_reachable(np.array([x, y])):
                out.append((x, y, rng.uniform(-math.pi, math.pi)))
    return out


@pytest.mark.parametrize("size,seed", [("large", 3), ("medium", 5)])
def test_the_culled_frame_equals_the_full_one(size, seed):
    env = make_roam_env(seed, size, camera=CameraConfig(width=96, height=96))
    env.reset()
    task, physics = env.task, env.physics
    camera, culling = task.robot.camera, task.robot.camera.culling
    assert culling is not None
    rng = np.random.default_rng(seed)
    shares = []
    for x, y, yaw in _poses(task.house, rng, 25, 8):
        task.robot.place(physics, x, y, yaw)
        culled = camera.render(physics)
        n_hidden = len(culling.hidden(physics.model.ptr, physics.data.ptr, camera._camera.fixedcamid, 90.0, 1.0))
        shares.append(n_hidden / physics.model.ngeom)
        camera.culling = None
        full = camera.render(physics)
        camera.culling = culling
        assert np.array_equal(culled.rgb, full.rgb), f"rgb differs at ({x:.2f}, {y:.2f}, {yaw:.2f})"
        assert np.array_equal(culled.depth, full.depth), f"depth differs at ({x:.2f}, {y:.2f}, {yaw:.2f})"
    # The point of it: in a large house most geoms stay out of the scene.
    assert np.median(shares) > (0.6 if size == "large" else 0.3), f"median hidden share {np.median(shares):.2f}"
    env.close()


def test_geom_groups_are_restored_after_a_culled_render():
    env = make_roam_env(3, "large", camera=CameraConfig(width=64, height=64))
    env.reset()
    before = env.physics.model.geom_group.copy()
    env.task.robot.camera.render(env.physics)
    assert np.array_equal(env.physics.model.geom_group, before)
    env.close()
