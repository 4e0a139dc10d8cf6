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
