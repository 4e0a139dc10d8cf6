"""MapSimulator: the map an EgoMap would build, from a ground-truth grid by ray casting. Synthetic scenes at 1 cm
(the geometry, as `sensed_grid` gives it) under a 5 cm map: free space is the field of view within range and
nothing behind a wall; obstacle returns mark the cell the face lies in; with heights the camera sees over low
obstacles but not over ones below the body band; frontiers appear where the fan meets the unknown; the simulated
map agrees with a depth-built one (analytic depth here; a MuJoCo house in the slow test), and a simulator with
a field of view 30 degrees off does not."""

from __future__ import annotations

import math

import numpy as np
import pytest

from mjhot.grid import FREE, OCCUPIED, UNKNOWN, OccupancyGrid
from mjhot.robot import RADIUS, CameraConfig
from planners.egomap import EgoMap
from planners.frontiers import frontier_mask, standable_cells
from planners.mapsim import MapSimulator, sensed_grid, sensed_tops
from planners.synthetic import heights_from_grid, render_depth

FINE = 0.01
POSE = np.array([10.0, 10.0, 0.0])  # the robot; its camera sits 0.13 m ahead, at (10.13, 10.0)
CAM_X = 10.13


def hall(size: float = 20.0) -> OccupancyGrid:
    """An empty 1 cm hall, its outer wall beyond the 8 m range of a camera at its centre."""
    n = round(size / FINE)
    data = np.zeros((n, n), dtype=np.int8)
    data[:5], data[-5:], data[:, :5], data[:, -5:] = OCCUPIED, OCCUPIED, OCCUPIED, OCCUPIED
    return OccupancyGrid(data, (0.0, 0.0), FINE)


def box(grid: OccupancyGrid, x0: float, y0: float, x1: float, y1: float, value: int = OCCUPIED) -> None:
    c0, r0 = round((x0 - grid.origin[0]) / grid.resolution), round((y0 - grid.origin[1]) / grid.resolution)
    c1, r1 = round((x1 - grid.origin[0]) / grid.resolution), round((y1 - grid.origin[1]) / grid.resolution)
    grid.data[r0:r1, c0:c1] = value


def observed(truth: OccupancyGrid, poses, **kwargs) -> MapSimulator:
    sim = MapSimulator(truth, EgoMap(CameraConfig(), size_m=30.0), **kwargs)
    sim.reset((10.0, 10.0))
    for p in poses:
        sim.observe(np.asarray(p, dtype=np.float64))
    return sim


def value(sim: MapSimulator, x: float, y: float) -> int:
    return int(sim.map.require().value_at((x, y)))


def test_free_space_is_the_field_of_view_within_range() -> None:
    """In an empty hall the map's FREE cells are those whose centres lie inside the camera's horizontal field of
    view (the outermost columns' rays) within planar depth max_depth, or in the body's disc; every cell farther
    than 7 cm from that region's edges agrees exactly (the fan's straight edges between columns, 0.7 degrees
    apart, and the rasteriser's rounding account for the rest). Nothing is OCCUPIED."""
    sim = observed(hall(), [POSE])
    grid = sim.map.require()
    xs, ys = grid.cell_centres()
    f = xs[None, :] - CAM_X + 0.0 * ys[:, None]  # forward (planar depth) and lateral offsets of cell centres
    lat = ys[:, None] - 10.0 + 0.0 * xs[None, :]
    ru = sim._ru
    left, right = -float(ru[0]), float(ru[-1])  # the outermost columns: ray = forward + ru * right-vector
    slack = 0.07
    # Signed distances (m) to the fan's three edges (positive inside), and to the body's disc.
    d_left = (f * left - lat) / math.hypot(1.0, left)
    d_right = (f * right + lat) / math.hypot(1.0, right)
    d_range = sim.map.max_depth - f
    inside = np.minimum(np.minimum(d_left, d_right), d_range)
    disc = np.hypot(f, lat) - sim.map.mapper.free_radius
    sure_in = (inside > slack) | (disc < -slack)
    sure_out = (inside < -slack) & (disc > slack)
    free = grid.data == FREE
    assert free[sure_in].all()
    assert not free[sure_out].any()
    assert not (grid.data == OCCUPIED).any()
    assert sure_in.sum() > 20000  # the fan: about 8 m x 16 m at 5 cm
    # A cell just outside the field of view (60 degrees off the axis, 2 m away) and one beyond the range.
    a = math.radians(60.0)
    assert value(sim, CAM_X + 2 * math.cos(a), 10.0 + 2 * math.sin(a)) == UNKNOWN
    assert value(sim, CAM_X + 8.3, 10.0) == UNKNOWN
    assert value(sim, CAM_X + 7.7, 10.0) == FREE
    # Off the axis the range is planar depth: at 40 degrees a cell 9 m away (7 m planar) is still free.
    a = math.radians(40.0)
    assert value(sim, CAM_X + 9 * math.cos(a), 10.0 + 9 * math.sin(a)) == FREE


