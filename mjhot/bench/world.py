"""`mjhot bench world`: house generation and compile times, physics rates, env step cost beside the raw
MuJoCo cost of the same substeps plus one render, one-pass RGB-D against two passes, memory per env.

Every timing is a median over repeats. Ratios are taken on the same machine in the same process, and the ones
the targets read are paired: both sides of each sample run back to back, alternating which goes first, and
the ratio is the median of the per-sample ratios, reported with its quartiles and a 95% interval of the
median, so it holds on a noisy box where absolute numbers drift.
"""

from __future__ import annotations

import gc
import math
import os
import time

import mujoco
import numpy as np
from tqdm import tqdm

from mjhot.bench.common import machine_info, median_ms
from mjhot.env import make_roam_env
from mjhot.house import generate_house
from mjhot.house.spec import SIZE_CLASSES
from mjhot.house.validate import check_house, sweep_verdict
from mjhot.parallel import process_pool
from mjhot.render.camera import CAMERA_GEOM_GROUPS, depth_to_metres
from mjhot.robot import CameraConfig, Move

# Everything mj_step reads: time, qpos, qvel, act, warmstart, ctrl, applied forces, mocap poses.
_STATE = mujoco.mjtState.mjSTATE_INTEGRATION


def _rss_mb() -> float:
    with open("/proc/self/statm") as f:
        pages = int(f.read().split()[1])
    return pages * os.sysconf("SC_PAGE_SIZE") / 2**20


def bench_generation(repeats: int, seed: int) -> dict:
    out = {}
    for size in SIZE_CLASSES:
        gen, xml, comp = [], [], []
        geoms = meshes = rooms = 0
        for k in range(repeats):
            t0 = time.perf_counter()
            house = generate_house(seed + k, size)
            t1 = time.perf_counter()
            text = house.to_xml()
            t2 = time.perf_counter()
            model = mujoco.MjModel.from_xml_string(text)
            t3 = time.perf_counter()
            gen.append(t1 - t0)
            xml.append(t2 - t1)
            comp.append(t3 - t2)
            geoms, meshes, rooms = model.ngeom, model.nmesh, len(house.rooms)
        total = [a + b + c for a, b, c in zip(gen, xml, comp, strict=True)]
        out[size] = {
            "generate_ms": median_ms(gen),
            "emit_mjcf_ms": median_ms(xml),
            "compile_ms": median_ms(comp),
            "total_ms": median_ms(total),
            "total_max_ms": round(max(total) * 1e3, 3),
            "last_house": {"rooms": rooms, "geoms": geoms, "meshes": meshes},
        }
    return out


def _make_env_gl_current(physics) -> None:
    """Make the environment's GL context current on this thread again, after bare MuJoCo GL work.

    dm_control remembers which of *its* contexts is current on each thread and skips ``eglMakeCurrent``
    when it believes its own already is. A bare `mujoco.GLContext` made current behind its back, or merely
    created (EGL's ``eglReleaseThread`` leaves no context current), would have the environment render with
    the wrong context or none: stale or garbage frames. So the bare side calls this after its renders."""
    gl = physics.contexts.gl
    with gl.make_current() as ctx:
        ctx.call(gl._platform_make_current)


def _quartiles(values) -> tuple[float, float, float]:
    p25, p50, p75 = np.percentile(np.asarray(values, dtype=np.float64), [25, 50, 75])
    return float(p25), float(p50), float(p75)


def median_ci95(values) -> tuple[float, float]:
    """A distribution-free 95% confidence interval of the median: the order statistics of ranks
    (n -/+ 1.96 sqrt(n)) / 2. Its width says how stable the median itself is (not the samples' spread)."""
    a = np.sort(np.asarray(values, dtype=np.float64))
    n = a.size
    half = 0.98 * math.sqrt(n)
    lo = max(0, math.floor(n / 2 - half) - 1)
    hi = min(n - 1, math.ceil(n / 2 + half) - 1)
    return float(a[lo]), float(a[hi])


