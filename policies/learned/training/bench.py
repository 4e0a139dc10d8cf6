"""`mjhot bench objectnav`: the training throughput of `mjhot train objectnav`, beside raw MuJoCo.

Three parts, at the training resolution and on one house of the train dataset:

- ``env``: the ObjectNav environment's moves against bare MuJoCo doing the same physics substeps and one
  render of the same camera (`mjhot.bench.world.steps_against_raw`, per move kind), the bare cost split into
  physics and render, and the Gymnasium adapter's observation packing (channel-first RGB, depth to uint8).
- ``ppo``: SB3 PPO learning with the CPU default's hyper-parameters and the trainer's thread schedule
  (`sb3.phase_threads`) for a few rollouts with 1, 2 and 4 workers (envs; 1: in-process `DummyVecEnv`,
  more: one subprocess a core, each stepping its group, `sb3.vec_env`): samples/s in all, env steps/s while
  collecting rollouts (policy forward passes included), the time of the policy updates, and the ratio of the
  rollout rate to the raw floor: bare MuJoCo's rate on min(workers, cores) cores, at the FORWARD / TURN mix
  the rollouts took.
- ``vec_env``: the trainer's vectorised env alone (`objectnav.vec_env`: 1 worker in-process, more in one
  subprocess a core, `GroupedSubprocVecEnv`) stepped with seeded uniform random moves, no policy, in blocks,
  each followed by a block of bare MuJoCo in the same house (the same substeps and one render), so each
  block's env rate is compared with a floor measured next to it in time: bare MuJoCo's rate summed over
  min(workers, cores) cores at the block's FORWARD share. This is the throughput target: the vectorised env
  delivers at least 80% of that floor. Beside it, the same bare block run in min(workers, cores) processes at
  once, their rates summed (`_ConcurrentFloor`): what bare MuJoCo itself reaches when that many processes
  share the machine, so the gap between the two floors is the machine's, the rest the vectorised env's. With
  more workers than cores, the same envs one a process as well (SB3's `SubprocVecEnv` layout): what the
  grouping gains.
- ``split``: where a sample's time goes with 1 worker: physics, render, the rest of the environment step
  (composer, observables, task), observation packing, policy forward passes and policy update.

The machine is noisy: medians, and ratios of interleaved timings; run it alone.
"""

from __future__ import annotations

import time
from dataclasses import replace

import numpy as np

from mjhot.bench.world import _STATE, _make_env_gl_current, _RawRenderer, _time_raw_replay, steps_against_raw
from policies.learned.training.base import usable_cores
from policies.learned.training.objectnav import CPU_DEFAULTS, _episodes, make_env, make_ppo, vec_env
from policies.learned.training.sb3 import phase_threads


def _one_house(settings, per_house: int) -> list:

    return _episodes(settings.train, per_house, settings.seed, houses=1)


def bench_env(settings, steps: int, seed: int) -> dict:
    """The env side: moves against bare MuJoCo, the bare split, and observation packing."""
    import mujoco

    env = make_env(_one_house(settings, 20), settings, seed)
    dm = env.unwrapped.dm_env
    dm.reset()
    try:
        out, data, raw = steps_against_raw(dm, settings.resolution, steps, seed)
    except BaseException:
        env.close()
        raise
    try:
        model = raw.model
        physics = dm.physics
        phys_s: dict[str, list[float]] = {"forward": [], "turn": []}
        render_s: list[float] = []
        mujoco.mj_forward(model, data)
        for _ in range(40):
            for kind in phys_s:
                t0 = time.perf_counter()
                mujoco.mj_step(model, data, out[kind]["substeps_median"])
                phys_s[kind].append(time.perf_counter() - t0)
            raw.activate()
            t0 = time.perf_counter()
            raw.render(data)
            render_s.append(time.perf_counter() - t0)
            _make_env_gl_current(physics)
        ts = dm.step(0)
        pack_s = []
        for _ in range(200):
            t0 = time.perf_counter()
            env.unwrapped._obs(ts)  # DmEnvToGym under the wrappers (PreviousAction, ExpertLabels)
            pack_s.append(time.perf_counter() - t0)
    finally:
        env.close()
        raw.close()
    out["raw_physics_ms"] = {k: _med(v) for k, v in phys_s.items()}
    out["raw_render_ms"] = _med(render_s)
    out["obs_packing_ms"] = _med(pack_s)
    return out


