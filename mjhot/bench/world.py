"""`mjhot bench world`: house generation and compile times, physics rates, env step cost beside the raw
MuJoCo cost of the same substeps plus one render, one-pass RGB-D against two passes, memory per env.

Every timing is a median over repeats; ratios are taken on the same machine in the same process, so they
hold on a noisy box where absolute numbers drift.
"""

from __future__ import annotations

import gc
import os
import time

import mujoco
import numpy as np
from tqdm import tqdm

from mjhot.bench.common import machine_info, median_ms
from mjhot.house import generate_house
from mjhot.house.spec import SIZE_CLASSES
from mjhot.parallel import process_pool
from mjhot.render.camera import CAMERA_GEOM_GROUPS, depth_to_metres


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


class _RawRenderer:
    """Bare MuJoCo rendering of the same camera: own GL context, MjrContext and scene, one pass."""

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
        self.rgb = np.empty((height, width, 3), np.uint8)
        self.depth = np.empty((height, width), np.float32)
        self.model = model

    def one_pass(self, data: mujoco.MjData) -> None:
        self.gl.make_current()
        mujoco.mjv_updateScene(self.model, data, self.opt, None, self.cam, mujoco.mjtCatBit.mjCAT_ALL, self.scene)
        mujoco.mjr_render(self.rect, self.scene, self.ctx)
        mujoco.mjr_readPixels(self.rgb, self.depth, self.rect, self.ctx)
        depth_to_metres(self.depth[::-1], self.model)

    def two_passes(self, data: mujoco.MjData) -> None:
        """What a pair of separate RGB and depth renders costs (each updates the scene and renders)."""
        self.gl.make_current()
        for rgb, depth in ((self.rgb, None), (None, self.depth)):
            mujoco.mjv_updateScene(self.model, data, self.opt, None, self.cam, mujoco.mjtCatBit.mjCAT_ALL, self.scene)
            mujoco.mjr_render(self.rect, self.scene, self.ctx)
            mujoco.mjr_readPixels(rgb, depth, self.rect, self.ctx)
        depth_to_metres(self.depth[::-1], self.model)

    def close(self) -> None:
        self.gl.make_current()
        self.ctx.free()
        self.gl.free()


def steps_against_raw(env, resolution: int, steps: int, seed: int) -> tuple[dict, mujoco.MjData, _RawRenderer]:
    """Time ``steps`` random moves (60% FORWARD) of a task whose robot is ``env.task.robot``, then bare MuJoCo
    doing the same number of substeps from each step's starting state (qpos, qvel, ctrl, mocap) plus one
    render of the same camera. Returns per-move-kind medians, and the raw side for further renders.

    Close the environment before the raw renderer: freeing a bare MuJoCo GL context terminates the EGL
    display the environment's context shares, after which it renders stale frames (STACK-NOTES)."""
    from mjhot.robot import Move

    task, physics = env.task, env.physics
    rng = np.random.default_rng(seed)
    record: dict[str, list] = {"forward": [], "turn": []}
    for _ in range(steps):
        move = Move.FORWARD if rng.uniform() < 0.6 else Move(int(rng.integers(1, 3)))
        d = physics.data
        state = (d.qpos.copy(), d.qvel.copy(), d.ctrl.copy(), d.mocap_pos.copy())
        t0 = time.perf_counter()
        ts = env.step(int(move))
        ts.observation["robot/rgb"]
        elapsed = time.perf_counter() - t0
        substeps = task.robot.last_move.substeps + task.physics_steps_per_control_step
        record["forward" if move == Move.FORWARD else "turn"].append((elapsed, substeps, state))
        if task.robot.last_move.blocked:
            env.step(int(Move.TURN_LEFT))
        if ts.last():
            env.reset()
    model = physics.model.ptr  # the very same compiled model, with its own data
    data = mujoco.MjData(model)
    raw = _RawRenderer(model, task.robot.camera.camera_name, resolution, resolution)
    out: dict = {}
    for kind, rows in record.items():
        raw_times = []
        for _elapsed, substeps, (qpos, qvel, ctrl, mocap) in rows:
            data.qpos[:], data.qvel[:], data.ctrl[:], data.mocap_pos[:] = qpos, qvel, ctrl, mocap
            mujoco.mj_forward(model, data)
            t0 = time.perf_counter()
            mujoco.mj_step(model, data, substeps)
            raw.one_pass(data)
            raw_times.append(time.perf_counter() - t0)
        env_ms = median_ms([r[0] for r in rows])
        raw_ms = median_ms(raw_times)
        out[kind] = {
            "env_step_ms": env_ms,
            "raw_mujoco_ms": raw_ms,
            "ratio": round(env_ms / raw_ms, 3),
            "substeps_median": int(np.median([r[1] for r in rows])),
            "env_steps_per_s": round(1e3 / env_ms, 1),
            "n": len(rows),
        }
    return out, data, raw


