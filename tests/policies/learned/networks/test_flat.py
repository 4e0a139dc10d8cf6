"""The flat baselines' encoder (appendix B.1, B.2): the layer sizes the paper gives and the map's cell classes."""

import numpy as np
import pytest
import torch
from gymnasium import spaces
from torch import nn

from policies.learned.baselines.specs import OBJECTS, OCCUPANCY, baseline
from policies.learned.networks.flat import FlatAgentExtractor


def _space(maps: tuple[str, ...] = (), k: int = 4, r: int = 64, cells: int = 64) -> spaces.Dict:
    d = {
        "robot/rgb": spaces.Box(0, 255, (3, r, r), np.uint8),
        "robot/depth": spaces.Box(0, 255, (1, r, r), np.uint8),
        "hand_state": spaces.Box(0.0, 1.0, (k + 1,), np.float32),
        "goal_state": spaces.Box(0.0, 1.0, (k,), np.float32),
        "prev_action": spaces.Box(-1, 4, (1,), np.int32),
    }
    d.update({m: spaces.Box(0, 255, (cells, cells), np.uint8) for m in maps})
    return spaces.Dict(d)


def _convs(net: nn.Module) -> list[tuple]:
    return [(m.kernel_size[0], m.stride[0], m.out_channels) for m in net.modules() if isinstance(m, nn.Conv2d)]


def test_the_encoders_have_the_papers_layers() -> None:
    nomap = FlatAgentExtractor(_space())
    assert _convs(nomap.image) == [(8, 4, 32), (4, 2, 64), (3, 1, 32)]
    assert nomap.features_dim == 512 + 32 * 3 and not hasattr(nomap, "map")
    occobj = FlatAgentExtractor(_space((OCCUPANCY, OBJECTS)))
    assert _convs(occobj.map) == [(4, 3, 32), (3, 1, 64), (2, 1, 32)]
    assert occobj.map_embedding.embedding_dim == 16 and occobj.classes == 2 + 6
    assert occobj.features_dim == 512 + 32 * 3 + 256
    assert FlatAgentExtractor(_space((OCCUPANCY,))).classes == 2
    with pytest.raises(ValueError, match="missing \\['prev_action'\\]"):
        FlatAgentExtractor(spaces.Dict({k: v for k, v in _space().spaces.items() if k != "prev_action"}))
    with pytest.raises(ValueError, match="unknown flat baseline 'oraclemap'"):
        baseline("oraclemap")


def test_cell_classes_and_the_map_branch() -> None:
    net = FlatAgentExtractor(_space((OCCUPANCY, OBJECTS)))
    occ = torch.zeros(1, 64, 64, dtype=torch.uint8)
    occ[0, 0, :] = 1
    ids = torch.zeros_like(occ)
    ids[0, 10, 10], ids[0, 0, 5] = 2, 6  # a target, and the goal drawn over a wall
    obs = {OCCUPANCY: occ, OBJECTS: ids}
    cls = net.cell_classes(obs)
    assert cls[0, 10, 10] == 3 and cls[0, 0, 5] == 7 and cls[0, 0, 0] == 1 and cls[0, 5, 5] == 0
    batch = {k: torch.as_tensor(np.stack([v.sample() * 0] * 2)) for k, v in _space().spaces.items()}
    batch.update({OCCUPANCY: occ.repeat(2, 1, 1), OBJECTS: ids.repeat(2, 1, 1)})
    a = net(batch)
    batch[OBJECTS] = torch.zeros_like(batch[OBJECTS])
    assert a.shape == (2, net.features_dim) and not torch.allclose(a, net(batch))  # the objects matter