def bench_ppo(settings, workers: int, rollouts: int) -> dict:
    """PPO with ``workers`` envs for ``rollouts`` rollouts (after one untimed warm-up rollout)."""
    from stable_baselines3.common.callbacks import BaseCallback, CallbackList

    s = replace(settings, workers=workers)
    episodes = _one_house(s, 20 * workers)

    class Clock(BaseCallback):
        def __init__(self) -> None:
            super().__init__()
            self.marks: list[tuple[str, float]] = []
            self.forward = 0
            self.moves = 0

        def _on_rollout_start(self) -> None:
            self.marks.append(("start", time.perf_counter()))

        def _on_rollout_end(self) -> None:
            self.marks.append(("end", time.perf_counter()))

        def _on_step(self) -> bool:
            a = np.asarray(self.locals["actions"]).reshape(-1)
            self.forward += int((a == 0).sum())
            self.moves += int(a.size)
            return True

    env = _ppo_phase(vec_env(episodes, s), s)
    try:
        model = make_ppo(env, replace(s, device="cpu"))
        per_rollout = s.n_steps * workers
        model.learn(per_rollout, callback=phase_threads())  # warm-up: worker start-up, first house, first update
        clock = Clock()
        t0 = time.perf_counter()
        # The trainer's thread schedule (SB3Trainer.learn): one while collecting, every core for the updates.
        model.learn(per_rollout * rollouts, callback=CallbackList([clock, phase_threads()]), reset_num_timesteps=False)
        total = time.perf_counter() - t0
    finally:
        env.close()
    starts = [t for k, t in clock.marks if k == "start"]
    ends = [t for k, t in clock.marks if k == "end"]
    collect = sum(e - b for b, e in zip(starts, ends, strict=False))
    samples = per_rollout * rollouts
    return {
        "workers": workers,
        "samples": samples,
        "samples_per_s": round(samples / total, 1),
        "rollout_env_steps_per_s": round(samples / collect, 1),
        "rollout_s": round(collect, 2),
        "update_s": round(total - collect, 2),
        "forward_share": round(clock.forward / max(clock.moves, 1), 3),
    }


class _RawFloor:
    """Bare MuJoCo in one house for the vectorised env's floor: states of a random walk there, and the same
    camera rendered from its own GL context. A block is ``n`` moves, each from one of the states: the move
    kind's physics substeps (the env benchmark's medians) and one render; only those are timed.

    Build it before the env it is compared with and close it after that env (freeing a bare GL context
    releases the thread's current one: `mjhot.bench.world.steps_against_raw`). ``depth_span`` is the widest
    depth range (m) of the bare frames of the last block: 0 when nothing was drawn (no context current)."""

    def __init__(self, settings, substeps: dict[str, int], seed: int, states: int = 8) -> None:
        import mujoco

        # The probe env stays open while the raw renderer lives: freeing its EGL context first leaves the bare
        # one rendering nothing (black frames at a fraction of the cost).
        self.probe = make_env(_one_house(settings, 20), settings, seed)
        try:
            dm = self.probe.unwrapped.dm_env
            dm.reset()
            model = dm.physics.model.ptr
            rng = np.random.default_rng(seed)
            self.states = []
            for i in range(5 * states):
                ts = dm.step(int(rng.integers(0, 3)))
                if i % 5 == 4:
                    state = np.empty(mujoco.mj_stateSize(model, _STATE))
                    mujoco.mj_getState(model, dm.physics.data.ptr, state, _STATE)
                    self.states.append(state)
                if ts.last():
                    dm.reset()
            self.raw = _RawRenderer(model, dm.task.robot.camera.camera_name, settings.resolution, settings.resolution)
        except BaseException:
            self.probe.close()
            raise
        self.data, self.substeps = mujoco.MjData(model), substeps

    def block(self, n: int) -> dict[str, float]:
        """Mean ms of a bare FORWARD and a bare TURN over a block of ``n`` moves (every third a FORWARD), each
        timed as the env part times its raw replays (`mjhot.bench.world._time_raw_replay`)."""

        spent = {"forward": 0.0, "turn": 0.0}
        count = {"forward": 0, "turn": 0}
        self.depth_span = 0.0
        physics = self.probe.unwrapped.dm_env.physics
        for i in range(n):
            kind = "forward" if i % 3 == 0 else "turn"
            state = self.states[i % len(self.states)]
            spent[kind] += _time_raw_replay(self.raw, self.data, state, self.substeps[kind], physics)[0]
            count[kind] += 1
            self.depth_span = max(self.depth_span, float(np.ptp(self.raw.depth_m)))
        return {k: 1e3 * spent[k] / max(count[k], 1) for k in spent}

    def close(self) -> None:
        self.probe.close()
        self.raw.close()


