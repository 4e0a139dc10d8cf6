"""The decision-time benchmark runs and reports what it promises (the timing target is checked by running
it, not here: timed tests are noisy)."""

from __future__ import annotations

import json

import pytest

from policies.htp.bench import run_benchmark


@pytest.mark.slow
def test_benchmark_reports_agent_and_simulator_times() -> None:
    out = run_benchmark(houses=1, steps=40, agents=["htp-nearest", "htp-cnn"])
    json.dumps(out)
    assert list(out["agents"]) == ["htp-nearest", "htp-cnn"]
    assert "scorer cnn, closeness cnn" in out["setup"]["agents"]["htp-cnn"]
    for row in out["agents"].values():
        assert row["agent_call_ms"]["n"] == 40 and row["env_step_ms"]["n"] == 40
        assert row["agent_call_ms"]["median"] > 0 and row["agent_over_env_median"] > 0
        assert {"perception", "mapping", "graph", "frontiers", "scoring", "acting"} <= set(row["stages_ms"])
        assert row["episodes"][0]["house"].startswith("large/")


def test_only_htp_variants_are_timed() -> None:
    with pytest.raises(ValueError, match="'nomap' is not one: choose from"):
        run_benchmark(agents=["nomap"])
