import numpy as np
import pytest

from policies.learned.frames import (
    ARRAYS,
    EXPLORE_SECTORS_DEG,
    downsample_mask,
    exploration_label,
    frame_input,
    load_frames,
    network_input,
    sector_of,
    write_shard,
)


def test_frame_input_resizes_and_cleans_depth() -> None:
    rgb = np.full((256, 256, 3), 200, np.uint8)
    depth = np.full((256, 256), 3.0, np.float32)
    depth[:10] = np.nan
    depth[10:20] = 50.0
    small_rgb, small_depth = frame_input(rgb, depth, 64)
    assert small_rgb.shape == (64, 64, 3) and small_rgb.dtype == np.uint8
    assert small_depth.shape == (64, 64) and small_depth.dtype == np.float16
    assert np.isfinite(small_depth).all() and small_depth.max() <= 8.0
    x = network_input(small_rgb[None], small_depth[None])
    assert x.shape == (1, 4, 64, 64) and x.dtype == np.float32 and 0 <= x.min() and x.max() <= 1


def test_downsampled_mask_keeps_a_small_object() -> None:
    mask = np.full((256, 256), -1, np.int16)
    mask[100, 100] = 3  # one pixel of object 3
    small = downsample_mask(mask, 64)
    assert small.shape == (64, 64) and (small == 3).sum() == 1 and small[25, 25] == 3


def test_sectors_and_exploration_label() -> None:
    assert sector_of(-30) == 0 and sector_of(0) == 1 and sector_of(30) == 2 and sector_of(45) == 2
    assert sector_of(60) is None and sector_of(-50) is None
    assert len(EXPLORE_SECTORS_DEG) == 3
    # The frontier is 3 m closer to one object, 1 m farther from another: (3) / 5.
    assert exploration_label([10.0, 4.0], [7.0, 5.0]) == pytest.approx(0.6)
    assert exploration_label([2.0], [5.0]) == 0.0  # going there brings no object closer
    assert exploration_label([], []) == 0.0
    assert exploration_label([np.inf, 6.0], [1.0, 5.0]) == pytest.approx(0.2)  # unknown distances left out


def _arrays(n: int, k: int, res: int) -> dict:
    rng = np.random.default_rng(0)
    return {
        "rgb": rng.integers(0, 255, (n, res, res, 3), dtype=np.uint8),
        "depth": rng.uniform(0, 8, (n, res, res)).astype(np.float16),
        "mask": np.full((n, res, res), -1, np.int8),
        "closeness": rng.uniform(0, 1, (n, k + 2)).astype(np.float32),
        "distance": rng.uniform(0, 9, (n, k + 2)).astype(np.float32),
        "visible_px": np.zeros((n, k + 2), np.int32),
        "explore": rng.uniform(0, 1, (n, 3)).astype(np.float32),
        "explore_frontier": np.ones((n, 3), bool),
        "colour_closeness": np.zeros((n, k + 2), np.float32),
        "pose": np.zeros((n, 3)),
        "step": np.arange(n, dtype=np.int32),
    }


def _meta(k: int, split: str = "train") -> dict:
    return {
        "schema_version": 1,
        "k": k,
        "split": split,
        "house": {"size": "small", "seed": 0},
        "dataset": "t",
        "generator_version": "1.0",
        "agent": "htp",
        "visuals": "realistic",
    }


def test_shards_round_trip_and_bad_ones_are_named(tmp_path) -> None:
    write_shard(tmp_path / "frames-a.npz", _arrays(3, 2, 16), _meta(2))
    write_shard(tmp_path / "frames-b.npz", _arrays(2, 2, 16), _meta(2))
    fs = load_frames(tmp_path)
    assert len(fs) == 5 and fs.k == 2 and fs.resolution == 16 and set(fs.arrays) == set(ARRAYS)
    write_shard(tmp_path / "frames-c.npz", _arrays(2, 3, 16), _meta(3))
    with pytest.raises(ValueError, match="frames-c.npz.*same settings"):
        load_frames(tmp_path)
    (tmp_path / "frames-c.npz").write_bytes(b"not a shard")
    with pytest.raises(ValueError, match="frames-c.npz is not a readable frames shard"):
        load_frames(tmp_path)
    with pytest.raises(FileNotFoundError, match="mjhot collect"):
        load_frames(tmp_path / "missing")
    incomplete = {k: v for k, v in _arrays(1, 2, 16).items() if k != "mask"}
    with pytest.raises(ValueError, match="mask"):
        write_shard(tmp_path / "frames-d.npz", incomplete, _meta(2))