def _concurrent_floor_worker(conn, barrier, settings, substeps: dict[str, int], seed: int) -> None:
    """One process of `_ConcurrentFloor`: a `_RawFloor` of its own; each block size ``n`` it receives waits
    for the other processes at ``barrier``, runs the block and sends back its per-move ms, the widest depth
    range it drew (0: black frames) and when it started and ended (`time.monotonic`, one clock for every
    process on the machine)."""
    import torch

    torch.set_num_threads(1)
    raw = _RawFloor(settings, substeps, seed)
    try:
        conn.send("ready")
        while True:
            message = conn.recv()
            if message is None:
                return
            barrier.wait(timeout=_FLOOR_TIMEOUT_S)  # a lost peer breaks the barrier: this process ends
            started = time.monotonic()
            ms = raw.block(message)
            conn.send({"ms": ms, "depth_span": raw.depth_span, "started": started, "ended": time.monotonic()})
    finally:
        raw.close()
        conn.close()


_FLOOR_TIMEOUT_S = 120.0  # a floor process's start, or one block: far beyond either (a few seconds)


class _ConcurrentFloor:
    """Bare MuJoCo in ``processes`` processes at once (spawn; each a `_RawFloor` in the same house), the
    floor of as many workers sharing the machine's cores, memory bandwidth and caches as the vectorised env's
    workers do. `_floor_steps_per_s` sums single-process rates, which a machine whose cores slow each other
    down cannot reach even with bare MuJoCo; this measures what it does reach. A block starts in every process
    together (a barrier); `block` returns each one's report (`_concurrent_floor_worker`)."""

    def __init__(self, settings, substeps: dict[str, int], seed: int, processes: int) -> None:
        import multiprocessing as mp

        ctx = mp.get_context("spawn")  # a forked renderer deadlocks
        barrier = ctx.Barrier(processes)
        self.conns, self.procs = [], []
        try:
            for i in range(processes):
                mine, theirs = ctx.Pipe()
                proc = ctx.Process(
                    target=_concurrent_floor_worker, args=(theirs, barrier, settings, substeps, seed + i), daemon=True
                )
                proc.start()
                theirs.close()
                self.conns.append(mine)
                self.procs.append(proc)
            if self._receive("start") != ["ready"] * processes:
                raise RuntimeError("a bare-MuJoCo floor process did not start")
        except BaseException:
            self.close()
            raise

    def _receive(self, what: str) -> list:
        """One message from every process, each within `_FLOOR_TIMEOUT_S`; a process that ended or hung is an
        error (its own traceback, if any, is printed above)."""
        out = []
        for i, conn in enumerate(self.conns):
            try:
                if not conn.poll(_FLOOR_TIMEOUT_S):
                    raise RuntimeError(
                        f"bare-MuJoCo floor process {i} sent nothing for {_FLOOR_TIMEOUT_S:.0f} s ({what})"
                    )
                out.append(conn.recv())
            except (EOFError, OSError) as e:
                raise RuntimeError(f"bare-MuJoCo floor process {i} ended ({what}; its error is printed above)") from e
        return out

    def block(self, n: int) -> list[dict]:
        for i, conn in enumerate(self.conns):
            try:
                conn.send(n)
            except (BrokenPipeError, OSError) as e:
                raise RuntimeError(f"bare-MuJoCo floor process {i} ended before a block") from e
        return self._receive("a block")

    def close(self) -> None:
        for conn in self.conns:
            try:
                conn.send(None)
            except (BrokenPipeError, OSError):
                pass
        for proc in self.procs:
            proc.join(timeout=30)
            if proc.is_alive():
                proc.terminate()
                proc.join(timeout=10)
        for conn in self.conns:
            conn.close()


def _workers_pss_mb(venv) -> float | None:
    """The memory (MB) of a vectorised env's subprocesses together: their proportional set sizes, from
    /proc/PID/smaps_rollup, so the pages they share (torch's, MuJoCo's and the renderer's libraries) count
    once in all rather than once a process as resident sizes would (None: in-process, or not Linux)."""
    processes = getattr(venv, "processes", None)
    if not processes:
        return None
    total = 0.0
    try:
        for process in processes:
            with open(f"/proc/{process.pid}/smaps_rollup") as f:
                total += next(int(line.split()[1]) for line in f if line.startswith("Pss:")) / 1024
    except (OSError, StopIteration, ValueError):
        return None
    return round(total, 1)


