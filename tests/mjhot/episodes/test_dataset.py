import dataclasses
import gzip
import json

import pytest

from mjhot.episodes.dataset import (
    SHIPPED,
    SPLITS,
    check_episode_points,
    generate_dataset,
    load_dataset,
    split_of,
)
from mjhot.episodes.episode import DatasetError
from mjhot.episodes.levels import get_level


def _small(tmp_path, name="d"):
    ds = generate_dataset(name, "val", "default", ["small"], houses=2, per_house=2, k=3, progress=False)
    return ds, ds.save(tmp_path / f"{name}.json.gz")


def test_same_arguments_same_bytes(tmp_path):
    _, a = _small(tmp_path, "a")
    _, b = _small(tmp_path, "b")
    raw = lambda p: json.loads(gzip.decompress(p.read_bytes()))  # noqa: E731
    ra, rb = raw(a), raw(b)
    ra.pop("name"), rb.pop("name")
    assert ra == rb
    _, c = _small(tmp_path, "a")  # rewrite "a": byte for byte the same file
    assert c.read_bytes() == a.read_bytes()


def test_round_trip_and_grouping(tmp_path):
    ds, path = _small(tmp_path)
    back = load_dataset(path)
    assert [e.to_json() for e in back.episodes] == [e.to_json() for e in ds.episodes]
    assert back.k == 3 and back.level == "default" and back.split == "val"
    assert list(back.by_house()) == [("small", 1_000_000), ("small", 1_000_001)]


def _write(tmp_path, data, name="bad.json.gz"):
    p = tmp_path / name
    p.write_bytes(gzip.compress(json.dumps(data).encode()))
    return p


@pytest.mark.parametrize(
    "edit, message",
    [
        (lambda d: d.update(schema_version=99), "schema_version 99"),
        (lambda d: d.update(generator_version="0.1"), "made with house generator '0.1'"),
        (lambda d: d.update(level="extreme"), "unknown level 'extreme'"),
        (lambda d: d["episodes"][0].pop("goal"), r"episodes\[0\]: missing field 'goal'"),
        (lambda d: d["episodes"][0].update(objects=[[1, 2]] * 9), "K .* must be an integer in 1..8"),
        (lambda d: d["episodes"][1].update(episode_id=d["episodes"][0]["episode_id"]), "duplicate episode ids"),
        (lambda d: d["episodes"][0].update(start=[0, "x", 0]), "episodes\\[0\\]"),
        (lambda d: d.update(k=5), "has 3 objects, the dataset says k=5"),
        # The split is checked by the houses' seeds, not by the label (the set is of val houses).
        (
            lambda d: d.update(split="test"),
            r"says split 'test', but episode val-small-1000000-\S+ house seed 1000000 is a val",
        ),
        (lambda d: d.update(split="train"), "says split 'train', but .* is a val house"),
        (lambda d: d.update(split="dev"), "split 'dev' is not one of train, val, test"),
        (lambda d: d.pop("split"), "split None is not one of"),
        # G_ref divides SPL: NaN or a length <= 0 made SPL nan or -18.
        (
            lambda d: d["episodes"][1].update(reference_path_length=float("nan")),
            r"episodes\[1\]: reference_path_length must be a finite length > 0",
        ),
        (lambda d: d["episodes"][0].update(reference_path_length=-2.5), "reference_path_length must be .* got -2.5"),
        (lambda d: d["episodes"][0].update(reference_path_length=0), "reference_path_length must be .* got 0.0"),
        (
            lambda d: d["episodes"][0].update(object_goal_distances=[1.0, -1.0, 2.0]),
            "object_goal_distances must be finite",
        ),
        (lambda d: d["episodes"][2].pop("distractors"), r"episodes\[2\]: missing field 'distractors' \(schema 2"),
    ],
)
def test_malformed_datasets_name_the_problem(tmp_path, edit, message):
    _, path = _small(tmp_path)
    data = json.loads(gzip.decompress(path.read_bytes()))
    edit(data)
    with pytest.raises(DatasetError, match=message):
        load_dataset(_write(tmp_path, data))


