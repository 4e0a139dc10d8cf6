"""EgoMap: an agent's own map from depth and odometry converges to the house's grid; bumps mark cells;
masked pixels (props) leave nothing behind."""

from __future__ import annotations

import numpy as np
import pytest

from mjhot.grid import OCCUPIED, UNKNOWN
from mjhot.house import generate_house
from mjhot.robot import CameraConfig
from mjhot.tasks.pointnav import make_pointnav_env, sample_pointnav_episodes
from planners.egomap import EgoMap


@pytest.fixture(scope="module")
def house():
    return generate_house(1, "medium")


def test_mapping_converges_to_the_ground_truth_grid(house) -> None:
    """Scripted 360-degree scans (12 TURN_LEFTs) at several poses: >= 95% of the cells the map calls FREE or
    OCCUPIED agree with the house's grid. A cell within one cell of a ground-truth free/occupied boundary
    agrees if either value there matches (see EgoMap.observed_agreement): wall faces fall on cell edges,
    and the two rasterisations may round them to either side."""
    eps = sample_pointnav_episodes(house, 5, seed=7)
    env = make_pointnav_env(house, eps)
    emap = EgoMap(CameraConfig())
    try:
        for i, ep in enumerate(eps):
            env.task.set_next_episode(ep)
            ts = env.reset()
            if i == 0:
                emap.reset(tuple(ts.observation["robot/pose"][:2]))
            emap.integrate(ts.observation["robot/depth"], ts.observation["robot/pose"])
            for _ in range(12):
                ts = env.step(1)
                emap.integrate(ts.observation["robot/depth"], ts.observation["robot/pose"])
    finally:
        env.close()
    # The map's cells line up with the house grid's (both origins on the 5 cm lattice).
    offset = (np.asarray(emap.grid.origin) - np.asarray(house.grid.origin)) / house.grid.resolution
    np.testing.assert_allclose(offset, np.round(offset), atol=1e-6)
    agreement = emap.observed_agreement(house.grid)
    assert agreement["observed_cells"] > 20000  # a good part of the house was seen
    assert agreement["agreement"] >= 0.95, agreement
    assert agreement["occupied_agreement"] >= 0.95, agreement
    assert agreement["off_truth_cells"] == 0
    strict = emap.observed_agreement(house.grid, lenient_boundary=False)
    assert strict["free_agreement"] >= 0.98, strict


def test_bump_marks_cells_ahead() -> None:
    emap = EgoMap(CameraConfig(32, 32), size_m=10.0)
    emap.reset((0.0, 0.0))
    n = emap.mark_bump(np.array([0.0, 0.0, 0.0]))
    assert n > 0
    assert emap.grid.value_at((0.25, 0.0)) == 1  # OCCUPIED just ahead
    assert emap.grid.value_at((-0.25, 0.0)) == -1  # nothing behind


def test_masked_pixels_leave_nothing_on_the_map() -> None:
    """A wall 2 m ahead fills the frame; with every pixel masked it leaves no obstacle (only the robot's own
    footprint is freed) and nothing beyond the body is explored."""
    cam = CameraConfig(32, 32)
    depth = np.full((32, 32), 2.0, np.float32)
    seen, masked = EgoMap(cam, size_m=10.0), EgoMap(cam, size_m=10.0)
    for m in (seen, masked):
        m.reset((0.0, 0.0))
    seen.integrate(depth, np.zeros(3))
    masked.integrate(depth, np.zeros(3), ignore=np.ones((32, 32), bool))
    assert (seen.grid.data == OCCUPIED).any() and seen.explored_box is not None
    assert not (masked.grid.data == OCCUPIED).any()
    free_seen, free_masked = (int((m.grid.data != UNKNOWN).sum()) for m in (seen, masked))
    assert 0 < free_masked < free_seen / 10


