"""The benchmark runs end to end (tiny sizes), reports every figure as JSON-ready numbers, and the figures have
the sizes a correct benchmark gives on 900 x 500-cell maps: bands wide enough for a loaded 2-core machine
(speed targets are measured by ``python -m planners.bench``, not asserted here)."""

from __future__ import annotations

import json
import math

import pytest

from planners.bench import run_benchmark


@pytest.mark.slow  # a benchmark end to end: `python -m planners.bench` itself is how its figures are made
def test_run_benchmark_small() -> None:
    out = run_benchmark(seed=1, queries_per_map=2, mapping_frames=1)
    json.dumps(out)  # serialisable
    assert out["astar"]["query_ms"]["n"] == 4
    assert out["ompl"]["query_ms"]["n"] + out["ompl"]["failures"] == 4
    assert len(out["ompl"]["roadmap_build_s"]) == 2
    for section, key in (
        ("astar", "query_ms"),
        ("ompl", "query_ms"),
        ("frontiers", "ms"),
        ("mapping", "ms_per_256_frame"),
    ):
        stats = out[section][key]
        assert math.isfinite(stats["median"]) and stats["median"] > 0 and stats["p95"] >= stats["median"]
    # A full A* search over a 450k-cell map for a >= 15 m query: tens of ms here, never microseconds or seconds.
    assert 1.0 <= out["astar"]["query_ms"]["median"] <= 2000.0, out["astar"]
    assert all(1.0 <= ms <= 20_000.0 for ms in out["astar"]["setup_ms"]), out["astar"]
    # An OMPL query reuses the roadmap built once per map (1.3 s measured): it must cost less than that build,
    # or the build leaked into the per-query figure.
    ompl = out["ompl"]
    assert 0.1 <= ompl["query_ms"]["median"] <= 2000.0, ompl
    assert all(0.01 <= s <= 60.0 for s in ompl["roadmap_build_s"]), ompl
    assert ompl["query_ms"]["median"] < 1000.0 * min(ompl["roadmap_build_s"]), ompl
    # Both planners simplify their paths: OMPL's length is within a few % of A*'s (0.99-1.0 measured).
    ratios = ompl["length_ratio_vs_astar"]
    assert 0.9 <= ratios["p0"] <= ratios["p50"] <= ratios["p100"] <= 1.3, ratios
    assert out["frontiers"]["clusters"] > 0
    assert 0.1 <= out["frontiers"]["ms"]["median"] <= 1000.0, out["frontiers"]
    # Mapping one 256x256 depth frame (stride 2): about 1 ms measured, well under a second.
    assert 0.01 <= out["mapping"]["ms_per_256_frame"]["median"] <= 500.0, out["mapping"]
