"""Pose-sampled frames (`mjhot collect --mode poses`) and the shards' stream: one small house of train_mini,
48 frames at 64 x 64 in shards of 8, collected once per worker."""

import json
import tracemalloc
from dataclasses import replace

import numpy as np
import pytest

from mjhot.env import make_longhot_env
from mjhot.episodes.dataset import load_dataset
from mjhot.robot.body import RADIUS
from policies.learned.collect import CollectSettings, PoseSettings, collect, main
from policies.learned.frames import (
    ARRAYS,
    MIN_VISIBLE_PX,
    FrameStream,
    SchemaVersionError,
    downsample_mask,
    load_frames,
    read_meta,
    read_shard,
    true_view,
    write_shard,
)
from policies.learned.poses import PoseSampler, plan, pose_rng

POSES = PoseSettings("train_mini", frames=48, resolution=64, object_share=0.5, seed=0, houses=1, chunk=8)


@pytest.fixture(scope="module")
def pose_dir(tmp_path_factory):
    out = tmp_path_factory.mktemp("poses")
    collect(POSES, out, workers=1, progress=False)
    return out


@pytest.fixture(scope="module")
def scene():
    """The first house's environment with the first episode's scene set up, as the collector sets it."""
    ep = load_dataset("train_mini").episodes[0]
    env = make_longhot_env(episodes=[ep])
    env.task.set_next_episode(ep)
    env.reset()
    yield env, ep
    env.close()


@pytest.mark.xdist_group("poses")
def test_same_seed_same_frames_and_a_rerun_resumes(pose_dir, tmp_path) -> None:
    fs = load_frames(pose_dir)
    assert len(fs) == 48 and fs.resolution == 64 and fs.k == 4
    assert {m["mode"] for m in fs.metas} == {"poses"} and len(fs.metas) == 6  # 3 scenes, 2 chunks of 8 each
    assert all(m["split"] == "train" and m["explore_labels"] is False for m in fs.metas)
    collect(POSES, tmp_path, workers=1, progress=False)
    again = load_frames(tmp_path)
    for key in ARRAYS:
        np.testing.assert_array_equal(fs.arrays[key], again.arrays[key], err_msg=key)
    manifest = collect(POSES, pose_dir, workers=1, progress=False)
    assert manifest["this_run"]["frames"] == 0 and manifest["frames"] == 48
    with pytest.raises(ValueError, match="other settings"):
        collect(replace(POSES, object_share=0.3), pose_dir, workers=1, progress=False)
    with pytest.raises(ValueError, match="other collection mode"):  # a folder's manifest tells of one mode
        collect(CollectSettings("train_mini", 4, 2, 64, 0.0, 0, 1), pose_dir, workers=1, progress=False)
    # Another seed, other poses; a chunk's generator depends on its chunk.
    ep = load_dataset("train_mini").episodes[0]
    assert pose_rng(0, ep, 0).random() != pose_rng(1, ep, 0).random() != pose_rng(0, ep, 1).random()


@pytest.mark.xdist_group("poses")
def test_about_the_requested_share_sees_an_object(pose_dir, scene) -> None:
    fs = load_frames(pose_dir)
    aimed = np.array([a for m in fs.metas for a in m["aimed"]]) >= 0
    sees = (fs.arrays["closeness"] > 0).any(axis=1)
    assert 0.3 <= sees.mean() <= 0.7
    assert sees[aimed].mean() >= 0.85 and sees[~aimed].mean() <= 0.15  # the renders agree with the aim
    # The sampler itself, over many poses (no renders): the aimed share is the one asked for.
    env, ep = scene
    sampler = PoseSampler(env.task, env.physics, ep)
    rng = np.random.default_rng(0)
    for share in (0.0, 0.5, 1.0):
        got = np.mean([sampler.sample(rng, share).aimed >= 0 for _ in range(300)])
        assert abs(got - share) <= 0.08, (share, got)


@pytest.mark.xdist_group("poses")
def test_labels_are_true_view_at_the_pose_on_a_reachable_cell(pose_dir, scene) -> None:
    env, ep = scene
    task, physics = env.task, env.physics
    shards = [p for p in sorted(pose_dir.glob("frames-*.npz")) if read_meta(p)["episode_id"] == ep.episode_id]
    shard = read_shard(shards[0])
    a = shard.arrays
    house = task.house
    assert house.is_reachable(a["pose"][:, :2]).all()
    where = task.prop_positions(physics)[:, :2]
    gaps = np.hypot(a["pose"][:, None, 0] - where[None, :, 0], a["pose"][:, None, 1] - where[None, :, 1])
    assert (gaps > RADIUS).all(), "the robot never stands in a prop"
    assert (a["step"] == np.arange(8)).all()
    for i in range(len(a["step"])):
        task.robot.place(physics, *a["pose"][i])
        view = true_view(task, physics, ep.k)
        np.testing.assert_allclose(a["closeness"][i], view.closeness, rtol=1e-6)
        np.testing.assert_array_equal(a["visible_px"][i], view.visible_px)
        np.testing.assert_array_equal(a["mask"][i], downsample_mask(view.mask, 64))
        np.testing.assert_allclose(a["pose"][i], view.pose, atol=1e-9)
    c, d, px = a["closeness"], a["distance"], a["visible_px"]
    seen = (px >= MIN_VISIBLE_PX) & (d < 5.0)
    np.testing.assert_allclose(c[seen], 1 - d[seen] / 5, rtol=1e-5)
    assert (a["explore"] == 0).all() and not a["explore_frontier"].any()


