"""`RandomWalk` reads missing depth (0.0 or NaN, from a noisy sensor) as no return, not as a wall at the lens."""

import dm_env
import numpy as np

from mjhot.robot import Move
from mjhot.walk import RandomWalk


def _actions(depth: np.ndarray, n: int = 200) -> list[int]:
    walk = RandomWalk(seed=0)
    steps = [dm_env.restart({"robot/depth": depth})] + [dm_env.transition(0.0, {"robot/depth": depth})] * (n - 1)
    return [walk(ts) for ts in steps]


def test_missing_depth_is_not_a_wall():
    open_view = _actions(np.full((64, 64), 5.0, np.float32))
    assert open_view.count(int(Move.FORWARD)) > 100
    for value in (0.0, np.nan):
        assert _actions(np.full((64, 64), value, np.float32)) == open_view
    holes = np.full((64, 64), 5.0, np.float32)
    holes[np.random.default_rng(0).random(holes.shape) < 0.3] = 0.0
    assert _actions(holes) == open_view
    # A real wall close ahead does block: the check can fail.
    assert _actions(np.full((64, 64), 0.3, np.float32)).count(int(Move.FORWARD)) == 0