def paired_ratio_stats(env_s: list[float], raw_s: list[float]) -> dict:
    """Spread of paired timings (seconds): sample ``i`` of both sides did the same work back to back.

    ``ratio`` is the median over samples of env_i / raw_i (the same as ``median_of_ratios``): pairing cancels
    the drift that other processes cause, which a ratio of two separate medians (``ratio_of_medians``) keeps.
    """
    env, raw = np.asarray(env_s, dtype=np.float64), np.asarray(raw_s, dtype=np.float64)
    r = env / raw
    e25, e50, e75 = _quartiles(env * 1e3)
    w25, w50, w75 = _quartiles(raw * 1e3)
    r25, r50, r75 = _quartiles(r)
    lo, hi = median_ci95(r)
    return {
        "env_step_ms": round(e50, 3),
        "env_step_p25_ms": round(e25, 3),
        "env_step_p75_ms": round(e75, 3),
        "raw_mujoco_ms": round(w50, 3),
        "raw_mujoco_p25_ms": round(w25, 3),
        "raw_mujoco_p75_ms": round(w75, 3),
        "ratio": round(r50, 3),
        "median_of_ratios": round(r50, 3),
        "ratio_p25": round(r25, 3),
        "ratio_p75": round(r75, 3),
        "ratio_iqr": round(r75 - r25, 3),
        "ratio_ci95": [round(lo, 3), round(hi, 3)],
        "ratio_of_medians": round(e50 / w50, 3),
        "n": int(r.size),
    }


class _RawRenderer:
    """Bare MuJoCo rendering of the same camera: own GL context, MjrContext and scene, one pass.

    Creating it leaves its own context current (and the thread's previous one released): call
    `_make_env_gl_current` before the environment renders again. `render` and `render_two` draw into
    whatever context is current (call `activate` first); `one_pass` and `two_passes` activate themselves."""

    def __init__(self, model: mujoco.MjModel, camera: str, width: int, height: int) -> None:
        self.gl = mujoco.GLContext(width, height)
        self.gl.make_current()
        self.ctx = mujoco.MjrContext(model, mujoco.mjtFontScale.mjFONTSCALE_150)
        mujoco.mjr_setBuffer(mujoco.mjtFramebuffer.mjFB_OFFSCREEN, self.ctx)
        self.scene = mujoco.MjvScene(model, maxgeom=max(1000, model.ngeom + 200))
        self.opt = mujoco.MjvOption()
        self.opt.geomgroup[:] = CAMERA_GEOM_GROUPS
        self.cam = mujoco.MjvCamera()
        self.cam.type = mujoco.mjtCamera.mjCAMERA_FIXED
        self.cam.fixedcamid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_CAMERA, camera)
        self.rect = mujoco.MjrRect(0, 0, width, height)
        self.rgb = np.empty((height, width, 3), np.uint8)  # bottom row first, as read back
        self.depth = np.empty((height, width), np.float32)
        self.depth_m = np.empty((height, width), np.float32)  # top row first, metres
        self.model = model

    def activate(self) -> None:
        self.gl.make_current()

    def render(self, data: mujoco.MjData) -> None:
        """One pass: update the scene, render, read RGB and depth back, depth to metres."""
        mujoco.mjv_updateScene(self.model, data, self.opt, None, self.cam, mujoco.mjtCatBit.mjCAT_ALL, self.scene)
        mujoco.mjr_render(self.rect, self.scene, self.ctx)
        mujoco.mjr_readPixels(self.rgb, self.depth, self.rect, self.ctx)
        self.depth_m = depth_to_metres(self.depth[::-1], self.model)

    def render_two(self, data: mujoco.MjData) -> None:
        """What a pair of separate RGB and depth renders costs (each updates the scene and renders)."""
        for rgb, depth in ((self.rgb, None), (None, self.depth)):
            mujoco.mjv_updateScene(self.model, data, self.opt, None, self.cam, mujoco.mjtCatBit.mjCAT_ALL, self.scene)
            mujoco.mjr_render(self.rect, self.scene, self.ctx)
            mujoco.mjr_readPixels(rgb, depth, self.rect, self.ctx)
        self.depth_m = depth_to_metres(self.depth[::-1], self.model)

    def one_pass(self, data: mujoco.MjData) -> None:
        self.activate()
        self.render(data)

    def two_passes(self, data: mujoco.MjData) -> None:
        self.activate()
        self.render_two(data)

    def frame(self) -> tuple[np.ndarray, np.ndarray]:
        """The last render as the environment returns it: RGB and depth (m), top row first."""
        return np.ascontiguousarray(self.rgb[::-1]), self.depth_m

    def close(self) -> None:
        self.gl.make_current()
        self.ctx.free()
        self.gl.free()


def _time_env_step(env, move: int) -> tuple[float, object]:
    t0 = time.perf_counter()
    ts = env.step(move)
    ts.observation["robot/rgb"]
    return time.perf_counter() - t0, ts