def bench_env_steps(size: str, seed: int, resolution: int, steps: int) -> dict:
    """The Roam env against bare MuJoCo, and one RGB-D pass against two passes and dm_control's renders."""
    from mjhot.env import make_roam_env
    from mjhot.robot import CameraConfig

    env = make_roam_env(seed, size, camera=CameraConfig(width=resolution, height=resolution), max_steps=10**9)
    env.reset()
    out, data, raw = steps_against_raw(env, resolution, steps, seed)
    model, physics, task = raw.model, env.physics, env.task
    try:
        one, two, stock = [], [], []
        mujoco.mj_forward(model, data)
        for _ in range(30):
            t0 = time.perf_counter()
            raw.one_pass(data)
            t1 = time.perf_counter()
            raw.two_passes(data)
            t2 = time.perf_counter()
            one.append(t1 - t0)
            two.append(t2 - t1)
        cam = task.robot.camera.camera_name
        for _ in range(30):
            t0 = time.perf_counter()
            physics.render(resolution, resolution, camera_id=cam)
            physics.render(resolution, resolution, camera_id=cam, depth=True)
            stock.append(time.perf_counter() - t0)
        out["rgbd_render"] = {
            "one_pass_ms": median_ms(one),
            "two_passes_ms": median_ms(two),
            "dm_control_rgb_plus_depth_ms": median_ms(stock),
            "two_over_one": round(float(np.median(two) / np.median(one)), 3),
        }
    finally:
        env.close()
        raw.close()
    return out


def bench_physics(size: str, seed: int) -> dict:
    from mjhot.env import make_roam_env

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
    from mjhot.env import make_roam_env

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


def run_world_benchmark(repeats: int = 5, seed: int = 0, steps: int = 120) -> dict:
    result = {"benchmark": "world", **machine_info(), "repeats": repeats}
    result["generation"] = bench_generation(repeats, seed)
    result["physics_large"] = bench_physics("large", seed)
    result["env_large_256"] = bench_env_steps("large", seed, 256, steps)
    result["env_large_128"] = bench_env_steps("large", seed, 128, steps)
    result["memory_large_256"] = bench_memory("large", seed)
    gen = result["generation"]["large"]
    e256 = result["env_large_256"]
    result["targets"] = {
        "large_generate_plus_compile_ms<=2000": gen["total_max_ms"] <= 2000,
        "env_step_ratio<=1.3": all(e256[k]["ratio"] <= 1.3 for k in ("forward", "turn"))
        and all(result["env_large_128"][k]["ratio"] <= 1.3 for k in ("forward", "turn")),
        "one_pass_cheaper_than_two": e256["rgbd_render"]["two_over_one"] > 1.0,
    }
    return result


# ------------------------------------------------------------------------------------------------------
# Validation mode: many houses, every check.


def _validate_one(args: tuple[str, int, int]) -> dict:
    from mjhot.house.validate import check_house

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
    for size in sizes:
        rs = [r for r in reports if r["size"] == size]
        bad = [r for r in rs if not r.get("ok")]
        summary[size] = {
            "houses": len(rs),
            "failed": len(bad),
            "failures": bad[:20],
            "rays": int(sum(r.get("rays", 0) for r in rs)),
            "ray_mismatches": int(sum(r.get("ray_mismatches", 0) for r in rs)),
            "min_reachable_fraction": min((r.get("reachable_fraction", 0.0) for r in rs), default=0.0),
            "rooms_min_max": [
                min((r.get("rooms", 0) for r in rs), default=0),
                max((r.get("rooms", 0) for r in rs), default=0),
            ],
        }
    return summary
