"""The differential-drive robot as a composer Entity: its MJCF (from xml/robot), its observables (one-pass
RGB-D, odometry pose, wheel speeds), the discrete moves it can execute, and its noise models
(`mjhot.robot.noise`: depth, odometry, actuation; none in the default ``"paper"`` preset)."""

from __future__ import annotations

import mujoco
import numpy as np
from dm_control import composer, mjcf
from dm_control.composer.observation import observable

from mjhot.assets import xml_path
from mjhot.render.camera import RGBDCamera
from mjhot.robot.body import CAMERA_FORWARD, REST_Z, CameraConfig
from mjhot.robot.drive import DiscreteDrive, DriveParams, Move, MoveResult
from mjhot.robot.noise import SensorNoise, sensor_noise
from mjhot.robot.odometry import Odometry


class DiffDriveRobot(composer.Entity):
    """A tall differential-drive base with a head RGB-D camera.

    ``sensors``: its noise models, a preset name (``"paper"``, the default: noiseless; ``"noisy"``) or a
    `SensorNoise`. Every noise draw comes from generators `begin_episode` derives from the task's random
    state, so a seeded episode repeats its noisy observations and motion exactly.
    """

    def _build(
        self,
        name: str = "robot",
        camera: CameraConfig | None = None,
        drive: DriveParams | None = None,
        sensors: str | SensorNoise | None = None,
    ) -> None:
        self._sensors = sensor_noise(sensors)
        self._camera_config = camera or CameraConfig()
        self._drive_params = drive or DriveParams()
        root = mjcf.from_path(str(xml_path("robot/diffdrive.xml")))
        root.model = name
        cam = root.find("camera", "head_camera")
        h = self._camera_config.mount_height
        cam.pos = (CAMERA_FORWARD, 0.0, h)
        cam.fovy = self._camera_config.fovy
        for geom in ("head", "visor"):
            el = root.find("geom", geom)
            el.pos = (el.pos[0], el.pos[1], h)
        self._mjcf_root = root
        self._camera_element = cam
        self._rgbd = RGBDCamera(f"{name}/head_camera", self._camera_config.width, self._camera_config.height)
        self._odometry = Odometry(self._sensors.odometry)
        self._seed_generators(0)
        self._drive: DiscreteDrive | None = None
        self.last_move: MoveResult | None = None

    def _build_observables(self) -> DiffDriveObservables:
        return DiffDriveObservables(self)

    @property
    def mjcf_model(self) -> mjcf.RootElement:
        return self._mjcf_root

    @property
    def camera(self) -> RGBDCamera:
        return self._rgbd

    @property
    def camera_config(self) -> CameraConfig:
        return self._camera_config

    @property
    def drive_params(self) -> DriveParams:
        return self._drive_params

    @property
    def camera_element(self) -> mjcf.Element:
        return self._camera_element

    @property
    def odometry(self) -> Odometry:
        return self._odometry

    @property
    def sensors(self) -> SensorNoise:
        """The noise models (``sensors.name`` is what results record)."""
        return self._sensors

    # -- noise --------------------------------------------------------------------------------------
    def _seed_generators(self, seed: int) -> None:
        # Odometry draws from default_rng(seed) itself (as before the other models existed, so an odometry
        # noise alone repeats its old sequence); actuation and depth get streams of their own, so switching
        # one model on leaves the other's draws as they were.
        self._odometry_rng = np.random.default_rng(seed)
        actuation, depth = np.random.SeedSequence(seed).spawn(2)
        self._actuation_rng = np.random.default_rng(actuation)
        self._depth_rng = np.random.default_rng(depth)
        self._noisy_frame: object = None  # the camera frame the cached noisy depth was drawn for
        self._noisy_depth: np.ndarray | None = None

    def begin_episode(self, random_state: np.random.RandomState) -> None:
        """Derive this episode's noise generators from the task's ``random_state`` (one draw, noisy or not)
        and draw the odometry's per-episode errors."""
        self._seed_generators(int(random_state.randint(2**31)))
        self._odometry.begin_episode(self._odometry_rng)

    def depth(self, physics) -> np.ndarray:
        """The depth observation (m): the camera's frame, through the depth noise (0.0: missing)."""
        frame = self._rgbd.render(physics)
        noise = self._sensors.depth
        if noise.noiseless:
            return frame.depth
        if self._noisy_frame is not frame:  # one draw per rendered frame, however often it is read
            model = physics.model.ptr
            far = float(model.vis.map.zfar * model.stat.extent)
            self._noisy_depth = noise.apply(frame.depth, self._depth_rng, far=far)
            self._noisy_frame = frame
        assert self._noisy_depth is not None
        return self._noisy_depth

    @property
    def base_body(self) -> mjcf.Element:
        return self._mjcf_root.find("body", "base")

    # -- compile-time caches ------------------------------------------------------------------------
    def after_compile(self, physics, random_state) -> None:
        root = self._mjcf_root
        model = physics.model.ptr
        joints = {n: physics.bind(root.find("joint", f"root_{n}")) for n in ("x", "y", "z", "yaw")}
        self._root_qpos = {n: int(j.qposadr) for n, j in joints.items()}
        self._root_dof = [int(j.dofadr) for j in joints.values()]
        sensor_id = physics.bind(root.find("sensor", "bumper")).element_id
        q = self._root_qpos
        self._drive = DiscreteDrive(
            model,
            pose_adr=(q["x"], q["y"], q["yaw"]),
            left_act=int(physics.bind(root.find("actuator", "left_wheel")).element_id),
            right_act=int(physics.bind(root.find("actuator", "right_wheel")).element_id),
            left_dof=int(physics.bind(root.find("joint", "left_wheel")).dofadr),
            right_dof=int(physics.bind(root.find("joint", "right_wheel")).dofadr),
            touch_adr=int(model.sensor_adr[sensor_id]),
            params=self._drive_params,
        )

    def _require_drive(self) -> DiscreteDrive:
        if self._drive is None:
            raise RuntimeError("the robot's physics is not compiled yet: reset the environment first")
        return self._drive

    # -- state --------------------------------------------------------------------------------------
    def true_pose(self, physics) -> tuple[float, float, float]:
        return self._require_drive().pose(physics.data.ptr)

    def place(self, physics, x: float, y: float, yaw: float) -> None:
        """Put the base at rest on the floor at (x, y) facing ``yaw``, and restart odometry there."""
        drive = self._require_drive()
        data = physics.data.ptr
        q = self._root_qpos
        data.qpos[q["x"]], data.qpos[q["y"]], data.qpos[q["z"]], data.qpos[q["yaw"]] = x, y, REST_Z, yaw
        data.qvel[self._root_dof] = 0.0
        drive.stop(data)
        mujoco.mj_forward(physics.model.ptr, data)
        self._odometry.reset(self.true_pose(physics))

    def execute(self, physics, move: int | Move) -> MoveResult:
        """Run one discrete move to completion over as many physics substeps as it takes."""
        try:
            move = Move(int(move))
        except (ValueError, TypeError):
            raise ValueError(f"unknown move {move!r}: expected 0 FORWARD, 1 TURN_LEFT or 2 TURN_RIGHT") from None
        distance = turn = None
        noise = self._sensors.actuation
        if not noise.noiseless:  # the realised move, drawn per move
            p = self._drive_params
            if move == Move.FORWARD:
                distance, turn = noise.forward(p.forward_m, self._actuation_rng)
            else:
                turn = noise.turn(p.turn_rad, self._actuation_rng) * (1.0 if move == Move.TURN_LEFT else -1.0)
        with physics.check_invalid_state():
            self.last_move = self._require_drive().execute(physics.data.ptr, move, distance=distance, turn=turn)
        return self.last_move

    def set_wheel_velocity(self, physics, left: float, right: float) -> None:
        self._require_drive().set_wheel_velocity(physics.data.ptr, float(left), float(right))

    def stop(self, physics) -> None:
        self._require_drive().stop(physics.data.ptr)

    def update_odometry(self, physics, rng: np.random.Generator | None = None) -> None:
        """Integrate the last move's true motion into odometry (noise drawn from ``rng``, by default this
        episode's odometry generator)."""
        self._odometry.update(self.true_pose(physics), self._odometry_rng if rng is None else rng)


class DiffDriveObservables(composer.Observables):
    """rgb, depth (metres) and the odometry pose (x, y, yaw); wheel speeds for continuous control."""

    _entity: DiffDriveRobot

    @composer.observable
    def rgb(self) -> observable.Generic:
        return observable.Generic(lambda physics: self._entity.camera.render(physics).rgb)

    @composer.observable
    def depth(self) -> observable.Generic:
        return observable.Generic(self._entity.depth)

    @composer.observable
    def pose(self) -> observable.Generic:
        return observable.Generic(lambda physics: np.asarray(self._entity.odometry.pose, dtype=np.float64))

    @composer.observable
    def wheel_velocity(self) -> observable.MJCFFeature:
        joints = [self._entity.mjcf_model.find("joint", n) for n in ("left_wheel", "right_wheel")]
        return observable.MJCFFeature("qvel", joints)
