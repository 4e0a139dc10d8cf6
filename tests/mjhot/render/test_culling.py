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
    # Open-plan openings first: wide ones are seen round the back of the camera from close by.
    doors.sort(key=lambda d: (not d.open_plan, rng.uniform()))
    for d in doors[:n_doors]:
        cx, cy = d.center
        wall = 0.0 if d.axis == "x" else math.pi / 2
        for off in (-0.6, -0.35, -0.15, 0.0, 0.15, 0.35, 0.6):
            for turn in (rng.uniform(-math.pi, math.pi), wall + 0.3, wall - 0.6, wall + math.pi - 0.3):
                x, y = (cx, cy + off) if d.axis == "x" else (cx + off, cy)
                # Place the base so the camera, 0.13 m ahead of it, is at the point.
                bx, by = x - 0.13 * math.cos(turn), y - 0.13 * math.sin(turn)
                if house.is_reachable(np.array([bx, by])):
                    out.append((bx, by, turn))
    return out


@pytest.mark.parametrize("size,seed", [pytest.param("large", 3, marks=pytest.mark.slow), ("medium", 5)])
def test_the_culled_frame_equals_the_full_one(size, seed):
    env = make_roam_env(seed, size, camera=CameraConfig(width=96, height=96))
    env.reset()
    task, physics = env.task, env.physics
    camera, culling = task.robot.camera, task.robot.camera.culling
    assert culling is not None
    rng = np.random.default_rng(seed)
    shares = []
    for x, y, yaw in _poses(task.house, rng, 20, 6):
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
    physics, camera = env.physics, env.task.robot.camera
    model = physics.model.ptr
    before = model.geom_group.copy()
    hide = camera.culling.hidden(model, physics.data.ptr, camera._camera.fixedcamid, 90.0, 1.0)
    assert len(hide) > 0  # something was culled, so there was something to put back
    camera.render(physics)
    assert np.array_equal(model.geom_group, before)

    def fails():
        assert (model.geom_group[hide] != before[hide]).all()  # hidden while rendering
        raise RuntimeError("render failed")

    with pytest.raises(RuntimeError, match="render failed"):
        camera.culling.render_culled(model, hide, fails)
    assert np.array_equal(model.geom_group, before)  # and back after a failing render too
    env.close()


def test_every_geom_of_the_rooms_out_of_view_is_hidden():
    """The bearing test runs only on the geoms of rooms in view: the rest are hidden without it."""
    env = make_roam_env(5, "medium", camera=CameraConfig(width=64, height=64))
    env.reset()
    task, physics = env.task, env.physics
    camera, culling = task.robot.camera, task.robot.camera.culling
    model, data = physics.model.ptr, physics.data.ptr
    rng = np.random.default_rng(1)
    out_of_view_rooms = 0
    for x, y, yaw in _poses(task.house, rng, 15, 3):
        task.robot.place(physics, x, y, yaw)
        hidden = set(culling.hidden(model, data, camera._camera.fixedcamid, 90.0, 1.0).tolist())
        seen = sorted(culling.last_visible)
        elsewhere = culling._geoms[~culling._touches[:, seen].any(axis=1)]
        out_of_view_rooms += len(elsewhere) > 0
        assert set(elsewhere.tolist()) <= hidden, f"a geom of a room out of view drawn at ({x:.2f}, {y:.2f})"
    assert out_of_view_rooms > 10  # the poses left rooms out of view
    env.close()
