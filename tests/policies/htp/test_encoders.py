"""HTP's colour-histogram encoder leaves missing depth (0.0 or NaN) out of its depth features."""

import numpy as np

from policies.htp.encoders import ColourHistogramEncoder


def test_missing_depth_does_not_read_as_near():
    enc = ColourHistogramEncoder(max_depth=8.0)
    rgb = np.full((64, 64, 3), 120, np.uint8)
    depth = np.full((64, 64), 4.0, np.float32)
    full = enc.encode(rgb, depth)
    assert np.allclose(full[-4:], 0.5)
    holes = depth.copy()
    holes[np.random.default_rng(0).random(depth.shape) < 0.3] = 0.0
    holes[0, 0] = np.nan
    assert np.allclose(enc.encode(rgb, holes), full)  # the same features, not pulled toward 0 ("near")
    blind = depth.copy()
    blind[:32, :32] = 0.0  # a quadrant with no return at all reads as far
    assert np.allclose(enc.encode(rgb, blind)[-4:], [1.0, 0.5, 0.5, 0.5])
