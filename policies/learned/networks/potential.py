"""The potential network (`policies.learned.potential`): a small U-Net from the agent's egocentric map channels to
the object and area potentials at every cell, read at the frontiers by HTP's ``potential`` scorer.

The episodes place objects by geometry alone (every one within the level's goal range of the goal, no room
semantics), so what the network must relate is where a cell lies from the agent, the start, the goal and the
objects seen, often 20 m and more apart: further than its convolutions see. It is given that geometry
directly: four planes computed from the input's own marker channels (no data change), each cell's distance to
the agent (the crop's centre), to the start, to the goal and to the nearest object seen, in half-crops
(`DISTANCE_SCALE`; `ABSENT` where the marker is not in the crop).

A stride-2 stem (to 0.8 m cells), then three resolutions (64, 32, 16 cells; the bottleneck sees about 30 m
around each cell), each two 3 x 3 convolutions with batch norm and ReLU, skip connections, a 1 x 1 head,
bilinear upsampling to the input's cells and a sigmoid (both potentials lie in [0, 1]). About 0.1 M
parameters at ``width`` 16, about 110 M multiply-adds a map: a few milliseconds on one CPU core.
"""

from __future__ import annotations

import torch
from torch import nn
from torch.nn import functional as F

from policies.learned.potential import CHANNELS

MARKERS = ("start", "goal")  # single 3 x 3 dots: their centroid
NEAREST = ("objects_seen",)  # several dots: the nearest marked cell
GEOMETRY = 4  # the agent's, the start's, the goal's and the nearest seen object's distance planes
ABSENT = 1.5  # the distance plane of a marker outside the crop (beyond a half-crop in most directions)


def _block(cin: int, cout: int) -> nn.Sequential:
    return nn.Sequential(
        nn.Conv2d(cin, cout, 3, padding=1, bias=False),
        nn.BatchNorm2d(cout),
        nn.ReLU(inplace=True),
        nn.Conv2d(cout, cout, 3, padding=1, bias=False),
        nn.BatchNorm2d(cout),
        nn.ReLU(inplace=True),
    )


def distance_planes(x: torch.Tensor) -> torch.Tensor:
    """(B, `GEOMETRY`, H, W): each cell's distance, in half-crops, to the agent (the centre), the start, the goal
    and the nearest object seen, from the marker channels of ``x`` (B, `CHANNELS`, H, W); `ABSENT` where a
    marker is not in the crop."""
    b, _, h, w = x.shape
    rows = torch.arange(h, dtype=x.dtype, device=x.device).view(1, h, 1)
    cols = torch.arange(w, dtype=x.dtype, device=x.device).view(1, 1, w)
    half = 0.5 * h
    planes = [torch.hypot(rows - (h - 1) / 2, cols - (w - 1) / 2).expand(b, h, w) / half]
    for name in MARKERS:
        m = x[:, CHANNELS.index(name)]
        mass = m.sum(dim=(1, 2))
        cy = (m * rows).sum(dim=(1, 2)) / mass.clamp(min=1e-6)
        cx = (m * cols).sum(dim=(1, 2)) / mass.clamp(min=1e-6)
        d = torch.hypot(rows - cy.view(b, 1, 1), cols - cx.view(b, 1, 1)) / half
        planes.append(torch.where(mass.view(b, 1, 1) > 0, d, torch.full_like(d, ABSENT)))
    grid = torch.stack(torch.meshgrid(rows.view(-1), cols.view(-1), indexing="ij"), dim=-1).view(-1, 2)
    for name in NEAREST:
        m = x[:, CHANNELS.index(name)]
        out = torch.full((b, h, w), ABSENT, dtype=x.dtype, device=x.device)
        for i in range(b):
            cells = torch.nonzero(m[i] > 0).to(x.dtype)
            if len(cells):
                out[i] = torch.cdist(grid, cells).min(dim=1).values.view(h, w) / half
        planes.append(out)
    return torch.stack(planes, dim=1).clamp(max=ABSENT)


class PotentialNet(nn.Module):
    """(B, C, H, W) map channels -> (B, 2, H, W) potentials in [0, 1] (H, W divisible by 8).

    :param in_channels: the input channels (`policies.learned.potential.CHANNELS`).
    :param width: channels after the stem (doubled at each of the two coarser levels).
    :param outputs: the potentials predicted (`policies.learned.potential.OUTPUTS`).
    """

    def __init__(self, in_channels: int = len(CHANNELS), width: int = 16, outputs: int = 2) -> None:
        super().__init__()
        if in_channels != len(CHANNELS):
            raise ValueError(f"the potential network reads the {len(CHANNELS)} map channels, not {in_channels}")
        w = int(width)
        self.stem = nn.Sequential(
            nn.Conv2d(in_channels + GEOMETRY, w, 3, stride=2, padding=1, bias=False),
            nn.BatchNorm2d(w),
            nn.ReLU(inplace=True),
        )
        self.enc1 = _block(w, w)
        self.enc2 = _block(w, 2 * w)
        self.mid = _block(2 * w, 4 * w)
        self.up2 = nn.ConvTranspose2d(4 * w, 2 * w, 2, stride=2)
        self.dec2 = _block(4 * w, 2 * w)
        self.up1 = nn.ConvTranspose2d(2 * w, w, 2, stride=2)
        self.dec1 = _block(2 * w, w)
        self.head = nn.Conv2d(w, outputs, 1)
        self.pool = nn.MaxPool2d(2)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        e1 = self.enc1(self.stem(torch.cat([x, distance_planes(x)], dim=1)))
        e2 = self.enc2(self.pool(e1))
        m = self.mid(self.pool(e2))
        d2 = self.dec2(torch.cat([self.up2(m), e2], dim=1))
        d1 = self.dec1(torch.cat([self.up1(d2), e1], dim=1))
        out = F.interpolate(self.head(d1), size=x.shape[-2:], mode="bilinear", align_corners=False)
        return torch.sigmoid(out)