def test_missing_depth_leaves_what_masked_pixels_leave() -> None:
    """Depth 0.0 (missing, from a noisy sensor) and NaN are no return: the map is the one every pixel masked
    gives, no obstacle at the camera."""
    cam = CameraConfig(32, 32)
    depth = np.full((32, 32), 2.0, np.float32)
    masked = EgoMap(cam, size_m=10.0)
    masked.reset((0.0, 0.0))
    masked.integrate(depth, np.zeros(3), ignore=np.ones((32, 32), bool))
    for value in (0.0, np.nan):
        missing = EgoMap(cam, size_m=10.0)
        missing.reset((0.0, 0.0))
        missing.integrate(np.full((32, 32), value, np.float32), np.zeros(3))
        assert np.array_equal(missing.grid.data, masked.grid.data)
        assert not (missing.grid.data == OCCUPIED).any()


def test_boxes_and_windows_share_cells() -> None:
    emap = EgoMap(CameraConfig(32, 32), size_m=10.0)
    emap.reset((0.0, 0.0))
    box = emap.box_around(np.array([[0.0, 0.0], [1.0, 0.5]]), 0.5)
    view = emap.window(box)
    assert view.shape == (box[2] - box[0], box[3] - box[1])
    view.data[:] = OCCUPIED
    assert emap.grid.value_at((0.5, 0.25)) == OCCUPIED  # a view, not a copy
    whole = emap.box_around(np.array([[0.0, 0.0]]), 100.0)
    assert whole == (0, 0, *emap.grid.shape)  # clipped to the map
    with pytest.raises(RuntimeError, match="reset"):
        EgoMap().window((0, 0, 1, 1))


def test_path_blocked_sees_a_new_obstacle_ahead_only() -> None:
    from planners.path import Path

    emap = EgoMap(CameraConfig(32, 32), size_m=10.0)
    emap.reset((0.0, 0.0))
    path = Path(np.array([[0.0, 0.0], [4.0, 0.0]]), "test")
    assert not emap.path_blocked(path, np.zeros(3), 0.2)
    r, c = emap.grid.world_to_cell(np.array([2.0, 0.1]))
    emap.grid.data[r, c] = OCCUPIED  # 10 cm off the path, inside its 0.2 m clearance
    emap.grid.invalidate()
    assert emap.path_blocked(path, np.zeros(3), 0.2)
    assert not emap.path_blocked(path, np.zeros(3), 0.05)  # clear of a narrower body
    assert not emap.path_blocked(path, np.zeros(3), 0.2, points_ahead=20)  # 1 m ahead: not there yet
    assert not emap.path_blocked(path, np.array([3.0, 0.0, 0.0]), 0.2)  # already past it


@pytest.fixture(scope="module")
def walk(house):
    """RGB-D frames (128 x 128) of scripted scans and moves from two starts in the medium house, with a
    mask of pixels to leave out (a stand-in for props) on every third frame."""
    camera = CameraConfig(128, 128)
    eps = sample_pointnav_episodes(house, 2, seed=3)
    env = make_pointnav_env(house, eps, camera=camera)
    rng = np.random.default_rng(5)
    frames = []
    try:
        for ep in eps:
            env.task.set_next_episode(ep)
            ts = env.reset()
            for action in [1] * 6 + [0] * 4 + [2] * 3 + [0] * 4:
                obs = ts.observation
                ignore = rng.random((128, 128)) < 0.1 if len(frames) % 3 == 0 else None
                frames.append((np.array(obs["robot/depth"]), np.array(obs["robot/pose"]), ignore))
                ts = env.step(action)
    finally:
        env.close()
    return camera, frames


