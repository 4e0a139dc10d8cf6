"""Object-navigation policies: the last mile to a target object (FORWARD / TURN_LEFT / TURN_RIGHT).

``ServoObjectNav`` is the non-learned stand-in for the paper's PPO policy. With the target's colour segment
in view it turns until the segment is within ``centre_deg`` (default: half a TURN) of the heading and steps
forward -- or until a turn would undo the one before, which means the target lies between two headings the
turns can reach, a little over half a TURN from each, and the nearer one is as centred as the moves allow
(without this the robot turned back and forth for ever in front of a target at such a bearing) -- as long as
the step is clear: no obstacle return in the depth image inside the body's corridor within ``clear_m`` (prop
pixels excluded: props do not collide), and the straight line to the target clear of mapped obstacles by the
body radius. When it is not clear it lets the low-level controller plan around the obstacle to the target's
estimated position. Out of view, it goes to where it last saw the target (at first: the graph's ``hint``),
then turns on the spot to look for it (``search_turns``, default a full circle), then gives up (returns
None).

``PPOObjectNav`` (``object_nav="ppo"``) is the paper's: the PPO policy `mjhot train objectnav` trains on the
ObjectNav task, shipped as the ``objectnav`` checkpoint; it reads the camera frame subsampled to its own
resolution, as its training env renders it.

``RandomizedObjectNav`` wraps another policy and replaces its action by a random move with probability
``p`` (appendix A.1's "random object navigation (50%)" ablation).
"""

from __future__ import annotations

import math

import numpy as np

from mjhot.geometry import bearing
from mjhot.grid import OCCUPIED
from mjhot.gym import sb3_images
from mjhot.robot.body import BODY_BAND, RADIUS
from policies.htp.modules import FORWARD, TURN_LEFT, TURN_RIGHT, Module, ObjectNavPolicy, StepContext


class ServoObjectNav(Module):
    name = "servo"

    def __init__(
        self,
        centre_deg: float | None = None,
        clear_m: float = 0.45,
        corridor: float = RADIUS + 0.04,
        search_turns: int | None = None,
        commit_steps: int = 5,
        seed: int = 0,
    ) -> None:
        super().__init__(seed)
        self.centre_deg = centre_deg  # None: half the environment's TURN
        self.clear_m = float(clear_m)
        self.corridor = float(corridor)
        self.search_turns = search_turns  # None: a full circle of the environment's TURNs
        self.commit_steps = int(commit_steps)
        self.reset()

    def reset(self) -> None:
        self._target: int | None = None
        self._last_xy: np.ndarray | None = None
        self._searched = 0
        self._commit = 0
        self._last_turn: int | None = None  # the servo's previous centring turn, while still centring

    def _depth_clear(self, ctx: StepContext, ahead: float) -> bool:
        """No obstacle return (at the body's heights, not a prop) in the body's corridor within ``ahead`` m."""
        seg = ctx.segmenter
        d = ctx.depth[::2, ::2].astype(np.float64)
        ru = seg.ru[::2][None, :]
        z = seg.camera.mount_height + seg.rv[::2][:, None] * d
        with np.errstate(invalid="ignore"):
            hit = np.isfinite(d) & (d > 0.02) & (d < ahead) & (z > BODY_BAND[0]) & (z < BODY_BAND[1])
            hit &= np.abs(d * ru) < self.corridor
        hit &= ctx.labels[::2, ::2] < 0
        return not bool(hit.any())

    def _line_clear(self, ctx: StepContext, xy: np.ndarray) -> bool:
        """The segment from the robot to ``xy`` (stopping 0.3 m short) keeps a body radius off mapped obstacles."""
        p = ctx.pose[:2]
        d = float(np.hypot(*(xy - p)))
        if d < 0.4:
            return True
        pts = p + np.outer(np.arange(0.2, d - 0.3, 0.05) / d, xy - p) if d > 0.5 else np.array([p])
        view = ctx.map.window(ctx.map.box_around(pts, RADIUS + 0.1, explored=False))
        if not (view.data == OCCUPIED).any():
            return True
        rc = view.world_to_cell(pts)
        return bool((view.clearance()[rc[:, 0], rc[:, 1]] >= RADIUS).all())

    def act(self, ctx: StepContext, target: int, hint: np.ndarray | None = None) -> int | None:
        if target != self._target:
            self.reset()
            self._target = target
            self._last_xy = None if hint is None else np.asarray(hint, dtype=np.float64)
        det = ctx.detections.get(target)
        prev_turn, self._last_turn = self._last_turn, None  # only the call just before counts
        if det is not None:
            self._last_xy = np.asarray(det.xy)
            self._searched = 0
            if self._commit > 0:  # going around an obstacle: stick to the plan for a few steps
                self._commit -= 1
                return self._go(ctx, self._last_xy)
            centre = math.radians(ctx.turn_deg / 2 if self.centre_deg is None else self.centre_deg)
            if abs(det.bearing) > centre:
                turn = TURN_LEFT if det.bearing > 0 else TURN_RIGHT
                undo = prev_turn is not None and turn != prev_turn and abs(det.bearing) < math.radians(ctx.turn_deg)
                if not undo:
                    self._last_turn = turn
                    return turn
            ahead = min(self.clear_m, max(det.distance - 0.2, 0.1))
            if self._depth_clear(ctx, ahead) and self._line_clear(ctx, self._last_xy):
                return FORWARD
            self._commit = self.commit_steps
            return self._go(ctx, self._last_xy)
        if self._last_xy is not None and float(np.hypot(*(self._last_xy - ctx.pose[:2]))) > 0.8:
            # Lost from view (an occluding corner): plan to where it was, and keep to the plan a few steps
            # even if it reappears, or turning to it and losing it again would alternate for ever.
            self._commit = self.commit_steps
            return self._go(ctx, self._last_xy)
        if self._searched < (ctx.full_turn if self.search_turns is None else self.search_turns):
            self._searched += 1
            return TURN_LEFT
        return None

    def _go(self, ctx: StepContext, xy: np.ndarray) -> int:
        """Plan around what blocks the straight line to ``xy`` with the low-level controller."""
        assert ctx.controller is not None
        action = ctx.controller.act(ctx, xy, 0.6)
        if action is not None:
            return action
        # At the estimate: face it (the closeness check acts), or look for it.
        self._commit = 0
        if ctx.detections.get(self._target if self._target is not None else -1) is None:
            self._last_xy = None
            return TURN_LEFT
        return TURN_LEFT if bearing(ctx.pose, xy) > 0 else TURN_RIGHT


