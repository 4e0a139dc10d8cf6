"""A shipped network applied to the robot's frames: the one bridge from HTP's modules to the checkpoints."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from policies.learned.frames import frame_input, network_input


class FrameModel:
    """Checkpoint ``name`` (`policies.learned.store`) as a function of one RGB-D frame at the camera's size.

    Inference runs on one CPU thread: evaluation parallelises over episodes (one process each), and one
    frame through these networks takes a few milliseconds (the cards say how many)."""

    def __init__(self, name: str, path: str | Path | None = None) -> None:
        import torch

        from policies.learned import store

        torch.set_num_threads(1)
        self._torch = torch
        self.name = name
        self.model, self.card = store.load(name, path)
        data = self.card.get("train_data", {})
        self.resolution = int(data.get("resolution", getattr(self.model, "resolution", 128)))

    def _input(self, rgb: np.ndarray, depth: np.ndarray):
        small_rgb, small_depth = frame_input(rgb, depth, self.resolution)
        return self._torch.from_numpy(network_input(small_rgb, small_depth)[None])

    def __call__(self, rgb: np.ndarray, depth: np.ndarray) -> np.ndarray:
        with self._torch.no_grad():
            return self.model(self._input(rgb, depth))[0].numpy()

    def encode(self, rgb: np.ndarray, depth: np.ndarray) -> np.ndarray:
        """The auto-encoder's latent (F_A's node feature)."""
        with self._torch.no_grad():
            return self.model.encode(self._input(rgb, depth))[0].numpy()
