"""The world benchmark's figures have the sizes a correct benchmark must give, relative to each other, in bands
wide enough for a loaded 2-core machine (``pytest -n 2`` beside other work). Speed targets are measured by
`mjhot bench world`, not asserted here.

Both GL contexts live at once during the interleaved env/raw run: the frames must show each side rendered in its
own context, the environment after bare renders and after a bare context was freed included."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from mjhot.bench.world import (
    _make_env_gl_current,
    _RawRenderer,
    bench_env_steps,
    bench_generation,
    median_ci95,
    paired_ratio_stats,
    steps_against_raw,
    validate_houses,
)
from mjhot.env import make_roam_env
from mjhot.robot import CameraConfig

STEPS = 60  # about 36 FORWARD and 24 TURN samples: enough for a median of paired ratios within a wide band
RES = 64


@pytest.fixture(scope="module")
def env_steps() -> dict:
    return bench_env_steps("small", seed=0, resolution=RES, steps=STEPS)


def _small_env(seed: int = 0):
    env = make_roam_env(seed, "small", camera=CameraConfig(width=RES, height=RES), max_steps=10**9)
    env.reset()
    return env


def _raw_frame(raw: _RawRenderer, physics) -> tuple[np.ndarray, np.ndarray]:
    """A bare render of the environment's current state (its own MjData), then the env's context back."""
    model = raw.model
    spec = mujoco.mjtState.mjSTATE_INTEGRATION
    state = np.empty(mujoco.mj_stateSize(model, spec))
    mujoco.mj_getState(model, physics.data.ptr, state, spec)
    data = mujoco.MjData(model)
    mujoco.mj_setState(model, data, state, spec)
    mujoco.mj_forward(model, data)
    raw.one_pass(data)
    _make_env_gl_current(physics)
    rgb, depth = raw.frame()
    return rgb.copy(), depth.copy()


def _assert_same_frame(a: tuple[np.ndarray, np.ndarray], b: tuple[np.ndarray, np.ndarray]) -> None:
    assert np.abs(a[0].astype(np.int16) - b[0].astype(np.int16)).max() <= 2
    assert np.abs(a[1] - b[1]).max() <= 1e-3
    assert a[0].std() > 5.0  # a real view of the house, not a blank or uninitialised buffer


def test_env_step_costs_the_raw_work_plus_some_python(env_steps) -> None:
    n = 0
    for kind in ("forward", "turn"):
        row = env_steps[kind]
        n += row["n"]
        # Paired per-move ratios: the env does the raw substeps and render plus Python. Under 0.5 the env would
        # skip work the raw side does (or the raw side do more); over 3 the env would do far more (a second
        # render, a missing replay on the raw side).
        assert 0.5 <= row["ratio"] <= 3.0, row
        assert 0.5 <= row["ratio_of_medians"] <= 3.0, row
        # Paired steps cost alike on both sides: their ratios spread far less than the steps' own times do.
        assert row["ratio_iqr"] < 1.0, row
        # A 0.25 m move or a 30 degree turn at 100 Hz settles in tens of substeps, at most the drive's 300 (+1).
        assert 20 <= row["substeps_median"] <= 300, row
        assert row["raw_substeps_median"] == row["substeps_median"], row  # the raw side replays as many
        # Orders of magnitude of a 64x64 step in a small house: milliseconds, not microseconds or seconds.
        assert 0.05 <= row["raw_mujoco_ms"] <= 500 and 0.05 <= row["env_step_ms"] <= 500, row
    assert n == STEPS and env_steps["forward"]["n"] > env_steps["turn"]["n"] > 0  # 60% FORWARD
    assert env_steps["substeps_mispredicted"] == 0  # the raw side replays exactly the env's substep count


def test_interleaved_frames_are_the_same_on_both_sides(env_steps) -> None:
    check = env_steps["frame_check"]
    assert check["frames"] == 8
    assert check["rgb_max_abs_diff"] <= 2 and check["depth_max_abs_diff_m"] <= 1e-3, check
    assert check["env_rgb_mean_std"] > 5.0, check


def test_one_rgbd_pass_against_two_and_dm_control(env_steps) -> None:
    rr = env_steps["rgbd_render"]
    # Two passes update the scene and render twice: close to 2x one pass (1.9 measured), never near 1x.
    assert 1.2 <= rr["two_over_one"] <= 3.0, rr
    assert rr["two_over_one_p25"] <= rr["two_over_one"] <= rr["two_over_one_p75"]
    assert 1.2 <= rr["two_over_one_of_medians"] <= 3.0, rr
    assert rr["two_passes_ms"] > 0.8 * rr["one_pass_ms"]
    # dm_control's stock RGB + depth builds a scene per call and renders twice (about 8x measured).
    assert rr["dm_control_rgb_plus_depth_ms"] > rr["one_pass_ms"], rr
    # A raw replay is substeps plus one pass, so it costs more than the pass alone.
    assert env_steps["forward"]["raw_mujoco_ms"] > rr["one_pass_ms"], (env_steps["forward"], rr)


def test_env_renders_right_beside_a_live_bare_context() -> None:
    env = _small_env(seed=1)
    physics, camera = env.physics, env.task.robot.camera
    spec = mujoco.mjtState.mjSTATE_INTEGRATION
    start = np.empty(mujoco.mj_stateSize(physics.model.ptr, spec))
    mujoco.mj_getState(physics.model.ptr, physics.data.ptr, start, spec)
    before = camera.render(physics)  # rendered before any bare context exists
    before = (before.rgb.copy(), before.depth.copy())
    out, _, raw = steps_against_raw(env, RES, steps=16, seed=1, warmup=2, frame_checks=4)
    try:
        assert out["frame_check"]["rgb_max_abs_diff"] <= 2, out["frame_check"]
        # The env's frame of a state it showed before the bare renders, now rendered after them: unchanged.
        mujoco.mj_setState(physics.model.ptr, physics.data.ptr, start, spec)
        mujoco.mj_forward(physics.model.ptr, physics.data.ptr)
        again = camera.render(physics)
        _assert_same_frame((again.rgb, again.depth), before)
        # And a bare render of that state, right after, is the same frame.
        _assert_same_frame(_raw_frame(raw, physics), before)
        # A bare render in between does not leak into the env's next frame.
        env.step(0)
        ts = env.step(1)
        env_frame = (ts.observation["robot/rgb"].copy(), ts.observation["robot/depth"].copy())
        _assert_same_frame(_raw_frame(raw, physics), env_frame)
    finally:
        env.close()
        raw.close()


def test_env_renders_its_own_scene_after_bare_renders_of_another_house() -> None:
    # dm_control believes its context is still current after a bare render; unless the benchmark makes it current
    # again, the env draws its scene with the bare context's GL objects: here another house's, a wrong frame.
    other = make_roam_env(5, "medium", camera=CameraConfig(width=RES, height=RES), max_steps=10**9)  # not rendered
    env = _small_env(seed=4)
    raw = None
    try:
        physics, camera = env.physics, env.task.robot.camera
        spec = mujoco.mjtState.mjSTATE_INTEGRATION
        start = np.empty(mujoco.mj_stateSize(physics.model.ptr, spec))
        mujoco.mj_getState(physics.model.ptr, physics.data.ptr, start, spec)
        before = camera.render(physics)
        before = (before.rgb.copy(), before.depth.copy())
        model = other.physics.model.ptr
        raw = _RawRenderer(model, other.task.robot.camera.camera_name, RES, RES)
        _make_env_gl_current(physics)
        data = mujoco.MjData(model)
        mujoco.mj_forward(model, data)
        for _ in range(2):
            raw.one_pass(data)
            _make_env_gl_current(physics)
            env.step(0)
        mujoco.mj_setState(physics.model.ptr, physics.data.ptr, start, spec)
        mujoco.mj_forward(physics.model.ptr, physics.data.ptr)
        again = camera.render(physics)
        _assert_same_frame((again.rgb, again.depth), before)
    finally:
        env.close()
        other.close()
        if raw is not None:
            raw.close()


def test_closing_env_then_raw_leaves_later_envs_rendering_right() -> None:
    # The order the benchmarks close in: the env first, then the bare context (freeing it releases the
    # thread's current EGL context). Environments made afterwards in the same process must render correctly.
    env = _small_env(seed=2)
    _, _, raw = steps_against_raw(env, RES, steps=4, seed=2, warmup=0, frame_checks=0)
    env.close()
    raw.close()
    env = _small_env(seed=3)
    physics = env.physics
    raw = _RawRenderer(physics.model.ptr, env.task.robot.camera.camera_name, RES, RES)
    _make_env_gl_current(physics)
    try:
        ts = env.step(0)
        env_frame = (ts.observation["robot/rgb"].copy(), ts.observation["robot/depth"].copy())
        _assert_same_frame(_raw_frame(raw, physics), env_frame)
    finally:
        env.close()
        raw.close()


def test_paired_ratio_stats_pairs_samples() -> None:
    # A 1.25x env cost under a load that drifts 10x over the run: each pair sees the same load, so the median of
    # per-pair ratios is exact, with a zero-width spread and interval, while each side's own spread is wide.
    rng = np.random.default_rng(0)
    raw = np.geomspace(1e-3, 1e-2, 201) * rng.uniform(0.9, 1.1, 201)
    stats = paired_ratio_stats(list(1.25 * raw), list(raw))
    assert stats["ratio"] == stats["median_of_ratios"] == 1.25
    assert stats["ratio_p25"] == stats["ratio_p75"] == 1.25 and stats["ratio_ci95"] == [1.25, 1.25]
    assert stats["n"] == 201 and stats["raw_mujoco_p25_ms"] < stats["raw_mujoco_ms"] < stats["raw_mujoco_p75_ms"]
    lo, hi = median_ci95(np.arange(100.0))
    assert 38 <= lo < 49.5 < hi <= 61  # ranks about n/2 -/+ sqrt(n)


def test_generation_benchmark_and_validation_mode() -> None:
    gen = bench_generation(repeats=3, seed=0)
    assert set(gen) == {"small", "medium", "large"}
    small, large = gen["small"], gen["large"]
    # A large house (20+ rooms, 3-4x the geoms) takes longer to generate and compile than a small one (3.6x
    # measured); any of them well under the 2 s target's order of magnitude on a loaded machine.
    assert large["total_ms"] > small["total_ms"], gen
    assert large["last_house"]["geoms"] > 2 * small["last_house"]["geoms"]
    assert large["last_house"]["rooms"] > small["last_house"]["rooms"]
    for row in gen.values():
        assert 1.0 <= row["total_ms"] <= 10_000, row
    summary = validate_houses(2, sizes=["small"], workers=1, rays=50)
    assert summary["small"]["houses"] == 2 and summary["small"]["failed"] == 0


@pytest.mark.slow
def test_size_scaling_reports_every_size_and_culls_the_large_house() -> None:
    from mjhot.bench.world import bench_size_scaling

    out = bench_size_scaling(48, steps=12, seed=0, warmup=2, render_pairs=4)
    geoms = [out[s]["geoms"] for s in ("small", "medium", "large")]
    assert geoms == sorted(geoms) and geoms[2] > 2 * geoms[0], geoms
    for s in ("small", "medium", "large"):
        row = out[s]
        for key in ("forward_step_ms", "turn_step_ms", "frame_culled_ms", "frame_full_ms"):
            assert 0.05 <= row[key] <= 500, (s, row)  # milliseconds, not microseconds or seconds
        assert row["forward_step_ms"] > row["frame_culled_ms"] * 0.5, row  # a step renders one frame and more
    # Standing in one room of a large house, most of its geoms are out of sight.
    assert out["large"]["geoms_culled_at_last_pose"] > out["large"]["geoms"] // 3, out["large"]
    for kind in ("forward", "turn"):
        assert 0.3 <= out[f"large_over_small_{kind}"] <= 5.0, out


@pytest.mark.slow
def test_visuals_benchmark_times_both_looks_of_one_house() -> None:
    from mjhot.bench.world import bench_visuals

    out = bench_visuals(48, steps=12, seed=0, size="small", render_pairs=4)
    for look in ("flat", "realistic"):
        for key in ("forward_step_ms", "turn_step_ms", "frame_ms"):
            assert 0.05 <= out[look][key] <= 500, (look, out[look])
    for kind in ("forward", "turn", "frame"):
        assert 0.3 <= out[f"realistic_over_flat_{kind}"] <= 5.0, out
