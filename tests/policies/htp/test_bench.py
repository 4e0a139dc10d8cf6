"""The decision-time benchmark runs and reports what it promises (the timing target is checked by running
it, not here: timed tests are noisy)."""

from __future__ import annotations

import json

import pytest

from policies.htp.bench import _frame_networks, _time_networks, run_benchmark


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
    nearest, cnn = out["agents"]["htp-nearest"], out["agents"]["htp-cnn"]
    assert nearest["networks_ms"] == {} and nearest["networks_floor_ms"] == 0.0
    assert set(cnn["networks_ms"]) == {"input", "closeness", "exploration"} and cnn["networks_ms"]["input"]["n"] == 4
    assert 0 < cnn["networks_floor_over_env"] and cnn["networks_floor_ms"] < cnn["agent_call_ms"]["max"]


def test_only_htp_variants_are_timed() -> None:
    with pytest.raises(ValueError, match="'nomap' is not one: choose from"):
        run_benchmark(agents=["nomap"])


def test_the_networks_a_variant_runs_every_frame_are_timed_alone() -> None:
    """F_O for the learned closeness, the exploration CNN for HTP-CNN, F_A only where the scorer reads node
    features (HTP-GCN); none for the colour variant."""
    import numpy as np

    from mjhot.agents import make_agent

    runs = {name: set(_frame_networks(make_agent(name, {"seed": 0}))) for name in ("htp-nearest", "htp-cnn", "htp-gcn")}
    assert runs == {
        "htp-nearest": set(),
        "htp-cnn": {"closeness", "exploration"},
        "htp-gcn": {"closeness", "autoencoder"},
    }
    rng = np.random.default_rng(0)
    frames = [(rng.integers(0, 256, (96, 96, 3), dtype=np.uint8), rng.uniform(0, 9, (96, 96))) for _ in range(3)]
    timed = _time_networks(_frame_networks(make_agent("htp-gcn", {"seed": 0})), frames)
    assert set(timed) == {"input", "closeness", "autoencoder"}
    assert all(v["n"] == 3 and v["median"] > 0 for v in timed.values())
    assert _time_networks({}, frames) == {}