def bench_vec_env(settings, workers: int, blocks: int, block_steps: int, seed: int, substeps: dict[str, int]) -> dict:
    """The trainer's vectorised env with ``workers`` envs stepped with uniform random moves from a generator
    seeded with ``seed``, in ``blocks`` blocks of ``block_steps`` vec steps (after an untimed warm-up), each
    followed by a block of bare MuJoCo (`_RawFloor`) timed right after it: per block, the env steps/s over the
    floor summed over the workers at the block's FORWARD share; the median and range over blocks. With more
    workers than cores (a process steps a group of envs), the same envs one a process (SB3's usual layout)
    take the same warm-up and the same moves in a block of their own beside each (which of the two goes
    first alternates, so a drift of the machine's speed favours neither; the floor is timed after both): the
    grouping's gain, as the median ratio of the two rates."""

    s = replace(settings, workers=workers)
    cores = usable_cores()  # as the vectorised env counts them
    rng = np.random.default_rng(seed)
    raw = _RawFloor(s, substeps, seed)
    try:
        together = _ConcurrentFloor(s, substeps, seed, min(workers, cores)) if min(workers, cores) > 1 else None
    except BaseException:
        raw.close()
        raise
    episodes = _one_house(s, 20 * workers)
    try:
        env, apart = vec_env(episodes, s), None
        try:
            _ppo_phase(env, s)
            processes = len(getattr(env.venv, "remotes", [None]))  # one in-process DummyVecEnv, or the groups
            if workers > processes:
                apart = vec_env(episodes, s, processes=workers)
                _ppo_phase(apart, s)
            # A single worker runs in-process (DummyVecEnv): its GL context is made current again after raw work.
            local = list(getattr(env.venv, "envs", []))
            both = (env,) if apart is None else (env, apart)
            warm_up = rng.integers(0, 3, size=(20, workers))  # the first frames, the first episodes' geodesic fields
            for e in both:
                e.reset()
                for a in warm_up:
                    e.step(a)
            memory = [_workers_pss_mb(e.venv) for e in both]  # the houses built, the first frames drawn
            rates, floors, shares, spans, concurrent, grouping = [], [], [], [], [], []
            for b in range(blocks):
                actions = rng.integers(0, 3, size=(block_steps, workers))
                measured = {}
                for e in both if b % 2 == 0 else both[::-1]:
                    t0 = time.perf_counter()
                    for a in actions:
                        e.step(a)
                    measured[id(e)] = block_steps * workers / (time.perf_counter() - t0)
                rate = measured[id(env)]
                if apart is not None:
                    grouping.append(rate / measured[id(apart)])
                raw_ms = raw.block(block_steps)
                for e in local:
                    _make_env_gl_current(e.unwrapped.dm_env.physics)  # the current physics: a reset may rebuild it
                f = float((actions == 0).mean())
                rates.append(rate)
                floors.append(_floor_steps_per_s(workers, f, raw_ms, cores))
                # The same bare block in every process at once: their rates summed (one process: the floor).
                each = together.block(block_steps) if together is not None else []
                concurrent.append(sum(_floor_steps_per_s(1, f, r["ms"], cores) for r in each) if each else floors[-1])
                spans += [r["depth_span"] for r in each]  # the floor processes drew their frames too
                shares.append(f)
                spans.append(raw.depth_span)
        finally:
            try:
                env.close()
            finally:
                if apart is not None:
                    apart.close()
    finally:
        raw.close()
        if together is not None:
            together.close()
    ratios = np.asarray(rates) / np.asarray(floors)
    against_concurrent = np.asarray(rates) / np.asarray(concurrent)
    if grouping:  # the same moves, one env a process: the grouped env's rate over theirs, per block
        apart_rate = np.asarray(rates) / np.asarray(grouping)
        apart_fields = {
            "one_env_a_process_steps_per_s": round(float(np.median(apart_rate)), 1),
            "grouped_over_one_env_a_process": round(float(np.median(grouping)), 3),
            "grouped_ratio_range": [round(float(min(grouping)), 3), round(float(max(grouping)), 3)],
            "one_env_a_process_processes": len(apart.venv.remotes),
            "one_env_a_process_pss_mb": memory[1],
        }
    else:
        apart_fields = {}
    return {
        "workers": workers,
        "processes": processes,
        "workers_pss_mb": memory[0],  # the subprocesses' memory together (`_workers_pss_mb`; None: in-process)
        "env_steps": blocks * block_steps * workers,
        "env_steps_per_s": round(float(np.median(rates)), 1),
        "raw_floor_steps_per_s": round(float(np.median(floors)), 1),
        "vec_env_over_raw_floor": round(float(np.median(ratios)), 3),
        "ratio_range": [round(float(min(ratios)), 3), round(float(max(ratios)), 3)],
        # bare MuJoCo in min(workers, cores) processes at once, their rates summed (`_ConcurrentFloor`)
        "concurrent_floor_steps_per_s": round(float(np.median(concurrent)), 1),
        "vec_env_over_concurrent_floor": round(float(np.median(against_concurrent)), 3),
        "concurrent_ratio_range": [round(float(min(against_concurrent)), 3), round(float(max(against_concurrent)), 3)],
        "blocks": blocks,
        "forward_share": round(float(np.mean(shares)), 3),
        "raw_depth_span_min_m": round(float(min(spans)), 3),  # > 0: every bare block drew its frames
        **apart_fields,
    }


