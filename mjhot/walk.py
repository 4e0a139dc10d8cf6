"""`RandomWalk`: a depth-aware wander used by renders and benchmarks (not an agent: it has no goal)."""

from __future__ import annotations

import dm_env
import numpy as np

from mjhot.robot import Move


class RandomWalk:
    """Mostly forward; turns away when the depth image says a wall is close, and now and then at random.

    A dm_control-style policy: ``walk(time_step) -> action``. Reads only the ``depth`` observation.
    """

    def __init__(self, seed: int = 0, depth_key: str = "robot/depth", clearance: float = 0.6) -> None:
        self._rng = np.random.default_rng(seed)
        self._depth_key = depth_key
        self._clearance = clearance
        self._turning: int = 0
        self._turn_dir = Move.TURN_LEFT

    def reset(self) -> None:
        self._turning = 0

    def __call__(self, time_step: dm_env.TimeStep) -> int:
        if time_step.first():
            self.reset()
        depth = time_step.observation.get(self._depth_key)
        blocked = False
        if depth is not None:
            h, w = depth.shape[-2:]
            # The floor-level band straight ahead, about as wide as the robot at the clearance distance.
            centre = depth[..., h // 2 :, w // 3 : 2 * w // 3]
            returns = centre[np.isfinite(centre) & (centre > 0)]  # 0 or non-finite: missing, not a wall
            blocked = returns.size > 0 and float(np.percentile(returns, 5)) < self._clearance
        if self._turning > 0:
            self._turning -= 1
            return int(self._turn_dir)
        if blocked or self._rng.uniform() < 0.08:
            self._turn_dir = Move.TURN_LEFT if self._rng.uniform() < 0.5 else Move.TURN_RIGHT
            self._turning = int(self._rng.integers(1, 6))
            return int(self._turn_dir)
        return int(Move.FORWARD)
