"""The networks of HTP's learned perception (paper section 4.1, appendix B.3), on 4-channel RGB-D input
(`policies.learned.frames.network_input`: RGB and depth / 8 m in [0, 1], channel-first).

* `ClosenessCNN` -- F_O: one closeness score in [0, 1] per target colour, the container and the goal.
* `ExplorationCNN` -- the CNN exploration scorer: three sector scores (>= 0) for the node-directions
  theta - 1, theta, theta + 1.
* `AutoEncoder` -- F_A: a ResNet-18-style encoder (four stages of two basic residual blocks, at a quarter of
  ResNet-18's widths) to a 32-d latent, and a decoder back to the RGB-D frame; the latent is the node-direction
  feature of the topological graph.

The paper fixes none of the input sizes. The CNNs read 128 x 128 frames (a target 5 m away is still about
3 x 6 pixels there) and the auto-encoder 64 x 64 (it encodes a room's look, not small objects): with these
each trainer's CPU default fits its time budget (`policies.learned.training.perception`).
"""

from __future__ import annotations

import torch
from torch import nn
from torch.nn import functional as F


def _conv(cin: int, cout: int, kernel: int, stride: int) -> nn.Sequential:
    return nn.Sequential(
        nn.Conv2d(cin, cout, kernel, stride, kernel // 2, bias=False), nn.BatchNorm2d(cout), nn.ReLU(inplace=True)
    )


class ConvTrunk(nn.Module):
    """Five stride-2 convolutions, 128 x 128 x 4 -> 4 x 4 x 128, flattened."""

    def __init__(self, in_channels: int = 4, resolution: int = 128) -> None:
        super().__init__()
        if resolution % 32:
            raise ValueError(f"the CNNs need a resolution divisible by 32, got {resolution}")
        self.layers = nn.Sequential(
            _conv(in_channels, 32, 5, 2),
            _conv(32, 64, 3, 2),
            _conv(64, 96, 3, 2),
            _conv(96, 128, 3, 2),
            _conv(128, 128, 3, 2),
        )
        self.out_dim = 128 * (resolution // 32) ** 2

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.layers(x).flatten(1)


class ClosenessCNN(nn.Module):
    """F_O: RGB-D -> (B, K + 2) closeness scores in [0, 1] (targets 0..K-1, container, goal)."""

    def __init__(self, k: int, resolution: int = 128) -> None:
        super().__init__()
        self.k, self.resolution = int(k), int(resolution)
        self.trunk = ConvTrunk(4, resolution)
        self.head = nn.Sequential(nn.Linear(self.trunk.out_dim, 256), nn.ReLU(inplace=True), nn.Linear(256, self.k + 2))

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return torch.sigmoid(self.head(self.trunk(x)))


class ExplorationCNN(nn.Module):
    """RGB-D -> (B, 3) exploration scores (>= 0) of the sectors -45..-15, -15..15, 15..45 degrees."""

    def __init__(self, resolution: int = 128) -> None:
        super().__init__()
        self.resolution = int(resolution)
        self.trunk = ConvTrunk(4, resolution)
        self.head = nn.Sequential(nn.Linear(self.trunk.out_dim, 256), nn.ReLU(inplace=True), nn.Linear(256, 3))

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return F.softplus(self.head(self.trunk(x)))


class BasicBlock(nn.Module):
    """ResNet's basic block: two 3x3 convolutions and a (projected where the shape changes) shortcut."""

    def __init__(self, cin: int, cout: int, stride: int) -> None:
        super().__init__()
        self.conv1 = nn.Conv2d(cin, cout, 3, stride, 1, bias=False)
        self.bn1 = nn.BatchNorm2d(cout)
        self.conv2 = nn.Conv2d(cout, cout, 3, 1, 1, bias=False)
        self.bn2 = nn.BatchNorm2d(cout)
        self.shortcut = (
            nn.Identity()
            if stride == 1 and cin == cout
            else nn.Sequential(nn.Conv2d(cin, cout, 1, stride, bias=False), nn.BatchNorm2d(cout))
        )

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        y = F.relu(self.bn1(self.conv1(x)), inplace=True)
        return F.relu(self.bn2(self.conv2(y)) + self.shortcut(x), inplace=True)


class AutoEncoder(nn.Module):
    """F_A: (B, 4, R, R) -> latent (B, 32) -> reconstruction (B, 4, 64, 64) in [0, 1]. Frames larger than
    64 x 64 are area-averaged to 64 first (the reconstruction target is that frame)."""

    WIDTHS = (16, 32, 64, 128)

    def __init__(self, latent: int = 32, size: int = 64) -> None:
        super().__init__()
        self.latent_dim, self.size = int(latent), int(size)
        w = self.WIDTHS
        self.stem = _conv(4, w[0], 3, 2)  # 64 -> 32
        stages, cin = [], w[0]
        for i, cout in enumerate(w):
            stages += [BasicBlock(cin, cout, 1 if i == 0 else 2), BasicBlock(cout, cout, 1)]
            cin = cout
        self.encoder = nn.Sequential(*stages)  # 32 -> 4
        self.to_latent = nn.Linear(w[-1], self.latent_dim)
        self.from_latent = nn.Linear(self.latent_dim, w[-1] * 4 * 4)
        ups, cin = [], w[-1]
        for cout in (*w[::-1][1:], 16):  # 4 -> 8 -> 16 -> 32 -> 64
            ups += [nn.Upsample(scale_factor=2, mode="nearest"), _conv(cin, cout, 3, 1)]
            cin = cout
        self.decoder = nn.Sequential(*ups, nn.Conv2d(cin, 4, 3, 1, 1))

    def target(self, x: torch.Tensor) -> torch.Tensor:
        """The frame the decoder reconstructs: ``x`` at 64 x 64."""
        return x if x.shape[-1] == self.size else F.adaptive_avg_pool2d(x, self.size)

    def encode(self, x: torch.Tensor) -> torch.Tensor:
        h = self.encoder(self.stem(self.target(x)))
        return self.to_latent(h.mean(dim=(2, 3)))

    def decode(self, z: torch.Tensor) -> torch.Tensor:
        h = self.from_latent(z).view(z.shape[0], self.WIDTHS[-1], 4, 4)
        return torch.sigmoid(self.decoder(h))

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.decode(self.encode(x))
