"""DepthMapper against depth rendered analytically from known scenes (MuJoCo's camera convention)."""

from __future__ import annotations

import numpy as np
import pytest

from mjhot.grid import FREE, OCCUPIED, UNKNOWN, OccupancyGrid
from planners.mapping import CameraIntrinsics, DepthMapper, make_map_grid, update_map
from planners.synthetic import boxes_grid, heights_from_grid, office_grid, random_free_points, render_depth

INTR = CameraIntrinsics(96, 96, 60.0)


def _hall(size: tuple[float, float] = (8.0, 6.0)) -> OccupancyGrid:
    data = np.zeros((round(size[1] / 0.05), round(size[0] / 0.05)), dtype=np.int8)
    data[:2, :] = data[-2:, :] = data[:, :2] = data[:, -2:] = OCCUPIED
    return OccupancyGrid(data, (0.0, 0.0), 0.05)


def _render(heights: np.ndarray, grid: OccupancyGrid, pose: tuple[float, float, float, float], far: float = 10.0):
    return render_depth(heights, grid.origin, grid.resolution, pose, INTR.width, INTR.height, INTR.fovy_deg, far)


def test_intrinsics_follow_mujoco_convention() -> None:
    intr = CameraIntrinsics(4, 2, 90.0)
    assert intr.focal == pytest.approx(1.0)  # (H/2) / tan(45 deg)
    ru, rv = intr.ray_offsets()
    np.testing.assert_allclose(ru, [-1.5, -0.5, 0.5, 1.5])  # u = W-1 is the right edge
    np.testing.assert_allclose(rv, [0.5, -0.5])  # v = 0 is the top row
    np.testing.assert_allclose(intr.ray_offsets(2)[0], [-1.5, 0.5])


def test_rendered_depth_is_planar() -> None:
    grid = _hall()
    heights = heights_from_grid(grid)
    depth = _render(heights, grid, (2.0, 3.0, 0.5, 0.0))  # facing +x: the wall face at x = 7.9
    # Every pixel that sees the far wall reads the same planar depth: rows that look level or up but
    # stay under its 2.5 m top at 5.9 m, columns that reach it before a side wall (2.9 m off axis).
    ru, rv = INTR.ray_offsets()
    rows = (rv >= 0) & (0.5 + rv * 5.9 < 2.45)
    cols = np.abs(ru) * 5.9 < 2.85
    np.testing.assert_allclose(depth[np.ix_(rows, cols)], 5.9, atol=0.006)
    over = rv * 5.9 + 0.5 > 2.55
    assert (depth[np.ix_(over, cols)] == 10.0).all()  # over the wall: no return (the far plane)
    np.testing.assert_allclose(depth[-1], 0.5 / -rv[-1], rtol=1e-6)  # the floor: z / -rv


def test_single_frame_wall_free_fan_and_unknown_behind() -> None:
    grid = _hall()
    grid.data[:, 100:102] = OCCUPIED  # a wall across the hall at x = 5.0-5.1
    heights = heights_from_grid(grid)
    pose = (2.0, 3.0, 0.5, 0.0)
    m = make_map_grid((0.0, 0.0), (8.0, 6.0))
    update = DepthMapper(INTR, stride=1).update(m, _render(heights, grid, pose), pose)  # every pixel
    assert update.obstacle_points > 0 and update.newly_explored > 0
    assert (m.data[55:66, 100] == OCCUPIED).all()  # the wall straight ahead (rows around y = 3)
    assert (m.data[58:62, 45:99] == FREE).all()  # free between the camera and the wall
    assert (m.data[:, 103:] == UNKNOWN).all()  # nothing seen behind it
    assert (m.data[:, :38] == UNKNOWN).all()  # nor behind the camera


def test_left_and_right_are_not_swapped() -> None:
    grid = _hall((8.0, 8.0))
    grid.data[40:60, 80:100] = OCCUPIED  # a box at x 4-5, y 2-3: to the right of a camera facing +x
    heights = heights_from_grid(grid)
    pose = (2.0, 4.0, 0.5, 0.0)
    m = make_map_grid((0.0, 0.0), (8.0, 8.0))
    DepthMapper(INTR).update(m, _render(heights, grid, pose), pose)
    occupied = np.argwhere(m.data[:, :150] == OCCUPIED)
    assert occupied.size and (grid.cell_to_world(occupied)[:, 1] < 3.1).all()
    # Facing -x (yaw = pi) the same box is behind: nothing occupied in front (x < 2).
    pose = (2.0, 4.0, 0.5, np.pi)
    m = make_map_grid((0.0, 0.0), (8.0, 8.0))
    DepthMapper(INTR).update(m, _render(heights, grid, pose), pose)
    assert not (m.data[:, 60:] == OCCUPIED).any()


def test_no_return_frees_up_to_max_depth_only() -> None:
    grid = OccupancyGrid(np.zeros((200, 300), dtype=np.int8), (0.0, 0.0), 0.05)  # no walls at all
    heights = heights_from_grid(grid)
    pose = (1.0, 5.0, 0.5, 0.0)
    m = make_map_grid((0.0, 0.0), (15.0, 10.0))
    DepthMapper(INTR, max_depth=6.0).update(m, _render(heights, grid, pose, far=20.0), pose)
    assert not (m.data == OCCUPIED).any()
    assert (m.data[99:101, 30:135] == FREE).all()  # straight ahead to x ~ 6.7 (1 + 6 m minus a cell)
    assert (m.data[:, 145:] == UNKNOWN).all()  # nothing beyond max range