class RandomizedObjectNav(Module):
    name = "randomized"

    def __init__(self, inner: ObjectNavPolicy, p: float = 0.5, seed: int = 0) -> None:
        super().__init__(seed)
        if not 0.0 <= p <= 1.0:
            raise ValueError(f"p must be in [0, 1], got {p}")
        self.inner = inner
        self.p = float(p)
        self.name = f"randomized({inner.name}, {p:g})"

    def reset(self) -> None:
        self.inner.reset()

    def seed(self, seed: int) -> None:
        super().seed(seed)
        self.inner.seed(seed + 1)

    def act(self, ctx: StepContext, target: int, hint: np.ndarray | None = None) -> int | None:
        action = self.inner.act(ctx, target, hint)
        if action is not None and self.rng.random() < self.p:
            return int(self.rng.choice([FORWARD, TURN_LEFT, TURN_RIGHT]))
        return action


class PPOObjectNav(Module):
    """The paper's object navigation: the PPO policy `mjhot train objectnav` trains (checkpoint
    ``objectnav``, `policies.learned.store`), fed the frame as its training env feeds it (`mjhot.gym`:
    RGB and depth channel-first, depth as uint8 over 0..10 m, at the policy's resolution) and the target's
    one-hot (and, for a policy trained with it, the one-hot of its last move since the approach began; a
    recurrent policy carries its state from the approach's start). It never gives up: pick-drop's step
    budget t_p ends a failed approach. Actions are sampled from the policy with this module's generator
    (``deterministic``: the most probable action)."""

    name = "ppo"

    def __init__(self, checkpoint: str | None = None, deterministic: bool = False, seed: int = 0) -> None:
        super().__init__(seed)
        import torch

        from policies.learned.store import load

        torch.set_num_threads(1)  # evaluation parallelises over episodes, one process each
        self.net, self.card = load("objectnav", checkpoint)
        self.deterministic = bool(deterministic)
        self._last: int | None = None  # this approach's last move, for a policy that sees it
        self._state = None  # a recurrent policy's state over this approach (None: its start)

    def reset(self) -> None:
        # A new approach (pick-drop's start): as after the training env's reset.
        self._last, self._state = None, None

    def observation(self, ctx: StepContext, target: int) -> dict[str, np.ndarray]:
        r = self.net.resolution
        if ctx.k + 2 != self.net.objects:
            raise ValueError(
                f"the object-nav policy was trained for K = {self.net.objects - 2} targets, this episode has "
                f"K = {ctx.k}: train one for it with `mjhot train objectnav` on such a dataset"
            )
        goal = np.zeros(self.net.objects, np.float32)
        goal[target] = 1.0
        rgb, depth = sb3_images(ctx.rgb, ctx.depth, r)
        obs = {"robot/rgb": rgb, "robot/depth": depth, "objectgoal": goal}
        if self.net.previous_action:
            from policies.learned.networks.actors import PREVIOUS_ACTION, previous_action

            obs[PREVIOUS_ACTION] = previous_action(self._last, self.net.actions)
        return obs

    def act(self, ctx: StepContext, target: int, hint: np.ndarray | None = None) -> int | None:
        p, self._state = self.net.step(self.observation(ctx, target), self._state)
        action = int(np.argmax(p)) if self.deterministic else int(self.rng.choice(len(p), p=p / p.sum()))
        self._last = action
        return action