def test_a_wall_hides_what_is_behind_it_and_its_face_cell_is_occupied() -> None:
    """A 20 cm wall 3 m ahead, 2 m wide, its face 1 cm into a map cell: that cell is OCCUPIED (the cell a depth
    return falls in), the one before it FREE, the wall's far cells and the floor in its shadow UNKNOWN, the
    floor beside the shadow FREE."""
    truth = hall()
    box(truth, 13.02, 9.0, 13.22, 11.0)
    sim = observed(truth, [POSE])
    assert value(sim, 13.025, 10.0) == OCCUPIED  # map cell [13.00, 13.05): the face at 13.02 is in it
    assert value(sim, 12.975, 10.0) == FREE
    assert value(sim, 13.175, 10.0) == UNKNOWN  # inside the wall: never seen
    for x in (13.5, 15.0, 17.0):
        assert value(sim, x, 10.0) == UNKNOWN  # the shadow
        assert value(sim, x, 10.0 + 0.7 * (x - CAM_X)) == FREE  # beside it, inside the field of view
    occupied = sim.map.require().data == OCCUPIED
    assert occupied.sum() >= 38  # the face, 2 m of it, at 5 cm (some cells twice)
    _, cols = np.nonzero(occupied)
    assert set(cols.tolist()) == {int((13.025 - sim.map.require().origin[0]) / 0.05)}  # the face column only


def test_range_and_field_of_view_are_the_cameras() -> None:
    """An obstacle beyond planar depth max_depth is no return (free space reaches the range, nothing OCCUPIED);
    a camera with a 150 degree field of view frees a cell 60 degrees off the axis that the robot's 90 degree
    camera leaves unknown."""
    truth = hall()
    box(truth, CAM_X + 8.2, 9.0, CAM_X + 8.5, 11.0)
    sim = observed(truth, [POSE])
    assert not (sim.map.require().data == OCCUPIED).any()
    a = math.radians(60.0)
    p = (CAM_X + 2 * math.cos(a), 10.0 + 2 * math.sin(a))
    assert value(sim, *p) == UNKNOWN
    wide = observed(hall(), [POSE], camera=CameraConfig(fovy=150.0))
    assert value(wide, *p) == FREE


