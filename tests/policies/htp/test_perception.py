"""Colour closeness on rendered frames of a real Long-HOT env: a prop in view scores about max(1 - d/5, 0)
of its true distance; nothing else in the house is taken for a prop."""

from __future__ import annotations

import math

import numpy as np
import pytest

from mjhot.env import make_longhot_env
from mjhot.episodes.dataset import load_dataset
from mjhot.grid import FREE
from policies.htp.perception import ColourSegmenter, closeness_of, object_classes

DROP = 4  # with empty hands: nothing happens, and the step renders a fresh frame


@pytest.fixture(scope="module")
def env():
    ds = load_dataset("standard")
    ep = ds.episodes[5]  # a medium house
    eps = [e for e in ds.episodes if (e.house_size, e.house_seed) == (ep.house_size, ep.house_seed)]
    env = make_longhot_env(episodes=eps)
    env.task.set_next_episode(ep)
    env.reset()
    yield env
    env.close()


def _viewpoint(env, xy, distance: float) -> tuple[float, float, float] | None:
    """A pose ``distance`` m from ``xy`` facing it, with free space (ground truth, test only) all the way."""
    grid = env.task.house.grid.inflate(0.2)
    for k in range(36):
        a = 2 * math.pi * k / 36
        p = (xy[0] + distance * math.cos(a), xy[1] + distance * math.sin(a))
        line = [(p[0] + (xy[0] - p[0]) * s, p[1] + (xy[1] - p[1]) * s) for s in np.linspace(0, 0.8, 20)]
        if all(grid.value_at(q) == FREE for q in line) and env.task.house.is_reachable(np.asarray(p)):
            return (p[0], p[1], math.atan2(xy[1] - p[1], xy[0] - p[0]))
    return None


@pytest.mark.parametrize(("obj", "distance"), [(0, 1.2), (1, 2.5), ("container", 3.5), ("goal", 2.0)])
def test_closeness_matches_the_true_distance(env, obj, distance) -> None:
    task = env.task
    ep = task.episode
    k = task.k
    index, xy = {
        "container": (k, ep.container),
        "goal": (k + 1, ep.goal),
    }.get(obj, (obj, ep.objects[obj] if isinstance(obj, int) else None))
    pose = _viewpoint(env, xy, distance)
    if pose is None:
        pytest.skip("no clear viewpoint at that distance")
    task.robot.place(env.physics, *pose)
    ts = env.step(DROP)
    obs = ts.observation
    seg = ColourSegmenter(k)
    dets = seg.detect(obs["robot/rgb"], obs["robot/depth"], np.asarray(obs["robot/pose"]))
    true_pose = task.robot.true_pose(env.physics)
    true_d = math.hypot(xy[0] - true_pose[0], xy[1] - true_pose[1])
    assert index in dets, f"{obj} not detected at {true_d:.2f} m"
    det = dets[index]
    assert closeness_of(det.distance) == pytest.approx(closeness_of(true_d), abs=0.02)
    assert det.xy == pytest.approx(xy, abs=0.08)
    assert abs(det.bearing) < math.radians(10)
    # The other objects of the episode are not hallucinated here: every detection is a real prop whose
    # true position matches.
    truth = {i: p for i, p in enumerate(ep.objects)} | {k: ep.container, k + 1: ep.goal}
    for i, d in dets.items():
        assert d.xy == pytest.approx(truth[i], abs=0.15), f"object {i} detected where it is not"


def test_object_classes_order_and_palette() -> None:
    classes = object_classes(4)
    assert [c.name for c in classes] == ["red", "blue", "orange", "violet", "container", "goal"]
    with pytest.raises(ValueError, match="K must be"):
        object_classes(9)


def test_every_palette_colour_segments_and_furniture_colours_do_not() -> None:
    from mjhot.house.materials import ALL_MATERIALS
    from mjhot.props import CONTAINER_RGB, GOAL_RGB, TARGET_PALETTE

    seg = ColourSegmenter(8)
    paints = [c for _, c in TARGET_PALETTE] + [CONTAINER_RGB, GOAL_RGB]
    # Each paint under a range of light levels is its own class.
    for i, rgb in enumerate(paints):
        for level in (0.7, 0.85, 1.0):
            px = np.clip(np.array(rgb) * level * 255, 0, 255).astype(np.uint8)
            assert seg.labels(np.tile(px, (2, 2, 1)))[0, 0] == i, (i, level)
    for m in ALL_MATERIALS:
        px = (np.array(m.rgba[:3]) * 255).astype(np.uint8)
        assert seg.labels(np.tile(px, (2, 2, 1)))[0, 0] == -1, m.name
