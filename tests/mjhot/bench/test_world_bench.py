"""The benchmark's plumbing (JSON shape, raw-MuJoCo side by side); its figures are not asserted here."""

from mjhot.bench.world import bench_env_steps, bench_generation, validate_houses


def test_env_step_benchmark_reports_env_and_raw_side_by_side():
    out = bench_env_steps("small", seed=0, resolution=64, steps=12)
    for kind in ("forward", "turn"):
        row = out[kind]
        assert row["env_step_ms"] > 0 and row["raw_mujoco_ms"] > 0 and row["ratio"] > 0
        assert row["substeps_median"] > 10
    assert out["rgbd_render"]["one_pass_ms"] > 0 and out["rgbd_render"]["two_passes_ms"] > 0


def test_generation_benchmark_and_validation_mode():
    gen = bench_generation(repeats=1, seed=0)
    assert set(gen) == {"small", "medium", "large"} and gen["large"]["total_ms"] > 0
    summary = validate_houses(2, sizes=["small"], workers=1, rays=50)
    assert summary["small"]["houses"] == 2 and summary["small"]["failed"] == 0