def test_heights_see_over_low_obstacles_but_not_below_the_band() -> None:
    """A 40 cm box 2 m ahead in front of a tall wall 4 m ahead: the 2D simulator marks the box's face and leaves
    the rest unknown; with heights the camera (0.9 m up) also sees the box's top and the wall behind it, while
    free space still stops at the box (the occlusion cut). A 3 cm slab (below the 5 cm band) is no obstacle:
    free space runs over it."""
    truth = hall()
    box(truth, 12.13, 9.5, 12.63, 10.5)  # the low box
    box(truth, 14.13, 8.0, 14.33, 12.0)  # the wall
    box(truth, 12.33, 8.6, 12.63, 9.2)  # the slab, 2.2 m ahead and to the right
    heights = np.where(truth.data == OCCUPIED, 2.5, 0.0)
    rows = slice(round(9.5 / FINE), round(10.5 / FINE))
    heights[rows, round(12.13 / FINE) : round(12.63 / FINE)] = 0.4
    slab = (slice(round(8.6 / FINE), round(9.2 / FINE)), slice(round(12.33 / FINE), round(12.63 / FINE)))
    heights[slab] = 0.03
    flat = truth.copy()
    flat.data[slab] = 0
    sim_2d = observed(flat, [POSE])
    sim_h = observed(truth, [POSE], heights=heights)
    assert value(sim_2d, 12.15, 10.0) == OCCUPIED and value(sim_h, 12.15, 10.0) == OCCUPIED  # the box's face
    assert value(sim_2d, 12.5, 10.0) == UNKNOWN and value(sim_h, 12.5, 10.0) == OCCUPIED  # its top
    assert value(sim_2d, 14.15, 10.0) == UNKNOWN and value(sim_h, 14.15, 10.0) == OCCUPIED  # the wall behind
    assert value(sim_h, 13.5, 10.0) == UNKNOWN  # the floor between: behind the cut
    assert value(sim_h, 13.5, 11.0) == FREE  # beside the box, up to the wall
    for sim in (sim_2d, sim_h):  # the slab: free over and beyond it
        assert value(sim, 12.475, 8.925) == FREE and value(sim, 13.5, 8.4) == FREE


def test_frontiers_where_the_fan_meets_the_unknown() -> None:
    """`EgoMap.layers` on the simulated map: frontier cells along the range's edge and the wall's shadow, none
    in front of the wall's face (it borders OCCUPIED cells); the layers the map keeps up to date over several
    frames equal the frontier and standable masks computed on the whole map."""
    truth = hall()
    box(truth, 13.02, 9.0, 13.22, 11.0)
    sim = observed(truth, [POSE, (10.0, 10.0, 0.5), (11.0, 9.0, -0.4), (10.5, 10.5, 2.0)])
    frontier, standable = sim.map.layers(RADIUS)
    grid = sim.map.require()
    np.testing.assert_array_equal(frontier, frontier_mask(grid))
    np.testing.assert_array_equal(standable, standable_cells(grid, RADIUS))

    one = observed(truth, [POSE])
    frontier, _ = one.map.layers(RADIUS)
    g = one.map.require()

    def near(x: float, y: float, r: int = 1) -> bool:
        row, col = (int(v) for v in g.world_to_cell((x, y)))
        return bool(frontier[row - r : row + r + 1, col - r : col + r + 1].any())

    assert near(CAM_X + 7.95, 14.5, 2)  # the range's edge, beside the wall's shadow
    assert near(14.0, 10.0 + 1.0 * (14.0 - CAM_X) / (13.02 - CAM_X), 2)  # the shadow's edge
    row, col = (int(v) for v in g.world_to_cell((12.975, 10.0)))
    assert not frontier[row - 10 : row + 11, col].any()  # the cells in front of the face


def test_deterministic_and_reports_what_it_added() -> None:
    truth = hall()
    box(truth, 13.02, 9.0, 13.22, 11.0)
    poses = [POSE, (10.0, 10.0, 1.0), (11.0, 9.5, -0.5)]
    a, b = observed(truth, poses), observed(truth, poses)
    np.testing.assert_array_equal(a.map.require().data, b.map.require().data)
    assert a.map.explored_box == b.map.explored_box
    known = np.argwhere(a.map.require().data != UNKNOWN)
    r0, c0, r1, c1 = a.map.explored_box
    assert (known.min(axis=0) == (r0, c0)).all() and (known.max(axis=0) + 1 == (r1, c1)).all()
    first = a.observe(np.array([10.0, 10.0, 3.0]))
    assert first.newly_explored > 1000 and a.observe(np.array([10.0, 10.0, 3.0])).newly_explored == 0


