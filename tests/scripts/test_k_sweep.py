"""scripts/k_sweep.py: its agents are the GCN variant and the A.1 ablations over it, and its results render
to the README's table and figures."""

from __future__ import annotations

import numpy as np
import pytest

from tests.scripts.load import load_script


@pytest.fixture
def ks():
    return load_script("k_sweep")


def test_each_ablation_is_the_gcn_variant_with_its_preset(ks) -> None:
    """An ablation differs from the full agent by its A.1 preset's settings alone (random exploration
    replaces the scorer, so it keeps none of the GCN's), and every agent's config is one HTP accepts."""
    from policies.htp.config import PRESETS, HTPConfig

    full = ks.AGENTS["gcn"][1]
    assert full["scorer"] == "gcn" and "closeness" not in full  # the GCN's training composition: colour, servo
    for name in ("no_graph", "random_closeness", "random_object_nav"):
        assert ks.AGENTS[name][1] == {**full, **PRESETS[name]}
    assert ks.AGENTS["random_exploration"][1] == PRESETS["random_exploration"]
    for _, config in ks.AGENTS.values():
        HTPConfig.from_dict(config)


def test_rows_render_to_a_table_and_two_figures(ks, tmp_path) -> None:
    rf = load_script("readme_figures")
    rows = [
        {"agent": a, "label": ks.AGENTS[a][0], "k": k, "episodes": 25, "success": s, "spl": s / 2}
        for a, base in (("gcn", 80.0), ("no_graph", 40.0))
        for k, s in ((4, base), (8, base / 2))
    ]
    figures = ks.plot(rows, tmp_path / "sweep")
    assert [p.name for p in figures] == ["sweep_success.png", "sweep_spl.png"]
    import cv2

    images = [cv2.imread(str(p)) for p in figures]
    assert all(im is not None and im.shape == (360, 640, 3) for im in images)
    # plot_curves' frame: 50 px left, 20 right, 20 top, 40 bottom; x from 0 to K = 8, y from 0 to 100. The
    # first agent's point at K = 4 is drawn in its colour (RGB (200, 60, 30)) at 80% and at SPL 40.
    x = round(50 + 4 / 8 * (640 - 70))
    first = np.array([30, 60, 200])  # BGR, as OpenCV reads it
    for image, value in zip(images, (80.0, 40.0), strict=True):
        y = round(360 - 40 - value / 100 * (360 - 60))
        patch = image[y - 1 : y + 2, x - 1 : x + 2].reshape(-1, 3).astype(int)
        assert (np.abs(patch - first).sum(axis=1) < 40).any(), (value, patch)
    assert ks.test_set(4, tmp_path) == "standard"  # K = 4 is the shipped set itself
    block = rf.k_sweep_block(
        {"command": "c", "machine": "m", "when": "w", "commit": "0" * 40, "stride": 8, "rows": rows}
    )
    assert "| agent | K = 4 | K = 8 |" in block
    assert f"| {ks.AGENTS['no_graph'][0]} | 40 / 20.0 | 20 / 10.0 |" in block
