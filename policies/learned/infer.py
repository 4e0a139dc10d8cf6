"""A shipped network applied to the robot's frames: the one bridge from HTP's modules to the checkpoints."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from policies.learned.frames import frame_input, network_input


def frame_tensor(rgb: np.ndarray, depth: np.ndarray, resolution: int):
    """One camera frame as the networks take it: resized to ``resolution``, scaled, a (1, 4, R, R) tensor."""
    import torch

    return torch.from_numpy(network_input(*frame_input(rgb, depth, resolution))[None])


class FrameModel:
    """Checkpoint ``name`` (`policies.learned.store`) as a function of one RGB-D frame at the camera's size.

    Inference runs on one CPU thread: evaluation parallelises over episodes (one process each), and one
    frame through these networks takes a few milliseconds (the cards say how many)."""

    def __init__(self, name: str, path: str | Path | None = None) -> None:
        import torch

        from policies.learned.store import load

        torch.set_num_threads(1)
        self._torch = torch
        self.name = name
        self.model, self.card = load(name, path)
        data = self.card.get("train_data", {})
        self.resolution = int(data.get("resolution", getattr(self.model, "resolution", 128)))

    def _input(self, rgb: np.ndarray, depth: np.ndarray):
        global _last
        rgb, depth = np.asarray(rgb), np.asarray(depth)
        if (
            _last is not None
            and _last[2] == self.resolution
            and np.array_equal(_last[0], rgb)
            and np.array_equal(_last[1], depth, equal_nan=True)
        ):
            return _last[3]
        x = frame_tensor(rgb, depth, self.resolution)
        _last = (rgb.copy(), depth.copy(), self.resolution, x)
        return x

    def __call__(self, rgb: np.ndarray, depth: np.ndarray) -> np.ndarray:
        with self._torch.inference_mode():
            return self.model(self._input(rgb, depth))[0].numpy()

    def encode(self, rgb: np.ndarray, depth: np.ndarray) -> np.ndarray:
        """The auto-encoder's latent (F_A's node feature)."""
        with self._torch.inference_mode():
            return self.model.encode(self._input(rgb, depth))[0].numpy()


# The last frame (copies) and its network input (a (1, 4, R, R) tensor, which no module changes): HTP's
# learned modules (F_O, the exploration CNN, F_A) read the same frame in one step, and its resize and
# scaling cost ten times the comparison of the frames (compared by content: a renderer may reuse buffers).
_last: tuple[np.ndarray, np.ndarray, int, object] | None = None
