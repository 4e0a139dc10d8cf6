import numpy as np
import pytest
from dm_control.mujoco import wrapper

from mjhot.env import make_roam_env
from mjhot.render.camera import CAMERA_GEOM_GROUPS, RGBDCamera
from mjhot.robot import CameraConfig


@pytest.fixture(scope="module")
def env():
    e = make_roam_env(1, "medium", camera=CameraConfig(width=128, height=96), max_steps=100)
    e.reset()
    yield e
    e.close()


def test_one_pass_matches_two_dm_control_renders(env):
    physics = env.physics
    cam = env.task.robot.camera
    frame = cam.render(physics)
    option = wrapper.MjvOption()
    option.geomgroup[:] = CAMERA_GEOM_GROUPS  # dm_control's default hides group 3, the ceiling
    stock_rgb = physics.render(96, 128, camera_id=cam.camera_name, scene_option=option)
    stock_depth = physics.render(96, 128, camera_id=cam.camera_name, depth=True, scene_option=option)
    assert frame.rgb.shape == (96, 128, 3) and frame.rgb.dtype == np.uint8
    assert np.mean(frame.rgb != stock_rgb) < 0.01
    assert frame.depth.dtype == np.float32
    close = np.isclose(frame.depth, np.minimum(stock_depth, frame.depth.max()), rtol=1e-3, atol=2e-3)
    assert close.mean() > 0.99


def test_depth_is_metres_along_the_optical_axis(env):
    """A wall straight ahead reads its perpendicular distance across the whole image row."""
    task, physics = env.task, env.physics
    house = task.house
    grid = house.grid
    # Face +x from a reachable cell that has a wall 1-3 m ahead on a straight line.
    xs, ys = grid.cell_centres()
    for r, c in np.argwhere(house.reachable)[::97]:
        x, y = xs[c], ys[r]
        ahead = grid.value_at(np.stack([x + np.arange(0.2, 3.0, 0.05), np.full(56, y)], axis=1))
        hits = np.nonzero(ahead == 1)[0]
        if len(hits) and 1.0 < 0.2 + 0.05 * hits[0] < 2.5:
            break
    task.robot.place(physics, x, y, 0.0)
    depth = task.robot.camera.render(physics).depth
    cam_x = physics.named.data.cam_xpos["robot/head_camera"][0]
    centre = float(depth[48, 64])
    wall_face = x + 0.2 + 0.05 * hits[0]
    assert abs((cam_x + centre) - wall_face) < 0.06, (cam_x + centre, wall_face)


def test_frames_render_once_per_state(env):
    cam = env.task.robot.camera
    before = cam.renders
    ts = env.step(1)
    assert cam.renders == before + 1  # rgb and depth observables share one pass
    assert ts.observation["robot/rgb"] is not None and ts.observation["robot/depth"].shape == (96, 128)
    cam.render(env.physics)
    assert cam.renders == before + 1


@pytest.mark.parametrize("width, height", [(0, 64), (64, -1), (2.5, 64)])
def test_bad_camera_size(width, height):
    with pytest.raises(ValueError, match="positive integer"):
        RGBDCamera("robot/head_camera", width, height)


def test_unknown_camera_name_lists_the_cameras(env):
    cam = RGBDCamera("nope", 32, 32)
    with pytest.raises(ValueError, match=r"no camera named 'nope'.*head_camera"):
        cam.render(env.physics)


def test_segmentation_names_the_props_in_view_culled_or_not():
    """A target placed 1.5 m ahead fills the segmentation's centre with its geom id; culling changes nothing,
    and the frame cache still serves the same RGB-D afterwards."""
    import math

    from mjhot.env import make_longhot_env
    from mjhot.episodes.dataset import load_dataset

    ep = load_dataset("val_mini").episodes[0]
    env = make_longhot_env(episodes=[ep])
    try:
        env.reset()
        task, physics = env.task, env.physics
        ids = task.prop_geom_ids(physics)
        assert len(set(ids.tolist())) == ep.k + 2
        x, y, _ = task.robot.true_pose(physics)
        for yaw in np.linspace(0, 2 * math.pi, 24, endpoint=False):  # a heading with 2 m of floor ahead
            ahead = [(x + r * math.cos(yaw), y + r * math.sin(yaw)) for r in np.linspace(0.3, 2.0, 12)]
            if all(bool(task.house.is_reachable(np.asarray(p))) for p in ahead):
                break
        task.robot.place(physics, x, y, float(yaw))
        physics.forward()
        cam = task.robot.camera
        before = cam.render(physics).rgb.copy()
        task.scene.targets[0].move_to(physics, x + 1.5 * math.cos(yaw), y + 1.5 * math.sin(yaw))
        physics.forward()
        seg = cam.segment(physics)
        h, w = seg.shape
        assert seg[3 * h // 4, w // 2] == ids[0] and (seg == ids[0]).sum() > 500  # the lower half: it is 0.5 m tall
        where = task.prop_positions(physics)
        assert np.allclose(where[0, :2], (x + 1.5 * math.cos(yaw), y + 1.5 * math.sin(yaw)))
        culling, cam.culling = cam.culling, None
        try:
            assert np.array_equal(cam.segment(physics), seg)
        finally:
            cam.culling = culling
        assert not np.array_equal(cam.render(physics).rgb, before)  # the target is in the frame now
    finally:
        env.close()


def test_a_prop_said_to_be_out_of_view_has_no_pixel():
    """`could_show` is a bound: over poses all round a house, every prop with a segmentation pixel is one it
    says may show, and it rules out most (pose, prop) pairs, so the labels' segmentation pass can be skipped."""
    import math

    from mjhot.env import make_longhot_env
    from mjhot.episodes.dataset import load_dataset
    from mjhot.tasks.scene import object_shape

    ep = load_dataset("val_mini").episodes[0]
    env = make_longhot_env(episodes=[ep])
    try:
        env.reset()
        task, physics = env.task, env.physics
        cam, ids, k = task.robot.camera, task.prop_geom_ids(physics), ep.k
        bounds = np.array([math.hypot(*object_shape(i, k)) for i in range(k + 2)])
        rng = np.random.default_rng(0)
        said, shown = [], []
        for _ in range(40):
            x, y = task.house.sample_reachable(rng)[0]
            task.robot.place(physics, float(x), float(y), float(rng.uniform(-math.pi, math.pi)))
            physics.forward()
            seg = cam.segment(physics)
            said.append(cam.could_show(physics, task.prop_positions(physics), bounds))
            shown.append(np.array([(seg == g).any() for g in ids]))
        said, shown = np.array(said), np.array(shown)
        assert shown.any() and not (shown & ~said).any()
        assert (~said).mean() > 0.5
    finally:
        env.close()
