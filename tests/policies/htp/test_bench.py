"""The decision-time benchmark runs and reports what it promises (the timing target is checked by running
it, not here: timed tests are noisy)."""

from __future__ import annotations

import json

import pytest

from policies.htp.bench import run_benchmark


@pytest.mark.slow
def test_benchmark_reports_agent_and_simulator_times() -> None:
    out = run_benchmark(houses=1, steps=40)
    json.dumps(out)
    assert out["agent_call_ms"]["n"] == 40 and out["env_step_ms"]["n"] == 40
    assert out["agent_call_ms"]["median"] > 0
    assert {"perception", "mapping", "graph", "frontiers", "scoring", "acting"} <= set(out["stages_ms"])
    assert out["episodes"][0]["house"].startswith("large/")
