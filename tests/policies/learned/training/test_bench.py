"""`mjhot bench objectnav` runs end to end on a tiny budget and reports its figures with the sizes a correct
benchmark gives (speed targets are measured by the command, not asserted here)."""

import json
import multiprocessing

import pytest


@pytest.mark.slow
def test_objectnav_benchmark_small() -> None:
    from policies.learned.training.bench import run_benchmark

    out = run_benchmark(steps=20, rollouts=1, workers=(1,), vec_steps=60, vec_blocks=3)
    json.dumps(out)
    for kind in ("forward", "turn"):
        row = out["env"][kind]
        assert 0.5 <= row["ratio"] <= 3.0 and row["raw_substeps_median"] == row["substeps_median"], row
    (vec,) = out["vec_env"]
    assert vec["env_steps"] == 60 and vec["blocks"] == 3 and 0 < vec["vec_env_over_raw_floor"] <= 1.5, vec
    assert 0.1 < vec["forward_share"] < 0.6, vec  # uniform over the three moves
    assert vec["raw_depth_span_min_m"] > 0, vec  # the bare side drew its frames (a lost GL context draws none)
    (ppo,) = out["ppo"]
    assert ppo["workers"] == 1 and ppo["samples"] == 128 and 0 < ppo["rollout_over_raw_floor"] <= 1.5, ppo
    split = out["split"]
    assert split["per_sample_ms"] > split["physics_ms"] > 0 and split["render_ms"] > 0, split


def test_the_benchmark_steps_the_env_as_ppo_does() -> None:
    """CPU_DEFAULTS imitate first, so the trainer's workers carry the expert's labels; PPO's steps skip them,
    and so do the benchmark's."""
    from dataclasses import replace

    from policies.learned.training.bench import _one_house, _ppo_phase
    from policies.learned.training.imitation import EXPERT_KEY
    from policies.learned.training.objectnav import CPU_DEFAULTS, vec_env

    s = replace(CPU_DEFAULTS, workers=1)
    assert s.imitation_frames > 0
    env = _ppo_phase(vec_env(_one_house(s, 2), s), s)
    try:
        env.reset()
        _, _, _, infos = env.step([0])
        assert env.get_attr("labelling") == [False] and EXPERT_KEY not in infos[0]
    finally:
        env.close()


@pytest.mark.slow  # for CI time: the floor's in-process twin is checked by default; this spawns two processes
def test_the_concurrent_floor_runs_bare_mujoco_in_every_process_at_once() -> None:
    """Two floor processes time a bare block each, at the same time (their blocks overlap), drawing frames,
    each about as costly as the in-process floor's (the same house, substeps and render; sharing the machine
    may slow them, not make them several times cheaper), and both exit on close."""
    from dataclasses import replace

    from policies.learned.training.bench import _ConcurrentFloor, _RawFloor
    from policies.learned.training.objectnav import CPU_DEFAULTS

    s = replace(CPU_DEFAULTS, workers=2)
    substeps = {"forward": 20, "turn": 20}
    alone = _RawFloor(s, substeps, 0)
    try:
        one = alone.block(12)
        assert alone.depth_span > 0
    finally:
        alone.close()
    together = _ConcurrentFloor(s, substeps, 0, 2)
    try:
        each = together.block(24)
    finally:
        together.close()
    assert [p.exitcode for p in together.procs] == [0, 0]  # ended by close's message, not terminated
    assert len(each) == 2
    assert max(r["started"] for r in each) < min(r["ended"] for r in each)  # at once, not one after the other
    for r in each:
        assert r["depth_span"] > 0 and set(r["ms"]) == {"forward", "turn"}
        for kind, ms in r["ms"].items():
            assert 0.25 * one[kind] < ms < 6 * one[kind], (kind, r, one)


@pytest.mark.slow
def test_the_vec_env_part_times_grouped_envs_beside_one_env_a_process(monkeypatch) -> None:
    from dataclasses import replace

    from policies.learned.training import sb3
    from policies.learned.training.bench import bench_vec_env
    from policies.learned.training.objectnav import CPU_DEFAULTS

    monkeypatch.setattr(sb3, "usable_cores", lambda: 1)  # one core: two envs in one process
    settings = replace(CPU_DEFAULTS, resolution=40)
    before = set(multiprocessing.active_children())
    row = bench_vec_env(settings, 2, blocks=2, block_steps=6, seed=0, substeps={"forward": 20, "turn": 14})
    assert not set(multiprocessing.active_children()) - before  # every env and floor process ended
    assert row["processes"] == 1 and row["one_env_a_process_processes"] == 2 and row["env_steps"] == 24, row
    assert row["workers_pss_mb"] > 0 and row["one_env_a_process_pss_mb"] > 0, row
    # The separate layout's rate comes from the per-block ratios: grouped rate / ratio, a figure of its own.
    assert row["one_env_a_process_steps_per_s"] != row["env_steps_per_s"], row