def _reference_integrate(emap: EgoMap, depth: np.ndarray, pose: np.ndarray, ignore: np.ndarray | None) -> None:
    """EgoMap.integrate as first written: the occlusion cut on the whole frame, then DepthMapper.update on it."""
    import math

    cam = emap.camera_pose(pose)
    view, box = emap.window_around(np.array([cam[:2]]), emap.max_depth + 2 * emap.resolution)
    d = np.array(depth, dtype=np.float64)
    if ignore is not None and ignore.any():
        d[ignore] = np.nan
    z = cam[2] + emap._rv[:, None] * d
    lo, hi = emap.obstacle_band
    with np.errstate(invalid="ignore"):
        hit = np.isfinite(d) & (d > emap.mapper.min_depth) & (d < emap.max_depth) & (z >= lo) & (z <= hi)
    masked = d
    if hit.any():
        t = d * emap._scale[None, :]
        nearest = np.where(hit, t, np.inf).min(axis=0)
        with np.errstate(invalid="ignore"):
            masked = np.where(t > nearest[None, :] + 1e-6, np.nan, d)
    emap.mapper.update(view, masked, cam)
    k = emap.stride
    ds, hs = d[::k, ::k], hit[::k, ::k]
    if hs.any():
        x, y, _, yaw = cam
        dm, ru = ds[hs], np.broadcast_to(emap._ru[::k][None, :], ds.shape)[hs]
        c, s = math.cos(yaw), math.sin(yaw)
        rc = view.world_to_cell(np.stack([x + dm * (c + ru * s), y + dm * (s - ru * c)], axis=-1))
        rc = rc[view.in_bounds(rc)]
        view.data[rc[:, 0], rc[:, 1]] = OCCUPIED
    emap._grow_box(view, box)


def test_integrate_reads_only_the_pixels_the_mapper_samples(walk) -> None:
    """The occlusion cut on the sampled columns gives, cell for cell, the map the whole-frame cut gave."""
    camera, frames = walk
    fast, ref = EgoMap(camera, size_m=30.0), EgoMap(camera, size_m=30.0)
    start = tuple(frames[0][1][:2])
    fast.reset(start)
    ref.reset(start)
    for depth, pose, ignore in frames:
        fast.integrate(depth, pose, ignore=ignore)
        _reference_integrate(ref, depth, pose, ignore)
        np.testing.assert_array_equal(fast.grid.data, ref.grid.data)
        assert fast.explored_box == ref.explored_box
    assert (fast.grid.data == OCCUPIED).sum() > 500 and (fast.grid.data != UNKNOWN).sum() > 10000


@pytest.mark.parametrize("first_asked", [0, 7])
def test_layers_equal_the_whole_map_computation(walk, first_asked: int) -> None:
    """EgoMap.layers, refreshed only where frames and bumps wrote (and first asked for after several frames),
    equals frontier_mask and standable_cells on the whole map after every frame."""
    from planners.frontiers import frontier_mask, standable_cells

    camera, frames = walk
    emap = EgoMap(camera, size_m=30.0)
    emap.reset(tuple(frames[0][1][:2]))
    for i, (depth, pose, ignore) in enumerate(frames):
        emap.integrate(depth, pose, ignore=ignore)
        if i % 5 == 4:
            emap.mark_bump(pose)
        if i < first_asked:
            continue
        for radius in (0.18, 0.3):
            frontier, standable = emap.layers(radius)
            np.testing.assert_array_equal(frontier, frontier_mask(emap.grid))
            np.testing.assert_array_equal(standable, standable_cells(emap.grid, radius))
    assert frontier.any() and standable.any()


def test_cells_written_directly_reach_the_layers_once_invalidated() -> None:
    from planners.frontiers import frontier_mask, standable_cells

    emap = EgoMap(CameraConfig(32, 32), size_m=10.0)
    emap.reset((0.0, 0.0))
    emap.layers(0.2)
    emap.grid.data[90:110, 90:130] = 0  # FREE: a room written by hand, not seen
    assert not emap.layers(0.2)[0].any()  # untracked until the map hears of it
    emap.invalidate((90, 90, 110, 130))
    frontier, standable = emap.layers(0.2)
    np.testing.assert_array_equal(frontier, frontier_mask(emap.grid))
    np.testing.assert_array_equal(standable, standable_cells(emap.grid, 0.2))
    assert frontier.sum() > 50
    emap.grid.data[100, 100:120] = OCCUPIED
    emap.invalidate()
    np.testing.assert_array_equal(emap.layers(0.2)[1], standable_cells(emap.grid, 0.2))