def _time_raw_replay(
    raw: _RawRenderer, data: mujoco.MjData, state: np.ndarray, substeps: int, physics
) -> tuple[float, int]:
    """Bare MuJoCo from ``state``: ``substeps`` physics steps and one render, in the raw GL context. Returns the
    time and the substeps the clock says were run."""
    model = raw.model
    mujoco.mj_setState(model, data, state, _STATE)
    mujoco.mj_forward(model, data)
    start = data.time
    raw.activate()
    t0 = time.perf_counter()
    mujoco.mj_step(model, data, substeps)
    raw.render(data)
    elapsed = time.perf_counter() - t0
    _make_env_gl_current(physics)
    return elapsed, round((data.time - start) / model.opt.timestep)


def _frame_check(raw: _RawRenderer, data: mujoco.MjData, physics, ts) -> tuple[int, float, float]:
    """Render the environment's current state bare and compare with the frame the step returned: (max |RGB
    difference|, max |depth difference| in m, std of the env's RGB). Equal frames say each side rendered in
    its own context, the environment after a bare render included."""
    model = raw.model
    state = np.empty(mujoco.mj_stateSize(model, _STATE))
    mujoco.mj_getState(model, physics.data.ptr, state, _STATE)
    mujoco.mj_setState(model, data, state, _STATE)
    mujoco.mj_forward(model, data)
    raw.one_pass(data)
    _make_env_gl_current(physics)
    rgb, depth = raw.frame()
    env_rgb, env_depth = ts.observation["robot/rgb"], ts.observation["robot/depth"]
    return (
        int(np.abs(rgb.astype(np.int16) - env_rgb.astype(np.int16)).max()),
        float(np.abs(depth - env_depth).max()),
        float(env_rgb.std()),
    )


def steps_against_raw(
    env, resolution: int, steps: int, seed: int, warmup: int = 10, frame_checks: int = 8
) -> tuple[dict, mujoco.MjData, _RawRenderer]:
    """Time ``steps`` random moves (60% FORWARD) of a task whose robot is ``env.task.robot``, each paired with
    bare MuJoCo doing the same number of physics substeps from the step's starting state plus one render of
    the same camera (own GL context). Returns per-move-kind medians and spreads, and the raw side for
    further renders.

    Interleaved: for every move, the substeps it will take are found first by running the robot's drive on
    the bare `MjData` from the environment's exact state (untimed; ``substeps_mispredicted`` counts moves,
    warm-up included, where the environment then took another number), then the env step and the raw replay
    are timed back to back, alternating which goes first, so drift and cache effects hit both alike.
    ``warmup`` moves are run the same way first and not recorded. At ``frame_checks`` moves spread over the
    run the environment's frame is compared with a bare render of its state (``frame_check``).

    Both GL contexts live at once: the raw side makes its own current for its renders, then the
    environment's again (`_make_env_gl_current`). Close the environment before the raw renderer: freeing a
    bare MuJoCo GL context releases the thread's current EGL context behind dm_control's back, after which
    the environment renders stale frames."""
    task, physics = env.task, env.physics
    model = physics.model.ptr  # the very same compiled model, with its own data
    data = mujoco.MjData(model)
    raw = _RawRenderer(model, task.robot.camera.camera_name, resolution, resolution)
    _make_env_gl_current(physics)
    drive = task.robot._require_drive()
    extra = task.physics_steps_per_control_step  # substeps after the move's (the composer's own)
    state = np.empty(mujoco.mj_stateSize(model, _STATE))
    rng = np.random.default_rng(seed)
    record: dict[str, list[tuple[float, float, int, int]]] = {"forward": [], "turn": []}
    total = warmup + steps
    check_at = {int(k) for k in np.linspace(warmup, total - 1, frame_checks)} if frame_checks and steps else set()
    checks: list[tuple[int, float, float]] = []
    mispredicted = 0
    try:
        for i in range(total):
            move = Move.FORWARD if rng.uniform() < 0.6 else Move(int(rng.integers(1, 3)))
            if env.physics.model.ptr is not model:
                raise RuntimeError("the environment recompiled its model mid-benchmark; use episodes of one house")
            d = physics.data.ptr
            mujoco.mj_getState(model, d, state, _STATE)
            mujoco.mj_setState(model, data, state, _STATE)
            data.sensordata[:] = d.sensordata  # the drive reads the bumper before its first substep
            substeps = drive.execute(data, move).substeps + extra
            if i % 2 == 0:
                env_s, ts = _time_env_step(env, int(move))
                raw_s, ran = _time_raw_replay(raw, data, state, substeps, physics)
            else:
                raw_s, ran = _time_raw_replay(raw, data, state, substeps, physics)
                env_s, ts = _time_env_step(env, int(move))
            taken = task.robot.last_move.substeps + extra
            mispredicted += taken != substeps
            if i in check_at:
                checks.append(_frame_check(raw, data, physics, ts))
            if i >= warmup:
                record["forward" if move == Move.FORWARD else "turn"].append((env_s, raw_s, taken, ran))
            if task.robot.last_move.blocked:
                env.step(int(Move.TURN_LEFT))
            if ts.last():
                env.reset()
    except BaseException:
        raw.close()
        _make_env_gl_current(physics)  # freeing the bare context released the env's
        raise
    out: dict = {
        "method": (
            "interleaved: each move's env step and the raw replay of its substeps + 1 render are timed back to "
            "back, alternating which goes first; ratio = median over moves of env/raw (median_of_ratios), "
            "ratio_p25/p75 its quartiles, ratio_ci95 a 95% interval of that median"
        ),
    }
    for kind, rows in record.items():
        if not rows:
            continue
        stats = paired_ratio_stats([r[0] for r in rows], [r[1] for r in rows])
        out[kind] = {
            **stats,
            "substeps_median": int(np.median([r[2] for r in rows])),
            "raw_substeps_median": int(np.median([r[3] for r in rows])),
            "env_steps_per_s": round(1e3 / stats["env_step_ms"], 1),
        }
    out["substeps_mispredicted"] = int(mispredicted)
    out["warmup"] = warmup
    if checks:
        out["frame_check"] = {
            "frames": len(checks),
            "rgb_max_abs_diff": max(c[0] for c in checks),
            "depth_max_abs_diff_m": round(max(c[1] for c in checks), 6),
            "env_rgb_mean_std": round(float(np.mean([c[2] for c in checks])), 2),
        }
    return out, data, raw


