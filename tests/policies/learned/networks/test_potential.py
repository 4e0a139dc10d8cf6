"""The potential network's geometry planes: each cell's distance to the agent, the start, the goal and the nearest
object seen, from the marker channels alone; a marker outside the crop reads as absent; the network keeps the
crop's cells and its outputs in [0, 1]."""

import numpy as np
import pytest
import torch

from policies.learned.networks.potential import ABSENT, PotentialNet, distance_planes
from policies.learned.potential import CHANNELS, SIZE, _dots


def _input() -> torch.Tensor:
    x = np.zeros((1, len(CHANNELS), SIZE, SIZE), dtype=np.float32)
    x[0, CHANNELS.index("start")] = _dots((SIZE, SIZE), np.array([[10, 20]]))
    x[0, CHANNELS.index("objects_seen")] = _dots((SIZE, SIZE), np.array([[100, 100], [30, 90]]))
    return torch.as_tensor(x)


def test_the_planes_measure_from_the_markers_in_half_crops() -> None:
    planes = distance_planes(_input())[0].numpy()
    half = SIZE / 2
    agent, start, goal, seen = planes
    c = (SIZE - 1) / 2
    assert agent[0, 0] == pytest.approx(np.hypot(c, c) / half, rel=1e-5) and agent.min() < 0.02
    assert start[10, 20] == pytest.approx(0.0, abs=1e-6)
    assert start[10, 84] == pytest.approx(64 / half, rel=1e-5)
    assert np.all(goal == ABSENT)  # the goal not seen: no marker
    assert seen[100, 100] == 0.0 and seen[30, 90] == 0.0
    assert seen[30, 60] == pytest.approx(29 / half, rel=1e-5)  # the dot's nearest cell, one in from its centre


def test_the_network_keeps_the_crop_and_reads_the_start_far_beyond_its_convolutions(monkeypatch) -> None:
    from policies.learned.networks import potential as module

    torch.manual_seed(0)
    net = PotentialNet(width=4).eval()
    x = _input()
    moved = x.clone()
    moved[0, CHANNELS.index("start")] = torch.as_tensor(_dots((SIZE, SIZE), np.array([[110, 30]])))
    far = (slice(None), slice(None), 60, 100)  # 34 m and more from both starts
    with torch.no_grad():
        out, other = net(x), net(moved)
        assert out.shape == (1, 2, SIZE, SIZE) and float(out.min()) >= 0.0 and float(out.max()) <= 1.0
        assert (out[far] - other[far]).abs().max() > 1e-6  # through the start's distance plane
        monkeypatch.setattr(module, "distance_planes", lambda t: torch.zeros(t.shape[0], 4, *t.shape[2:]))
        assert torch.equal(net(x)[far], net(moved)[far])  # without it, the move is out of reach there
    with pytest.raises(ValueError, match="map channels"):
        PotentialNet(in_channels=7)