def test_returns_below_the_band_are_floor_and_obstacle_wins() -> None:
    grid = _hall()
    grid.data[50:70, 80:90] = OCCUPIED  # a low slab (3 cm) at x 4-4.5 ...
    heights = heights_from_grid(grid)
    heights[50:70, 80:90] = 0.03
    heights[56:64, 120:124] = 0.5  # ... and a box (50 cm) at x 6-6.2
    pose = (2.0, 3.0, 0.5, 0.0)
    m = make_map_grid((0.0, 0.0), (8.0, 6.0))
    DepthMapper(INTR, obstacle_band=(0.05, 1.0), stride=1).update(m, _render(heights, grid, pose), pose)
    assert not (m.data[50:70, 80:90] == OCCUPIED).any()
    assert (m.data[56:64, 80:90] == FREE).all()
    assert (m.data[57:63, 120] == OCCUPIED).all()  # the box face: inside the free fan, but occupied


def test_360_scans_converge_to_the_scene() -> None:
    rng = np.random.default_rng(0)
    for grid in (boxes_grid(rng, size=(10.0, 7.0), count=10), office_grid(rng, size=(12.0, 9.0), furniture=6)):
        heights = heights_from_grid(grid)
        m = make_map_grid(grid.extent[:2], grid.extent[2:], grid.resolution)
        mapper = DepthMapper(INTR, max_depth=9.0, free_radius=0.2)
        for x, y in random_free_points(grid, rng, 4, clearance=0.5):
            for yaw in np.arange(0.0, 2 * np.pi, np.pi / 6):
                pose = (float(x), float(y), 0.6, float(yaw))
                mapper.update(m, _render(heights, grid, pose, far=9.5), pose)
        observed = m.data != UNKNOWN
        agree = (m.data[observed] == OCCUPIED) == (grid.data[observed] == OCCUPIED)
        assert observed.mean() > 0.3
        assert agree.mean() >= 0.95, agree.mean()
        assert ((m.data == OCCUPIED) & (grid.data != OCCUPIED)).sum() <= 0.01 * observed.sum()


def test_update_invalidates_the_inflation_cache() -> None:
    grid = _hall()
    heights = heights_from_grid(grid)
    m = make_map_grid((0.0, 0.0), (8.0, 6.0))
    stale = m.inflate(0.18)
    pose = (2.0, 3.0, 0.5, 0.0)
    update_map(m, _render(heights, grid, pose), INTR, pose)
    fresh = m.inflate(0.18)
    assert fresh is not stale
    assert (fresh.data == OCCUPIED).sum() > (m.data == OCCUPIED).sum()


def test_bad_inputs_raise() -> None:
    m = make_map_grid((0.0, 0.0), (1.0, 1.0))
    with pytest.raises(ValueError):
        DepthMapper(INTR).update(m, np.ones((10, 10), np.float32), (0.5, 0.5, 0.5, 0.0))
    with pytest.raises(ValueError):
        DepthMapper(INTR, obstacle_band=(1.0, 0.5))
    assert make_map_grid((0.0, 0.0), (1.0, 0.5)).shape == (10, 20)
    assert (make_map_grid((0.0, 0.0), (1.0, 0.5)).data == UNKNOWN).all()


def test_missing_depth_is_neither_obstacle_nor_free() -> None:
    """0.0 (a noisy sensor's missing return) and NaN leave a pixel out: no obstacle at the camera, no free
    space along its ray; the wall the other pixels see is mapped as before."""
    grid = _hall()
    grid.data[:, 100:102] = OCCUPIED
    pose = (2.0, 3.0, 0.5, 0.0)
    frame = _render(heights_from_grid(grid), grid, pose)
    for value in (0.0, np.nan):
        blank = make_map_grid((0.0, 0.0), (8.0, 6.0))
        update = DepthMapper(INTR, stride=1).update(blank, np.full_like(frame, value), pose)
        assert update.obstacle_points == 0 and not (blank.data == OCCUPIED).any()
        assert (blank.data != UNKNOWN).sum() <= 1  # at most the camera's own cell
    holes = np.random.default_rng(0).random(frame.shape) < 0.3
    maps = []
    for value in (0.0, np.nan):
        m = make_map_grid((0.0, 0.0), (8.0, 6.0))
        DepthMapper(INTR, stride=1).update(m, np.where(holes, value, frame).astype(np.float32), pose)
        maps.append(m.data.copy())
    assert np.array_equal(maps[0], maps[1])  # 0 means what NaN means
    near = m.world_to_cell(np.array([[2.0 + dx, 3.0] for dx in np.arange(0.0, 1.0, 0.05)]))
    assert not (maps[0][near[:, 0], near[:, 1]] == OCCUPIED).any()  # nothing at the camera
    assert (maps[0][55:66, 100] == OCCUPIED).sum() >= 8  # the wall is still there


def test_update_sampled_is_update_on_the_sampled_pixels() -> None:
    grid = _hall()
    grid.data[:, 100:102] = OCCUPIED
    heights = heights_from_grid(grid)
    pose = (2.0, 3.0, 0.5, 0.3)
    depth = _render(heights, grid, pose)
    mapper = DepthMapper(INTR, stride=3, free_radius=0.3)
    a, b = make_map_grid((0.0, 0.0), (8.0, 6.0)), make_map_grid((0.0, 0.0), (8.0, 6.0))
    assert mapper.update(a, depth, pose) == mapper.update_sampled(b, depth[::3, ::3], pose)
    np.testing.assert_array_equal(a.data, b.data)
    with pytest.raises(ValueError, match=r"sampled depth must have shape \(32, 32\) \(every 3 pixels\)"):
        mapper.update_sampled(b, depth, pose)