def bench_env_steps(size: str, seed: int, resolution: int, steps: int, render_pairs: int = 60) -> dict:
    """The Roam env against bare MuJoCo (`steps_against_raw`), and one RGB-D pass against two passes and
    dm_control's stock RGB + depth renders."""
    env = make_roam_env(seed, size, camera=CameraConfig(width=resolution, height=resolution), max_steps=10**9)
    env.reset()
    try:
        out, data, raw = steps_against_raw(env, resolution, steps, seed)
    except BaseException:
        env.close()
        raise
    model, physics, task = raw.model, env.physics, env.task
    try:
        one, two, stock = [], [], []
        mujoco.mj_forward(model, data)
        raw.activate()
        raw.render(data)  # warm
        for k in range(render_pairs):  # paired, alternating which goes first
            for passes in (1, 2) if k % 2 == 0 else (2, 1):
                t0 = time.perf_counter()
                (raw.render if passes == 1 else raw.render_two)(data)
                (one if passes == 1 else two).append(time.perf_counter() - t0)
        _make_env_gl_current(physics)
        cam = task.robot.camera.camera_name
        for _ in range(30):
            t0 = time.perf_counter()
            physics.render(resolution, resolution, camera_id=cam)
            physics.render(resolution, resolution, camera_id=cam, depth=True)
            stock.append(time.perf_counter() - t0)
        per_pair = np.asarray(two) / np.asarray(one)
        q25, q50, q75 = _quartiles(per_pair)
        out["rgbd_render"] = {
            "one_pass_ms": median_ms(one),
            "two_passes_ms": median_ms(two),
            "dm_control_rgb_plus_depth_ms": median_ms(stock),
            "two_over_one": round(q50, 3),
            "two_over_one_p25": round(q25, 3),
            "two_over_one_p75": round(q75, 3),
            "two_over_one_of_medians": round(float(np.median(two) / np.median(one)), 3),
            "pairs": render_pairs,
        }
    finally:
        env.close()
        raw.close()  # after the env: see steps_against_raw
    return out


