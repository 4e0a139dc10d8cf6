import numpy as np
import pytest

from mjhot.grid import FREE, OCCUPIED, UNKNOWN, OccupancyGrid


def test_world_cell_round_trip():
    g = OccupancyGrid.covering((-1.0, 2.0), (4.0, 5.0), 0.05)
    assert g.shape == (60, 100)
    rng = np.random.default_rng(0)
    rc = np.stack([rng.integers(0, 60, 500), rng.integers(0, 100, 500)], axis=1)
    assert np.array_equal(g.world_to_cell(g.cell_to_world(rc)), rc)
    assert tuple(g.world_to_cell((-1.0 + 0.001, 2.0 + 0.001))) == (0, 0)
    assert tuple(g.world_to_cell((-1.0 - 0.001, 2.0))) == (0, -1)
    assert not g.in_bounds(np.array([0, -1]))


def test_value_at_reads_outside_value_off_grid():
    g = OccupancyGrid.empty((0.0, 0.0), (10, 10), 0.1, FREE)
    g.data[5, 5] = OCCUPIED
    assert g.value_at((0.55, 0.55)) == OCCUPIED
    assert g.value_at((-5.0, 0.0), outside=UNKNOWN) == UNKNOWN
    pts = np.array([[[0.05, 0.05], [0.55, 0.55]], [[9.0, 9.0], [0.15, 0.05]]])
    assert g.value_at(pts).tolist() == [[FREE, OCCUPIED], [OCCUPIED, FREE]]


def test_inflate_marks_cells_within_radius_and_caches():
    g = OccupancyGrid.empty((0.0, 0.0), (41, 41), 0.05, FREE)
    g.data[20, 20] = OCCUPIED
    inf = g.inflate(0.18)
    assert inf is g.inflate(0.18)
    xs, ys = g.cell_centres()
    d = np.hypot(xs[None, :] - xs[20], ys[:, None] - ys[20])
    assert np.array_equal(inf.occupied, d < 0.18)
    assert g.occupied.sum() == 1  # the original is untouched


def test_inflate_keeps_unknown_and_rejects_negative_radius():
    g = OccupancyGrid.empty((0.0, 0.0), (5, 5), 1.0, UNKNOWN)
    assert g.inflate(0.5).unknown.all()
    with pytest.raises(ValueError, match="inflation radius"):
        g.inflate(-1.0)


def test_components_and_copy_independence():
    g = OccupancyGrid.empty((0.0, 0.0), (10, 10), 0.1, FREE)
    g.data[:, 5] = OCCUPIED
    n, labels = g.components()
    assert n == 2 and labels[0, 0] != labels[0, 9]
    c = g.copy()
    c.data[:] = FREE
    assert g.occupied.sum() == 10


def test_crop_egocentric_puts_the_heading_up():
    g = OccupancyGrid.empty((-5.0, -5.0), (100, 100), 0.1, FREE)
    g.data[g.world_to_cell((2.0, 0.0))[0], g.world_to_cell((2.0, 0.0))[1]] = OCCUPIED  # 2 m along +x
    crop = g.crop_egocentric((0.0, 0.0, 0.0), size_m=10.0, cells=100)
    r, c = np.argwhere(crop == OCCUPIED)[0]
    assert r < 50 and abs(c - 49.5) <= 1  # ahead = up
    crop = g.crop_egocentric((0.0, 0.0, np.pi / 2), size_m=10.0, cells=100)
    r, c = np.argwhere(crop == OCCUPIED)[0]
    assert c > 50 and abs(r - 49.5) <= 1  # facing +y, +x lies to the right


@pytest.mark.parametrize(
    "kwargs, message",
    [
        (dict(data=np.zeros((0, 3), np.int8), origin=(0, 0), resolution=0.1), "non-empty 2D"),
        (dict(data=np.zeros((3, 3), np.float32), origin=(0, 0), resolution=0.1), "integer array"),
        (dict(data=np.zeros((3, 3), np.int8), origin=(0, 0), resolution=0.0), "resolution must be > 0"),
    ],
)
def test_bad_grids_are_rejected(kwargs, message):
    with pytest.raises(ValueError, match=message):
        OccupancyGrid(**kwargs)


def test_one_point_converts_as_a_batch_of_points_does() -> None:
    """world_to_cell and cell_to_world take a scalar path for a single point: the same values as the array path
    (which a batch of one row takes), off the grid, at cell edges, and for NaN and huge coordinates too."""
    g = OccupancyGrid.empty((-50.05, -49.95), (2000, 2000), 0.05, UNKNOWN)
    rng = np.random.default_rng(3)
    edges = [[-50.05 + 0.05 * 7, 1.0], [-0.0, 0.0], [1e30, 2.0], [-1e30, 2.0]]
    with np.errstate(invalid="ignore"):  # NaN and 1e30 have no int64 cell: both paths give numpy's cast
        for xy in [*rng.uniform(-60.0, 60.0, (500, 2)), *np.array([*edges, [np.nan, 1.0]])]:
            one, batch = g.world_to_cell(xy), g.world_to_cell(xy[None])[0]
            assert one.dtype == batch.dtype == np.int64 and (one == batch).all(), (xy, one, batch)
    for rc in rng.integers(-100, 3000, (500, 2)):
        one, batch = g.cell_to_world(rc), g.cell_to_world(rc[None])[0]
        assert one.dtype == batch.dtype and (one == batch).all(), (rc, one, batch)
