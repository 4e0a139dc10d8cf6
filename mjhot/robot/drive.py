"""Closed-loop wheel control of the differential-drive base: the discrete moves FORWARD 0.25 m and TURN
+/-30 degrees, run over physics substeps until they settle, stall against an obstacle, or time out.

The loop works on raw `mujoco.MjModel`/`MjData` with indices cached once per compile: per-substep
Python is the hidden cost of a discrete-action env (docs/design.md), so it does plain float arithmetic
and issues one `mj_step` call per control tick.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import IntEnum

import mujoco

from mjhot.geometry import wrap_angle


class Move(IntEnum):
    FORWARD = 0
    TURN_LEFT = 1
    TURN_RIGHT = 2


@dataclass(frozen=True)
class DriveParams:
    forward_m: float = 0.25
    turn_rad: float = math.radians(30.0)
    wheel_radius: float = 0.05
    half_track: float = 0.13
    max_speed: float = 0.7  # m/s
    max_turn_rate: float = 3.0  # rad/s
    k_dist: float = 15.0  # 1/s: the linear law near the target
    k_yaw: float = 10.0
    decel: float = 2.5  # m/s^2: speed stays under sqrt(2 decel distance), so the approach is not exponential
    turn_decel: float = 25.0  # rad/s^2
    k_lateral: float = 4.0
    substeps_per_tick: int = 2  # control runs at 50 Hz over 100 Hz physics
    max_substeps: int = 300
    dist_tol: float = 0.003
    yaw_tol: float = math.radians(0.3)
    settle_wheel_speed: float = 0.2  # rad/s
    stall_window: int = 10  # substeps between progress checks
    stall_progress: float = 0.002  # m (or rad x half-track) that counts as moving over a window


@dataclass(frozen=True)
class MoveResult:
    """What one discrete move did. ``blocked``: it stopped short because something was in the way."""

    move: Move
    substeps: int
    collided: bool
    blocked: bool
    distance: float  # signed progress along the start heading (m)
    rotation: float  # yaw change (rad)


class DiscreteDrive:
    """Executes `Move`s on one compiled model; build it again after a recompile."""

    def __init__(
        self,
        model: mujoco.MjModel,
        pose_adr: tuple[int, int, int],
        left_act: int,
        right_act: int,
        left_dof: int,
        right_dof: int,
        touch_adr: int,
        params: DriveParams | None = None,
    ) -> None:
        self.model = model
        self.params = params or DriveParams()
        self._x, self._y, self._yaw = pose_adr
        self._al, self._ar = left_act, right_act
        self._dl, self._dr = left_dof, right_dof
        self._touch = touch_adr

    def pose(self, data: mujoco.MjData) -> tuple[float, float, float]:
        qp = data.qpos
        return float(qp[self._x]), float(qp[self._y]), wrap_angle(float(qp[self._yaw]))

    def stop(self, data: mujoco.MjData) -> None:
        data.ctrl[self._al] = 0.0
        data.ctrl[self._ar] = 0.0

    def set_wheel_velocity(self, data: mujoco.MjData, left: float, right: float) -> None:
        """Continuous command: wheel angular velocities (rad/s)."""
        data.ctrl[self._al] = left
        data.ctrl[self._ar] = right

    def execute(
        self, data: mujoco.MjData, move: Move, distance: float | None = None, turn: float | None = None
    ) -> MoveResult:
        """Run ``move``. ``distance`` and ``turn`` are the realised move where actuation is noisy
        (`mjhot.robot.noise.ActuationNoise`): a FORWARD's distance (m) and heading change (rad, left
        positive; it drives along its start line turned by that much), a TURN's signed yaw change (rad).
        None: the nominal move of `DriveParams`."""
        p = self.params
        model, ix, iy, iyaw = self.model, self._x, self._y, self._yaw
        qp, qv, ctrl, sensordata = data.qpos, data.qvel, data.ctrl, data.sensordata
        x0, y0, th0 = qp[ix], qp[iy], qp[iyaw]  # yaw unwrapped: the hinge angle accumulates
        c, s = math.cos(th0), math.sin(th0)
        c0, s0 = c, s  # the start heading, which the result's distance is measured along
        if move == Move.FORWARD:
            target_d, target_th = (p.forward_m if distance is None else distance), th0
            if turn is not None:
                target_th = th0 + turn
                c, s = math.cos(target_th), math.sin(target_th)  # the line it steers onto
        elif move == Move.TURN_LEFT:
            target_d, target_th = 0.0, th0 + (p.turn_rad if turn is None else turn)
        elif move == Move.TURN_RIGHT:
            target_d, target_th = 0.0, (th0 - p.turn_rad if turn is None else th0 + turn)
        else:
            raise ValueError(f"unknown move {move!r}: expected one of {[m.name for m in Move]}")
        inv_r, b = 1.0 / p.wheel_radius, p.half_track
        tick = p.substeps_per_tick
        collided = blocked = False
        substeps = 0
        last_progress = 0.0
        last_check = 0
        stalled_windows = 0
        along = 0.0
        ey = 0.0
        while substeps < p.max_substeps:
            x, y, th = qp[ix], qp[iy], qp[iyaw]
            dx, dy = x - x0, y - y0
            along = dx * c + dy * s
            ed = target_d - along
            ey = target_th - th
            if (
                abs(ed) < p.dist_tol
                and abs(ey) < p.yaw_tol
                and abs(qv[self._dl]) < p.settle_wheel_speed
                and abs(qv[self._dr]) < p.settle_wheel_speed
            ):
                break
            if sensordata[self._touch] > 0.0:
                collided = True
            if substeps - last_check >= p.stall_window:
                progress = abs(along) + abs(th - th0) * b
                if abs(progress - last_progress) < p.stall_progress:
                    stalled_windows += 1
                    # Touching and not moving: blocked. Free and not moving for long: stuck (e.g. wedged).
                    if (collided and stalled_windows >= 2) or stalled_windows >= 4:
                        blocked = True
                        break
                else:
                    stalled_windows = 0
                last_progress, last_check = progress, substeps
            speed = min(p.max_speed, p.k_dist * abs(ed), math.sqrt(2.0 * p.decel * abs(ed)))
            v = speed if ed > 0 else -speed
            rate = min(p.max_turn_rate, p.k_yaw * abs(ey), math.sqrt(2.0 * p.turn_decel * abs(ey)))
            w = rate if ey > 0 else -rate
            if move == Move.FORWARD:
                w -= p.k_lateral * (-dx * s + dy * c)  # steer back onto the start line
            w = p.max_turn_rate if w > p.max_turn_rate else (-p.max_turn_rate if w < -p.max_turn_rate else w)
            ctrl[self._al] = (v - w * b) * inv_r
            ctrl[self._ar] = (v + w * b) * inv_r
            mujoco.mj_step(model, data, tick)
            substeps += tick
        ctrl[self._al] = 0.0
        ctrl[self._ar] = 0.0
        x, y, th = qp[ix], qp[iy], qp[iyaw]
        if blocked:  # a stall near the end of a move that got there anyway is not a block
            along = (x - x0) * c + (y - y0) * s
            blocked = abs(target_d - along) > 3 * p.dist_tol or abs(target_th - th) > 3 * p.yaw_tol
        return MoveResult(
            move=Move(move),
            substeps=substeps,
            collided=bool(collided or sensordata[self._touch] > 0.0),
            blocked=blocked,
            distance=float((x - x0) * c0 + (y - y0) * s0),
            rotation=float(th - th0),
        )