def test_corrupted_and_missing_files(tmp_path):
    p = tmp_path / "broken.json.gz"
    p.write_bytes(b"\x1f\x8b\x08\x00garbage")
    with pytest.raises(DatasetError, match="not a readable json.gz"):
        load_dataset(p)
    with pytest.raises(FileNotFoundError, match="shipped datasets are"):
        load_dataset("no_such_set")


def test_an_episode_point_in_an_obstacle_is_caught(tmp_path):
    ds, _ = _small(tmp_path)
    ep = ds.episodes[0]
    bad = type(ep)(**{**ep.__dict__, "goal": (-0.2, -0.2)})  # outside the walls
    with pytest.raises(DatasetError, match="goal .* is not in the reachable free space"):
        check_episode_points(bad)


def test_shipped_sets_are_valid_and_splits_are_disjoint():
    seen = {}
    for name, spec in SHIPPED.items():
        ds = load_dataset(name)
        assert len(ds) == sum(spec["houses"].values()) * spec["per_house"] and ds.k == 4 and ds.level == spec["level"]
        assert all(len(ep.distractors) == 8 for ep in ds.episodes)
        for ep in ds.episodes[:: max(1, len(ds) // 2)]:  # two per set: each builds its house
            check_episode_points(ep)
        for ep in ds.episodes:
            assert split_of(ep.house_seed) == spec["split"]
            seen.setdefault((ep.house_size, ep.house_seed), set()).add(spec["split"])
        if name.startswith("large"):
            assert {e.house_size for e in ds.episodes} == {"large"}
            assert len(ds.by_house()) >= 26  # the paper's count of test houses per large set
        if name == "standard":  # every size class, about 30 % of the houses with a side over 40 m
            houses = ds.by_house()
            assert len(houses) >= 15 and {size for size, _ in houses} == {"small", "medium", "large"}
            assert 0.25 <= sum(size == "large" for size, _ in houses) / len(houses) <= 0.35
    assert all(len(splits) == 1 for splits in seen.values())
    assert sorted(SPLITS) == ["test", "train", "val"]
    get_level("harder")


def test_per_size_house_counts_distractors_and_prefixes(tmp_path):
    """Counts per size class; distractors per episode; a set with fewer episodes per house is a prefix of one
    with more, house by house, so a shipped set is a subset of its full-size version."""
    few = generate_dataset(
        "few", "val", "default", ["small", "medium"], {"small": 2, "medium": 1}, 2, k=2, progress=False, distractors=3
    )
    more = generate_dataset(
        "more", "val", "default", ["small", "medium"], {"small": 2, "medium": 1}, 3, k=2, progress=False, distractors=3
    )
    assert len(few) == 6 and len(more) == 9
    assert all(len(ep.distractors) == 3 for ep in few.episodes)
    for key, eps in few.by_house().items():
        assert more.by_house()[key][:2] == eps
    plain = generate_dataset("plain", "val", "default", ["small"], 2, 2, k=2, progress=False)
    same = [e for e in few.episodes if e.house_size == "small"]
    assert [dataclasses.replace(e, distractors=()) for e in same] == plain.episodes  # their own stream
    with pytest.raises(ValueError, match="must name exactly the sizes"):
        generate_dataset("x", "val", "default", ["small"], {"medium": 1}, 1, progress=False)


def test_a_version_1_file_says_how_to_rebuild(tmp_path):
    _, path = _small(tmp_path)
    raw = json.loads(gzip.decompress(path.read_bytes()))
    raw["schema_version"] = 1
    path.write_bytes(gzip.compress(json.dumps(raw).encode()))
    with pytest.raises(DatasetError, match=r"schema_version 1, this mjhot reads 2.*mjhot generate --shipped"):
        load_dataset(path)