def _interleaved_moves(envs: dict, steps: int, seed: int, warmup: int) -> dict[str, dict[str, list[float]]]:
    """Step times of ``envs`` (name -> Roam env) taking the same random moves (60% FORWARD), each move timed
    in all of them back to back, the order reversed every other move, so drift hits all alike."""
    names = list(envs)
    for env in envs.values():
        env.reset()
    rng = np.random.default_rng(seed)
    times: dict[str, dict[str, list[float]]] = {s: {"forward": [], "turn": []} for s in names}
    for i in range(warmup + steps):
        move = Move.FORWARD if rng.uniform() < 0.6 else Move(int(rng.integers(1, 3)))
        for s in names if i % 2 == 0 else names[::-1]:
            env = envs[s]
            elapsed, _ = _time_env_step(env, int(move))
            if i >= warmup:
                times[s]["forward" if move == Move.FORWARD else "turn"].append(elapsed)
            if env.task.robot.last_move.blocked:
                env.step(int(Move.TURN_LEFT))
    return times


def _frame_times(env, render_pairs: int) -> tuple[list[float], list[float]]:
    """Render times at the env's current pose with room culling and without, alternating, the frame cache
    cleared (the step's own render is in the step time)."""
    camera, physics = env.task.robot.camera, env.physics
    culling = camera.culling
    culled: list[float] = []
    full: list[float] = []
    try:
        for k in range(render_pairs):
            for use in (True, False) if k % 2 == 0 else (False, True):
                camera.culling = culling if use else None
                camera._key = None  # render again, not from the frame cache
                t0 = time.perf_counter()
                camera.render(physics)
                (culled if use else full).append(time.perf_counter() - t0)
    finally:
        camera.culling = culling
    return culled, full


def bench_visuals(resolution: int, steps: int, seed: int = 0, size: str = "large", render_pairs: int = 40) -> dict:
    """What realistic visuals (`mjhot.house.appearance`) cost over flat ones: the same house in both looks,
    the same random moves timed back to back (`_interleaved_moves`), and the frame at the last pose."""
    cam = CameraConfig(width=resolution, height=resolution)
    looks = ("flat", "realistic")
    envs = {v: make_roam_env(seed, size, camera=cam, max_steps=10**9, visuals=v) for v in looks}
    try:
        times = _interleaved_moves(envs, steps, seed, warmup=10)
        out: dict = {"resolution": resolution, "moves": steps, "house": size}
        for v in looks:
            culled, _ = _frame_times(envs[v], render_pairs)
            out[v] = {
                "forward_step_ms": median_ms(times[v]["forward"]),
                "turn_step_ms": median_ms(times[v]["turn"]),
                "frame_ms": median_ms(culled),
            }
        for kind in ("forward", "turn"):
            out[f"realistic_over_flat_{kind}"] = round(
                float(np.median(times["realistic"][kind]) / np.median(times["flat"][kind])), 3
            )
        out["realistic_over_flat_frame"] = round(out["realistic"]["frame_ms"] / out["flat"]["frame_ms"], 3)
        return out
    finally:
        for env in envs.values():
            env.close()


def bench_size_scaling(resolution: int, steps: int, seed: int = 0, warmup: int = 10, render_pairs: int = 40) -> dict:
    """What a step and a frame cost in a small, a medium and a large house, with room culling
    (`mjhot.render.culling`) and, for the frame, without it.

    The three Roam envs take the same random moves (60% FORWARD), each move timed in all three back to back,
    the order reversed every other move, so drift hits all alike; ``large_over_small`` is the ratio of the
    medians per move kind. Frames: at the env's last pose, ``render_pairs`` renders with culling and without,
    alternating, with the frame cache cleared (the step's own render is in the step time)."""
    sizes = ("small", "medium", "large")
    cam = CameraConfig(width=resolution, height=resolution)
    envs = {s: make_roam_env(seed, s, camera=cam, max_steps=10**9) for s in sizes}
    try:
        times = _interleaved_moves(envs, steps, seed, warmup)
        out: dict = {"resolution": resolution, "moves": steps, "visuals": envs["small"].task.visuals}
        for s in sizes:
            env = envs[s]
            camera, physics = env.task.robot.camera, env.physics
            culling = camera.culling
            culled, full = _frame_times(env, render_pairs)
            m, d = physics.model.ptr, physics.data.ptr
            hidden = len(culling.hidden(m, d, camera._camera.fixedcamid, cam.fovy, 1.0)) if culling else 0
            out[s] = {
                "geoms": int(m.ngeom),
                "forward_step_ms": median_ms(times[s]["forward"]),
                "turn_step_ms": median_ms(times[s]["turn"]),
                "frame_culled_ms": median_ms(culled),
                "frame_full_ms": median_ms(full),
                "geoms_culled_at_last_pose": hidden,
            }
        for kind in ("forward", "turn"):
            out[f"large_over_small_{kind}"] = round(
                float(np.median(times["large"][kind]) / np.median(times["small"][kind])), 3
            )
        return out
    finally:
        for env in envs.values():
            env.close()


