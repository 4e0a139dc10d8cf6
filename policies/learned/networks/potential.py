"""The potential network (`policies.learned.potential`): a small U-Net from the agent's egocentric map channels to
the object and area potentials at every cell, read at the frontiers by HTP's ``potential`` scorer.

Three resolutions (128, 64, 32 cells of 0.4 m; the bottleneck sees about 13 m around each cell), each two 3 x 3
convolutions with batch norm and ReLU, skip connections, and a 1 x 1 head with a sigmoid (both potentials lie in
[0, 1]). About 0.12 M parameters at ``width`` 16: a few milliseconds a map on one CPU core.
"""

from __future__ import annotations

import torch
from torch import nn


def _block(cin: int, cout: int) -> nn.Sequential:
    return nn.Sequential(
        nn.Conv2d(cin, cout, 3, padding=1, bias=False),
        nn.BatchNorm2d(cout),
        nn.ReLU(inplace=True),
        nn.Conv2d(cout, cout, 3, padding=1, bias=False),
        nn.BatchNorm2d(cout),
        nn.ReLU(inplace=True),
    )


class PotentialNet(nn.Module):
    """(B, C, H, W) map channels -> (B, 2, H, W) potentials in [0, 1] (H, W divisible by 4).

    :param in_channels: the input channels (`policies.learned.potential.CHANNELS`).
    :param width: channels at full resolution (doubled at each of the two coarser levels).
    :param outputs: the potentials predicted (`policies.learned.potential.OUTPUTS`).
    """

    def __init__(self, in_channels: int = 10, width: int = 16, outputs: int = 2) -> None:
        super().__init__()
        w = int(width)
        self.enc1 = _block(in_channels, w)
        self.enc2 = _block(w, 2 * w)
        self.mid = _block(2 * w, 4 * w)
        self.up2 = nn.ConvTranspose2d(4 * w, 2 * w, 2, stride=2)
        self.dec2 = _block(4 * w, 2 * w)
        self.up1 = nn.ConvTranspose2d(2 * w, w, 2, stride=2)
        self.dec1 = _block(2 * w, w)
        self.head = nn.Conv2d(w, outputs, 1)
        self.pool = nn.MaxPool2d(2)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        e1 = self.enc1(x)
        e2 = self.enc2(self.pool(e1))
        m = self.mid(self.pool(e2))
        d2 = self.dec2(torch.cat([self.up2(m), e2], dim=1))
        d1 = self.dec1(torch.cat([self.up1(d2), e1], dim=1))
        return torch.sigmoid(self.head(d1))
