"""Node-direction feature encoders F_A. The paper's is a pre-trained auto-encoder's 32-d latent
(``AutoEncoderEncoder``, `policies.learned`, card docs/models/autoencoder.md); the colour histogram and the
thumbnail are cheap deterministic ones with the same role (a vector per node-direction)."""

from __future__ import annotations

import cv2
import numpy as np

from policies.htp.modules import Module
from policies.learned.infer import FrameModel


def _quadrants(a: np.ndarray) -> list[np.ndarray]:
    """Top-left, top-right, bottom-left, bottom-right quarters of an image."""
    h, w = a.shape[:2]
    return [a[: h // 2, : w // 2], a[: h // 2, w // 2 :], a[h // 2 :, : w // 2], a[h // 2 :, w // 2 :]]


class ColourHistogramEncoder(Module):
    """A joint RGB histogram (``bins`` per channel, L1-normalised) of a 32x32 thumbnail, plus the mean depth
    of its four quadrants (over ``max_depth``): colour says which room, depth how open the view is."""

    name = "colour_histogram"

    def __init__(self, bins: int = 4, max_depth: float = 8.0, seed: int = 0) -> None:
        super().__init__(seed)
        if not 2 <= bins <= 16:
            raise ValueError(f"bins must be 2..16, got {bins}")
        self.bins = int(bins)
        self.max_depth = float(max_depth)
        self.dim = self.bins**3 + 4

    def encode(self, rgb: np.ndarray, depth: np.ndarray) -> np.ndarray:
        small = cv2.resize(rgb, (32, 32), interpolation=cv2.INTER_AREA)
        q = (small.astype(np.int32) * self.bins) // 256
        idx = (q[..., 0] * self.bins + q[..., 1]) * self.bins + q[..., 2]
        hist = np.bincount(idx.ravel(), minlength=self.bins**3).astype(np.float32)
        hist /= hist.sum()
        d = np.nan_to_num(np.clip(depth, 0, self.max_depth), nan=self.max_depth) / self.max_depth
        quads = _quadrants(d)
        missing = ~(np.asarray(depth) > 0)  # 0 (a noisy sensor's dropout) and NaN: no return, not "near"
        if missing.any():
            masks = _quadrants(missing)
            # A quadrant with no return at all reads as far, as NaN did.
            means = [q[~k].mean() if (~k).any() else 1.0 for q, k in zip(quads, masks, strict=True)]
        else:
            means = [q.mean() for q in quads]
        return np.concatenate([hist, np.array(means, dtype=np.float32)])


class ThumbnailEncoder(Module):
    """The frame as a ``size`` x ``size`` grey thumbnail in [0, 1], flattened."""

    name = "thumbnail"

    def __init__(self, size: int = 8, seed: int = 0) -> None:
        super().__init__(seed)
        self.size = int(size)
        self.dim = self.size * self.size

    def encode(self, rgb: np.ndarray, depth: np.ndarray) -> np.ndarray:
        grey = cv2.cvtColor(np.ascontiguousarray(rgb), cv2.COLOR_RGB2GRAY)
        small = cv2.resize(grey, (self.size, self.size), interpolation=cv2.INTER_AREA)
        return (small / 255.0).astype(np.float32).ravel()


class AutoEncoderEncoder(Module):
    """The shipped auto-encoder's 32-d latent of the frame."""

    name = "autoencoder"

    def __init__(self, checkpoint: str | None = None, seed: int = 0) -> None:
        super().__init__(seed)
        self.net = FrameModel("autoencoder", checkpoint)
        self.dim = int(self.net.model.latent_dim)

    def encode(self, rgb: np.ndarray, depth: np.ndarray) -> np.ndarray:
        return np.asarray(self.net.encode(rgb, depth), dtype=np.float32)