def bench_physics(size: str, seed: int) -> dict:
    env = make_roam_env(seed, size)
    env.reset()
    m, d = env.physics.model.ptr, env.physics.data.ptr
    rates = []
    for _ in range(5):
        t0 = time.perf_counter()
        mujoco.mj_step(m, d, 2000)
        rates.append(2000 / (time.perf_counter() - t0))
    out = {
        "mj_step_per_s": round(float(np.median(rates))),
        "geoms": int(m.ngeom),
        "timestep_s": float(m.opt.timestep),
    }
    env.close()
    return out


def bench_memory(size: str, seed: int, count: int = 3) -> dict:
    gc.collect()
    before = _rss_mb()
    envs = []
    for k in range(count):
        env = make_roam_env(seed + k, size)
        env.reset()
        env.step(0)
        envs.append(env)
    after = _rss_mb()
    for env in envs:
        env.close()
    return {"rss_per_env_mb": round((after - before) / count, 1), "envs": count}


def run_world_benchmark(repeats: int = 5, seed: int = 0, steps: int = 1000) -> dict:
    """Every figure of `mjhot bench world`. ``steps``: moves per resolution for env against raw (60% FORWARD,
    so about 600 FORWARD and 400 TURN samples by default: the per-move ratio's 95% interval is then about
    +-0.01 wide on 2 cores)."""
    result = {"benchmark": "world", **machine_info(), "repeats": repeats}
    result["generation"] = bench_generation(repeats, seed)
    result["physics_large"] = bench_physics("large", seed)
    result["env_large_256"] = bench_env_steps("large", seed, 256, steps)
    result["env_large_128"] = bench_env_steps("large", seed, 128, steps)
    result["memory_large_256"] = bench_memory("large", seed)
    result["sizes_256"] = bench_size_scaling(256, steps // 2, seed)
    result["sizes_128"] = bench_size_scaling(128, steps // 2, seed)
    result["visuals_256"] = bench_visuals(256, steps // 2, seed)
    result["visuals_128"] = bench_visuals(128, steps // 2, seed)
    gen = result["generation"]["large"]
    e256 = result["env_large_256"]
    result["targets"] = {
        "large_generate_plus_compile_ms<=2000": gen["total_max_ms"] <= 2000,
        "env_step_ratio<=1.3": all(e256[k]["ratio"] <= 1.3 for k in ("forward", "turn"))
        and all(result["env_large_128"][k]["ratio"] <= 1.3 for k in ("forward", "turn")),
        "one_pass_cheaper_than_two": e256["rgbd_render"]["two_over_one"] > 1.0,
        "realistic_over_flat_step<=1.3": all(
            result["visuals_256"][f"realistic_over_flat_{k}"] <= 1.3 for k in ("forward", "turn")
        ),
        "large_over_small_step<=1.2": all(
            result[f"sizes_{r}"][f"large_over_small_{k}"] <= 1.2 for r in (128, 256) for k in ("forward", "turn")
        ),
    }
    return result


# ------------------------------------------------------------------------------------------------------
# Validation mode: many houses, every check.


def _validate_one(args: tuple[str, int, int]) -> dict:
    size, seed, rays = args
    try:
        return check_house(generate_house(seed, size), rays=rays, seed=seed).as_dict()
    except Exception as e:
        return {"seed": seed, "size": size, "ok": False, "error": f"{type(e).__name__}: {e}"}


def validate_houses(n: int, sizes: list[str] | None = None, workers: int = 1, rays: int = 400) -> dict:
    sizes = sizes or list(SIZE_CLASSES)
    jobs = [(size, seed, rays) for size in sizes for seed in range(n)]
    t0 = time.perf_counter()
    reports: list[dict] = []
    if workers > 1:
        with process_pool(workers) as pool:
            for r in tqdm(pool.map(_validate_one, jobs, chunksize=8), total=len(jobs), desc="validate houses"):
                reports.append(r)
    else:
        for job in tqdm(jobs, desc="validate houses"):
            reports.append(_validate_one(job))
    summary: dict = {
        "benchmark": "world-validate",
        **machine_info(),
        "houses_per_size": n,
        "seconds": round(time.perf_counter() - t0, 1),
    }
    for size in sizes:  # the same verdict the test suite's seed sweeps use
        summary[size] = sweep_verdict([r for r in reports if r["size"] == size])
    return summary
