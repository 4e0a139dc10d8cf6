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
    from policies.report import results as rf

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


def _row(ks, agent: str, k: int, success: float, commit: str) -> dict:
    return {
        "agent": agent,
        "label": ks.AGENTS[agent][0],
        "k": k,
        "episodes": 25,
        "success": success,
        "spl": success / 2,
        "commit": commit,
        "resumed": False,
    }


def test_an_invocation_adds_its_cells_to_the_sweep_and_keeps_each_ones_code(ks, tmp_path) -> None:
    """A second invocation adds a K and replaces a cell it reran; the first one's command and code stay with
    the cells it still holds, and the top level names the oldest code."""
    from policies.report import results as rf

    first_rows = [_row(ks, a, k, 60.0, "a" * 40) for a in ("gcn", "nearest") for k in (4, 8)]
    # A sweep written before invocations were recorded: its top level is its one invocation.
    legacy = {
        "command": "first",
        "commit": "a" * 40,
        "code_id": "old",
        "when": "w1",
        "machine": "m",
        "python": "3.11",
        "stride": 8,
        "rows": first_rows,
        "resumed": True,
        "seconds": 10.0,
    }
    second_rows = [
        _row(ks, "gcn", 6, 50.0, "b" * 40),
        _row(ks, "nearest", 6, 40.0, "b" * 40),
        _row(ks, "gcn", 8, 30.0, "b" * 40),
    ]
    second = {
        "command": "second",
        "commit": "b" * 40,
        "code_id": "new",
        "when": "w2",
        "machine": "m",
        "python": "3.11",
        "resumed": False,
        "seconds": 5.0,
        "cells": ks.cells(second_rows),
    }
    merged = ks.merge(legacy, second_rows, second, 8, tmp_path / "sweep.json")
    cells = {(r["agent"], r["k"]): r for r in merged["rows"]}
    assert sorted(cells) == sorted((a, k) for a in ("gcn", "nearest") for k in (4, 6, 8))
    assert cells["gcn", 8]["success"] == 30.0 and cells["gcn", 8]["commit"] == "b" * 40  # replaced
    assert cells["nearest", 8]["commit"] == "a" * 40  # kept
    assert [r["agent"] for r in merged["rows"]][:3] == ["gcn"] * 3  # the agents' order, K within
    assert merged["code_id"] == "old" and merged["command"] == "first"  # the oldest code
    assert merged["resumed"] and merged["seconds"] == 15.0
    first = merged["invocations"][0]
    assert first["command"] == "first" and ["gcn", 8] not in first["cells"] and ["gcn", 4] in first["cells"]
    # An invocation all of whose cells were rerun is dropped; the oldest left is then the top level.
    third_rows = [_row(ks, a, k, 70.0, "c" * 40) for a in ("gcn", "nearest") for k in (4, 8)]
    third = {**second, "command": "third", "code_id": "newest", "cells": ks.cells(third_rows)}
    again = ks.merge(merged, third_rows, third, 8, tmp_path / "sweep.json")
    assert [inv["command"] for inv in again["invocations"]] == ["second", "third"]
    assert again["code_id"] == "new"
    block = rf.k_sweep_block(again)
    assert "`second`" in block and "`third`" in block and "| agent | K = 4 | K = 6 | K = 8 |" in block
    assert f"| {ks.AGENTS['nearest'][0]} | 70 / 35.0 | 40 / 20.0 | 70 / 35.0 |" in block
    fresh = ks.merge(None, third_rows, third, 8, tmp_path / "sweep.json")  # a first sweep, or --fresh
    assert fresh["invocations"] == [third] and fresh["code_id"] == "newest" and len(fresh["rows"]) == 4
    with pytest.raises(ValueError, match="--stride 8, not 4"):
        ks.merge(again, third_rows, third, 4, tmp_path / "sweep.json")