def test_agrees_with_a_map_built_from_analytic_depth(office) -> None:
    """At the same poses in `planners.synthetic`'s office (2.5 m walls), the simulated map and EgoMap.integrate
    on `render_depth` frames agree on >= 98 % of the cells the depth map calls FREE and OCCUPIED (measured:
    0.989, 0.996); a simulator with a 60 degree camera agrees on less than 80 % (measured: 0.65, 0.63)."""
    cam = CameraConfig()
    depth_map = EgoMap(cam, size_m=40.0)
    sims = {fovy: MapSimulator(office, EgoMap(cam, size_m=40.0), camera=CameraConfig(fovy=fovy)) for fovy in (90, 60)}
    heights = heights_from_grid(office)
    rng = np.random.default_rng(3)
    free = np.argwhere(office.clearance() >= 0.6)
    cells = free[rng.choice(free.shape[0], 3, replace=False)]
    poses = [np.array([*office.cell_to_world(c), rng.uniform(-np.pi, np.pi)]) for c in cells]
    depth_map.reset(tuple(poses[0][:2]))
    for sim in sims.values():
        sim.reset(tuple(poses[0][:2]))
    for pose in poses:
        camera_pose = depth_map.camera_pose(pose)
        depth = render_depth(heights, office.origin, office.resolution, camera_pose, 256, 256, cam.fovy, far=10.0)
        depth_map.integrate(depth, pose)
        for sim in sims.values():
            sim.observe(pose)
    a = depth_map.require().data
    for cls in (FREE, OCCUPIED):
        assert (a == cls).sum() > 200
        assert (sims[90].map.require().data[a == cls] == cls).mean() >= 0.98, cls
        assert (sims[60].map.require().data[a == cls] == cls).mean() < 0.8, cls


def test_sensed_grid_and_tops_of_a_house() -> None:
    """`sensed_grid` is the house at 1 cm: every cell `House.grid` calls occupied holds an occupied fine cell,
    and `sensed_tops` gives a height exactly where `sensed_grid` has an obstacle."""
    from mjhot.house import generate_house

    house = generate_house(3, "small")
    fine, tops = sensed_grid(house), sensed_tops(house)
    assert fine.resolution == pytest.approx(0.01) and fine.origin == house.grid.origin
    np.testing.assert_array_equal(tops > 0, fine.data == OCCUPIED)
    rows, cols = house.grid.shape
    block = np.zeros((rows * 5, cols * 5), dtype=bool)
    r, c = min(rows * 5, fine.shape[0]), min(cols * 5, fine.shape[1])
    block[:r, :c] = fine.data[:r, :c] == OCCUPIED
    any_fine = block.reshape(rows, 5, cols, 5).any(axis=(1, 3))
    occupied = house.grid.data == OCCUPIED
    occupied[-1, :] = occupied[:, -1] = False  # edge cells the fine grid's extent may end inside
    assert any_fine[occupied].all()


@pytest.mark.slow  # renders a small MuJoCo house for ~4 s
def test_agrees_with_htps_depth_map_in_a_small_house() -> None:
    """`planners.mapsim_check` on val house small/0 (40 steps of the frontier explorer): the simulator agrees with
    the EgoMap built from rendered depth on >= 98 % of its FREE cells and >= 95 % of the cells either map knows
    (measured: 0.999 and 0.976); the same simulator with a 60 or 120 degree camera (30 degrees off the robot's)
    fails (measured: free 0.96, known 0.94; known 0.91)."""
    from planners.mapsim_check import agreement, check_house

    result = check_house(0, size="small", steps=40, keep_maps=True)
    maps = result.pop("_maps")
    fig = result["sim"]
    assert fig["free"] >= 0.98 and fig["overall_known"] >= 0.95, fig
    tops = sensed_tops(maps["house"])
    for fovy in (60.0, 120.0):
        wrong = MapSimulator(maps["truth"], EgoMap(CameraConfig()), camera=CameraConfig(fovy=fovy), heights=tops)
        wrong.reset(tuple(maps["poses"][0][:2]))
        for p in maps["poses"]:
            wrong.observe(p)
        bad = agreement(maps["depth"], wrong.map)
        assert not (bad["free"] >= 0.98 and bad["overall_known"] >= 0.95), (fovy, bad)
