"""FrameModel: the shipped networks applied to a frame; the network input is made once per frame and shared
between models, and a frame changed in place is a new frame."""

from __future__ import annotations

import numpy as np
import torch

from policies.learned import infer
from policies.learned.frames import frame_input, network_input
from policies.learned.infer import FrameModel


def _direct(model: FrameModel, rgb: np.ndarray, depth: np.ndarray) -> np.ndarray:
    x = torch.from_numpy(network_input(*frame_input(rgb, depth, model.resolution))[None])
    with torch.no_grad():
        return model.model(x)[0].numpy()


def test_frames_are_told_apart_by_content_not_by_object() -> None:
    rng = np.random.default_rng(0)
    closeness, exploration = FrameModel("closeness"), FrameModel("exploration")
    rgb = rng.integers(0, 256, (256, 256, 3), dtype=np.uint8)
    depth = rng.uniform(0.2, 6.0, (256, 256)).astype(np.float32)
    first = closeness(rgb, depth)
    np.testing.assert_array_equal(first, _direct(closeness, rgb, depth))
    np.testing.assert_array_equal(exploration(rgb, depth), _direct(exploration, rgb, depth))
    shared = infer._last
    assert shared is not None and shared[0] is not rgb  # the cache holds copies
    # A renderer that reuses its buffers hands over the same arrays with new pixels.
    rgb[:128] = 255 - rgb[:128]
    depth[:, :64] = 0.5
    second = closeness(rgb, depth)
    np.testing.assert_array_equal(second, _direct(closeness, rgb, depth))
    assert not np.array_equal(first, second)
    assert infer._last is not shared
    cached = infer._last
    exploration(rgb.copy(), depth.copy())  # the same pixels in new arrays: the same input, not made again
    assert infer._last is cached
