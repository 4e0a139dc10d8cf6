"""The house's world settings: MuJoCo's sleep flag poses the static geoms once and changes nothing else."""

from __future__ import annotations

import mujoco
import numpy as np

from mjhot.env import make_roam_env
from mjhot.robot import CameraConfig, Move

SLEEP = int(mujoco.mjtEnableBit.mjENBL_SLEEP)


def _roam(sleep: bool):
    env = make_roam_env(3, "small", camera=CameraConfig(width=32, height=32), max_steps=10**9)
    env.reset()
    if not sleep:  # after the reset, which may recompile the model from its MJCF; from here on every
        env.physics.model.ptr.opt.enableflags &= ~SLEEP  # substep poses every geom, as without the flag
    return env


def _static_geom_follows_its_model_pose(env) -> bool:
    """Whether a substep re-poses a wall moved in the model (it does without the flag, not with it)."""
    m, d = env.physics.model.ptr, env.physics.data.ptr
    g = int(np.flatnonzero((m.geom_bodyid == 0) & (m.geom_sameframe == 0))[5])  # posed from its geom_pos
    before = d.geom_xpos[g].copy()
    m.geom_pos[g, 0] += 1.0
    try:
        mujoco.mj_step(m, d)
        return bool(np.allclose(d.geom_xpos[g] - before, (1.0, 0.0, 0.0)))
    finally:
        m.geom_pos[g, 0] -= 1.0


def test_static_geoms_are_posed_once_and_steps_and_frames_are_the_same_as_without_sleeping():
    envs = [_roam(sleep=True), _roam(sleep=False)]
    try:
        m = envs[0].physics.model.ptr
        assert m.opt.enableflags & SLEEP
        assert m.ntree == 1 and int(m.tree_sleep_policy[0]) == int(mujoco.mjtSleepPolicy.mjSLEEP_NEVER)
        rng = np.random.default_rng(0)
        for _ in range(40):
            move = int(Move.FORWARD if rng.uniform() < 0.6 else Move(int(rng.integers(1, 3))))
            steps = [env.step(move) for env in envs]
            a, b = (env.physics.data for env in envs)
            np.testing.assert_array_equal(a.qpos, b.qpos)
            np.testing.assert_array_equal(a.qvel, b.qvel)
            for key in ("robot/rgb", "robot/depth"):
                np.testing.assert_array_equal(steps[0].observation[key], steps[1].observation[key])
            assert int(a.tree_asleep[0]) < 0  # awake
        # What the flag changes: a wall moved in the model is not re-posed with it, and is without it.
        assert not _static_geom_follows_its_model_pose(envs[0])
        assert _static_geom_follows_its_model_pose(envs[1])
    finally:
        for env in envs:
            env.close()
