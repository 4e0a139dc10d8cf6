"""The task benchmark's Long-HOT step against bare MuJoCo (interleaved, as the world benchmark's) and its reset
times have the sizes a correct benchmark must give, in bands wide enough for a loaded 2-core machine. Speed
targets are measured by `mjhot bench task`, not asserted here."""

from __future__ import annotations

import pytest

from mjhot.bench.task import bench_task_env

STEPS = 40


@pytest.mark.slow  # a benchmark end to end: `mjhot bench task` itself is how its figures are made
def test_longhot_step_against_raw_and_resets() -> None:
    out = bench_task_env(STEPS)
    steps = out["steps_256"]
    assert steps["forward"]["n"] + steps["turn"]["n"] == STEPS
    for kind in ("forward", "turn"):
        row = steps[kind]
        # The env does the raw substeps and render plus Python (about 1.1-1.2x at 256x256 in a large house).
        assert 0.5 <= row["ratio"] <= 3.0, row
        assert row["ratio_iqr"] < 1.0, row  # paired steps: their ratios spread little
        assert 20 <= row["substeps_median"] <= 300 and row["raw_substeps_median"] == row["substeps_median"], row
        assert 0.1 <= row["raw_mujoco_ms"] <= 1000 and 0.1 <= row["env_step_ms"] <= 1000, row
    assert steps["substeps_mispredicted"] == 0
    check = steps["frame_check"]
    assert check["rgb_max_abs_diff"] <= 2 and check["depth_max_abs_diff_m"] <= 1e-3, check
    # A reset in the same house re-places the robot and props (milliseconds); a new large house generates and
    # compiles one (about a second): two orders of magnitude apart, asserted as one.
    assert 10 * out["reset_same_house_ms"] < out["reset_new_large_house_ms"], out
    assert 0.1 <= out["reset_same_house_ms"] <= 2000, out
    assert 0.1 <= out["first_step_with_shaping_ms"] <= 5000, out
