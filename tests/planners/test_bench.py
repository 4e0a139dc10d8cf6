"""The benchmark runs end to end (tiny sizes) and reports every figure as JSON-ready numbers."""

from __future__ import annotations

import json
import math

from planners.bench import run_benchmark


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
    ratios = out["ompl"]["length_ratio_vs_astar"]
    assert 0.5 < ratios["p0"] <= ratios["p50"] <= ratios["p100"] < 2.0
    assert out["frontiers"]["clusters"] > 0