def _ppo_phase(env, settings):
    """The trainer's vectorised env as PPO steps it: the expert's labels are for the imitation rounds alone
    (`ObjectNavTrainer.before_learn` turns them off before PPO's steps)."""
    if settings.imitation_frames:
        env.set_attr("labelling", False)
    return env


def _floor_steps_per_s(workers: int, forward_share: float, raw_ms: dict, cores: int) -> float:
    """Bare MuJoCo's steps/s summed over ``workers`` (more workers than cores share them) at a FORWARD share,
    from the bare ms of a FORWARD and a TURN."""
    floor_ms = forward_share * raw_ms["forward"] + (1 - forward_share) * raw_ms["turn"]
    return min(workers, cores) * 1e3 / floor_ms


def _med(samples: list[float]) -> float:
    return round(float(np.median(samples)) * 1e3, 3)


def run_benchmark(
    steps: int = 300,
    rollouts: int = 3,
    seed: int = 0,
    workers: tuple[int, ...] = (1, 2, 4),
    vec_steps: int = 4800,
    vec_blocks: int = 8,
) -> dict:

    settings = CPU_DEFAULTS
    env = bench_env(settings, steps, seed)
    substeps = {k: env[k]["substeps_median"] for k in ("forward", "turn")}
    vec = [
        bench_vec_env(settings, w, vec_blocks, max(1, vec_steps // (vec_blocks * w)), seed, substeps) for w in workers
    ]
    ppo = [bench_ppo(settings, w, rollouts) for w in workers]
    cores = usable_cores()
    raw_ms = {k: env[k]["raw_mujoco_ms"] for k in ("forward", "turn")}
    env_ms = {k: env[k]["env_step_ms"] for k in ("forward", "turn")}
    for row in ppo:
        row["raw_floor_steps_per_s"] = round(_floor_steps_per_s(row["workers"], row["forward_share"], raw_ms, cores), 1)
        row["rollout_over_raw_floor"] = round(row["rollout_env_steps_per_s"] / row["raw_floor_steps_per_s"], 3)
    one = ppo[0]
    f = one["forward_share"]
    mix = {k: f * v["forward"] + (1 - f) * v["turn"] for k, v in {"raw": raw_ms, "env": env_ms}.items()}
    physics = f * env["raw_physics_ms"]["forward"] + (1 - f) * env["raw_physics_ms"]["turn"]
    per_sample_ms = 1e3 / one["samples_per_s"]
    collect_ms = 1e3 / one["rollout_env_steps_per_s"]
    split = {
        "physics_ms": round(physics, 3),
        "render_ms": env["raw_render_ms"],
        "env_overhead_ms": round(mix["env"] - mix["raw"], 3),
        "obs_packing_ms": env["obs_packing_ms"],
        "policy_forward_and_vecenv_ms": round(collect_ms - mix["env"] - env["obs_packing_ms"], 3),
        "policy_update_ms": round(per_sample_ms - collect_ms, 3),
        "per_sample_ms": round(per_sample_ms, 3),
        "note": (
            "1 worker, in-process; per PPO sample at the rollouts' FORWARD share; physics and render are the "
            "bare MuJoCo costs, env_overhead what the environment step adds to them"
        ),
    }
    return {
        "resolution": settings.resolution,
        "settings": {"n_steps": settings.n_steps, "batch": settings.batch, "epochs": settings.epochs},
        "env": env,
        "vec_env": vec,
        "ppo": ppo,
        "split": split,
        "target": "vec_env_over_raw_floor >= 0.8 with 1 and 2 workers",
    }