def test_the_plan_spreads_frames_over_scenes_in_chunks() -> None:
    ds = load_dataset("train_mini")
    houses = plan(PoseSettings("train_mini", frames=50, houses=2, chunk=8), ds)  # 25 frames a house
    assert len(houses) == 2
    for chunks in houses.values():
        assert sum(c.count for c in chunks) == 25 and max(c.count for c in chunks) <= 8
        assert len({c.index for c in chunks}) == 3  # every episode's scene of the house
    with pytest.raises(ValueError, match="not an option of --mode poses"):
        main(["--mode", "poses", "--every", "3"])
    with pytest.raises(ValueError, match="test split"):
        collect(PoseSettings("standard", 10), "unused", progress=False)


def _arrays(n: int, first: int, res: int = 32) -> dict:
    rng = np.random.default_rng(first)
    return {
        "rgb": rng.integers(0, 255, (n, res, res, 3), dtype=np.uint8),
        "depth": rng.uniform(0, 8, (n, res, res)).astype(np.float16),
        "mask": np.full((n, res, res), -1, np.int8),
        "closeness": np.zeros((n, 6), np.float32),
        "distance": np.zeros((n, 6), np.float32),
        "visible_px": np.zeros((n, 6), np.int32),
        "explore": np.zeros((n, 3), np.float32),
        "explore_frontier": np.zeros((n, 3), bool),
        "colour_closeness": np.zeros((n, 6), np.float32),
        "pose": np.zeros((n, 3)),
        "step": np.arange(first, first + n, dtype=np.int32),  # a frame's id across the shards
    }


def _meta(version: int = 2) -> dict:
    return {"schema_version": version, "k": 4, "split": "train", "house": {"size": "small", "seed": 0}}


def test_a_stream_yields_every_frame_once_in_bounded_memory(tmp_path) -> None:
    n, per = 12, 100
    for s in range(n):
        write_shard(tmp_path / f"frames-{s:02d}.npz", _arrays(per, s * per), _meta())
    shard_bytes = sum(v.nbytes for v in _arrays(per, 0).values())
    stream = FrameStream(tmp_path)
    assert len(stream) == n * per and len(stream.metas) == n
    loaded = load_frames(tmp_path)
    assert (stream.k, stream.resolution) == (loaded.k, loaded.resolution)  # what a trainer builds its network for
    tracemalloc.start()
    try:
        seen = np.concatenate([s.arrays["step"] for s in stream])
        _, peak = tracemalloc.get_traced_memory()
        assert peak < 3 * shard_bytes, (peak, shard_bytes)  # one shard at a time, not n
        tracemalloc.reset_peak()
        steps, sizes = [], []
        for b in FrameStream(tmp_path).batches(64, np.random.default_rng(0), buffer=2):
            steps.append(b["step"])
            sizes.append(len(b["rgb"]))
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    assert peak < 6 * shard_bytes, (peak, shard_bytes)  # two shards, their shuffled pool, a batch
    assert np.array_equal(np.sort(seen), np.arange(n * per))
    steps = np.concatenate(steps)
    assert np.array_equal(np.sort(steps), np.arange(n * per)) and not np.array_equal(steps, np.arange(n * per))
    assert set(sizes[:-1]) == {64} and sum(sizes) == n * per
    assert len(load_frames(tmp_path)) == n * per  # the in-memory API over the same stream


def test_a_shard_of_another_schema_is_refused(tmp_path) -> None:
    write_shard(tmp_path / "frames-a.npz", _arrays(3, 0), _meta(1))  # schema 1: the same arrays, still read
    write_shard(tmp_path / "frames-b.npz", _arrays(2, 3), _meta(2))
    assert len(load_frames(tmp_path)) == 5
    assert json.loads(json.dumps(read_meta(tmp_path / "frames-b.npz")))["frames"] == 2
    write_shard(tmp_path / "frames-c.npz", _arrays(2, 5), _meta(99))
    with pytest.raises(SchemaVersionError, match="frames-c.npz is a frames shard of schema 99"):
        load_frames(tmp_path)
    with pytest.raises(SchemaVersionError, match="schema 99"):
        len(FrameStream(tmp_path))
    with pytest.raises(SchemaVersionError, match="collect it again"):
        list(FrameStream(tmp_path))
