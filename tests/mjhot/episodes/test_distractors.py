"""Distractors: near-palette colours at the asked hue distance, on reachable floor apart from the episode, in
the episode's JSON, and in the world where the episode says."""

import colorsys
import dataclasses

import numpy as np
import pytest

from mjhot.env import make_longhot_env
from mjhot.episodes.dataset import load_dataset
from mjhot.episodes.distractors import MIN_GAP, Distractor, near_palette_colour, sample_distractors
from mjhot.episodes.episode import DatasetError, Episode
from mjhot.house import generate_house
from mjhot.props import TARGET_PALETTE
from mjhot.tasks.longhot import LongHOTConfig


def _hue_gap(a, b) -> float:
    ha, hb = colorsys.rgb_to_hsv(*a)[0], colorsys.rgb_to_hsv(*b)[0]
    d = abs(ha - hb) * 360
    return min(d, 360 - d)


def test_colours_sit_the_asked_hue_distance_from_the_palette():
    rng = np.random.default_rng(0)
    for _, rgb in TARGET_PALETTE:
        for dist in (10.0, 20.0):
            assert _hue_gap(near_palette_colour(rgb, dist, rng), rgb) == pytest.approx(dist, abs=0.5)


def test_sampled_distractors_keep_apart_and_round_trip_through_json():
    ep = load_dataset("standard").episodes[0]
    house = generate_house(ep.house_seed, ep.house_size)
    taken = [ep.start[:2], ep.goal, ep.container, *ep.objects]
    ds = sample_distractors(house, taken, 6, np.random.default_rng(1))
    assert len(ds) == 6
    for i, d in enumerate(ds):
        assert house.is_reachable(np.asarray(d.xy))
        others = taken + [e.xy for j, e in enumerate(ds) if j != i]
        assert min(np.hypot(d.xy[0] - p[0], d.xy[1] - p[1]) for p in others) >= MIN_GAP
    with_d = dataclasses.replace(ep, distractors=ds)
    assert Episode.from_json(with_d.to_json()) == with_d
    bad = with_d.to_json()
    bad["distractors"][0]["shape"] = "pyramid"
    with pytest.raises(DatasetError, match=r"distractors\[0\]: shape 'pyramid'"):
        Episode.from_json(bad)


def test_distractors_stand_in_the_world_and_cannot_be_picked():
    eps = [e for e in load_dataset("standard").episodes][:1]
    house = generate_house(eps[0].house_seed, eps[0].house_size)
    taken = [eps[0].start[:2], eps[0].goal, eps[0].container, *eps[0].objects]
    ds = sample_distractors(house, taken, 4, np.random.default_rng(2))
    ep = dataclasses.replace(eps[0], distractors=ds)
    env = make_longhot_env(episodes=[ep])
    env.reset()
    physics = env.task.physics if hasattr(env.task, "physics") else env.physics
    for d, (shape, slots) in zip(ds, [(d.shape, env.task.scene.distractor_slots[d.shape]) for d in ds], strict=True):
        assert any(np.allclose(physics.bind(p._frame).mocap_pos[:2], d.xy) for p in slots), (shape, d)
    env.task.robot.place(physics, *ds[0].xy, 0.0)
    env.step(3)  # PICKUP beside a distractor only: nothing to take
    assert env.task.last_info["picked"] is None
    env.close()
    # The same episode without its distractors: no slot stands in the world.
    env = make_longhot_env(episodes=[ep], config=LongHOTConfig(distractors=False))
    env.reset()
    assert not any(env.task.scene.distractor_slots.values())
    env.close()


def test_distractor_records_are_checked():
    with pytest.raises(DatasetError, match="rgb must be three numbers"):
        Distractor.from_json({"xy": [1, 1], "shape": "box", "radius": 0.1, "height": 0.3, "rgb": [2, 0, 0]}, "d")
    with pytest.raises(DatasetError, match="missing field 'height'"):
        Distractor.from_json({"xy": [1, 1], "shape": "box", "radius": 0.1, "rgb": [1, 0, 0]}, "d")
