"""RGB and depth (metres) from one render pass of a fixed MuJoCo camera, with a persistent scene.

dm_control's stock camera observables build a new `MjvScene` per call and render twice for RGB plus depth
(several times the raw cost; `mjhot bench world` prints both). This renders once with `mjr_render` and
reads both buffers with one `mjr_readPixels`, through the physics' own GL and MuJoCo contexts, so it works
under EGL, OSMesa and GLFW (the viewer) alike.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from mjhot.render.culling import RoomCulling

# Geom groups the robot's camera sees: walls and furniture (0), visual decor (1), props (2), ceiling (3).
CAMERA_GEOM_GROUPS = (1, 1, 1, 1, 0, 0)


@dataclass(frozen=True)
class RGBD:
    rgb: np.ndarray  # (H, W, 3) uint8
    depth: np.ndarray  # (H, W) float32, metres along the optical axis, clipped to the far plane


def depth_to_metres(raw: np.ndarray, model: mujoco.MjModel) -> np.ndarray:
    """Convert the [0, 1] window depth MuJoCo reads back (mjDEPTH_ZERONEAR) to metres, as dm_control does.

    Computed in float64: the hyperbolic mapping loses centimetres at 10+ m in float32.
    """
    extent = model.stat.extent
    near = model.vis.map.znear * extent
    far = model.vis.map.zfar * extent
    d = raw.astype(np.float64)
    return np.minimum(near / (1.0 - d * (1.0 - near / far)), far).astype(np.float32)


class RGBDCamera:
    """Renders one named camera of a physics. Rebinds itself when the physics' model changes."""

    def __init__(self, camera_name: str, width: int = 256, height: int = 256) -> None:
        for arg, value in (("width", width), ("height", height)):
            if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value <= 0:
                raise ValueError(f"camera {arg} must be a positive integer number of pixels, got {value!r}")
        self.camera_name = camera_name
        self.width, self.height = int(width), int(height)
        self._model_ptr: object | None = None
        self._key: tuple | None = None
        self._scene_key: tuple | None = None  # the state the scene was last prepared for
        self._frame: RGBD | None = None
        self.renders = 0  # passes actually rendered (cache misses), for benchmarks and tests
        # Room culling (`mjhot.render.culling.RoomCulling`): the task sets it for its house; None draws all.
        self.culling: RoomCulling | None = None

    def _bind(self, physics) -> None:
        model = physics.model.ptr
        offw, offh = model.vis.global_.offwidth, model.vis.global_.offheight
        if self.width > offw or self.height > offh:
            raise ValueError(
                f"camera size {self.width}x{self.height} exceeds the offscreen buffer {offw}x{offh}; "
                "raise <visual><global offwidth/offheight> in the model"
            )
        cam_id = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_CAMERA, self.camera_name)
        if cam_id < 0:
            names = [mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_CAMERA, i) for i in range(model.ncam)]
            raise ValueError(f"no camera named {self.camera_name!r} in the model; cameras are {names}")
        self._scene = mujoco.MjvScene(model, maxgeom=max(1000, model.ngeom + 200))
        self._option = mujoco.MjvOption()
        self._option.geomgroup[:] = CAMERA_GEOM_GROUPS
        self._camera = mujoco.MjvCamera()
        self._camera.type = mujoco.mjtCamera.mjCAMERA_FIXED
        self._camera.fixedcamid = cam_id
        self._rect = mujoco.MjrRect(0, 0, self.width, self.height)
        self._model_ptr = model
        self._key = None
        self._scene_key: tuple | None = None

    def _render_on_gl_thread(self, context: mujoco.MjrContext, rgb: np.ndarray, depth: np.ndarray) -> None:
        mujoco.mjr_setBuffer(mujoco.mjtFramebuffer.mjFB_OFFSCREEN, context)
        mujoco.mjr_render(self._rect, self._scene, context)
        mujoco.mjr_readPixels(rgb, depth, self._rect, context)

    def _update_scene(self, model: mujoco.MjModel, data: mujoco.MjData) -> None:
        mujoco.mjv_updateScene(model, data, self._option, None, self._camera, mujoco.mjtCatBit.mjCAT_ALL, self._scene)

    def _prepare_scene(self, model: mujoco.MjModel, data: mujoco.MjData) -> None:
        """The scene of the current view, through room culling where the task set it."""
        if self.culling is None:
            self._update_scene(model, data)
        else:
            hide = self.culling.hidden(
                model, data, self._camera.fixedcamid, model.cam_fovy[self._camera.fixedcamid], self.width / self.height
            )
            self.culling.render_culled(model, hide, lambda: self._update_scene(model, data))

    def _state_key(self, data: mujoco.MjData) -> tuple:
        return (data.time, data.qpos.tobytes(), data.mocap_pos.tobytes(), self.culling is None)  # props: mocap

    def render(self, physics) -> RGBD:
        """The current frame; rendered at most once per physics state (both observables share it)."""
        model, data = physics.model.ptr, physics.data.ptr
        if model is not self._model_ptr:
            self._bind(physics)
        key = self._state_key(data)
        if key == self._key and self._frame is not None:
            return self._frame
        self._prepare_scene(model, data)
        self._scene_key = key
        rgb = np.empty((self.height, self.width, 3), dtype=np.uint8)
        raw = np.empty((self.height, self.width), dtype=np.float32)
        with physics.contexts.gl.make_current() as ctx:
            ctx.call(self._render_on_gl_thread, physics.contexts.mujoco.ptr, rgb, raw)
        # The first buffer row is the bottom of the image.
        self._frame = RGBD(np.ascontiguousarray(rgb[::-1]), depth_to_metres(raw[::-1], model))
        self._key = key
        self.renders += 1
        return self._frame

    def could_show(self, physics, centres: np.ndarray, radii: np.ndarray) -> np.ndarray:
        """(n,) bool: whether each sphere (``centres`` (n, 3) in the world, ``radii`` (n,) m) reaches into this
        camera's view frustum (its field of view, in front of it and within the far plane). A sphere it says no to
        has no pixel in any render of the current state, so a caller may skip a pass that could only show such.

        :param physics: the physics whose camera pose is read (after its last forward pass).
        :param centres: the spheres' centres; ``radii`` their radii (a bound of what they stand for).
        """
        model, data = physics.model.ptr, physics.data.ptr
        if model is not self._model_ptr:
            self._bind(physics)
        cam = self._camera.fixedcamid
        rot = np.asarray(data.cam_xmat[cam], dtype=np.float64).reshape(3, 3)
        # The centres in the camera's frame: x right, y up, -z ahead.
        local = (np.asarray(centres, dtype=np.float64) - np.asarray(data.cam_xpos[cam])) @ rot
        x, y, ahead = local[:, 0], local[:, 1], -local[:, 2]
        r = np.asarray(radii, dtype=np.float64)
        half_y = np.radians(float(model.cam_fovy[cam])) / 2
        half_x = np.arctan(np.tan(half_y) * self.width / self.height)
        far = float(model.vis.map.zfar * model.stat.extent)
        out = (ahead + r < 0) | (ahead - r > far)
        for offset, half in ((x, half_x), (y, half_y)):  # signed distances to the side planes, outward positive
            out |= offset * np.cos(half) - ahead * np.sin(half) > r
            out |= -offset * np.cos(half) - ahead * np.sin(half) > r
        return ~out

    def _segment_on_gl_thread(self, context: mujoco.MjrContext, rgb: np.ndarray) -> None:
        mujoco.mjr_setBuffer(mujoco.mjtFramebuffer.mjFB_OFFSCREEN, context)
        mujoco.mjr_render(self._rect, self._scene, context)
        mujoco.mjr_readPixels(rgb, None, self._rect, context)

    def segment(self, physics) -> np.ndarray:
        """(H, W) int32: the geom id each pixel of the current view shows, -1 for none (sky, far plane).

        A separate pass with MuJoCo's segmentation colours (every geom drawn in a flat colour that encodes
        its scene index), culled like `render`: for labels and tests, not for the robot's own frames."""
        model, data = physics.model.ptr, physics.data.ptr
        if model is not self._model_ptr:
            self._bind(physics)
        key = self._state_key(data)
        if key != self._scene_key:  # the scene `render` made of this state serves as it is
            self._prepare_scene(model, data)
            self._scene_key = key
        scene = self._scene
        seg, idcolor = mujoco.mjtRndFlag.mjRND_SEGMENT, mujoco.mjtRndFlag.mjRND_IDCOLOR
        rgb = np.empty((self.height, self.width, 3), dtype=np.uint8)
        scene.flags[seg] = scene.flags[idcolor] = 1
        try:
            with physics.contexts.gl.make_current() as ctx:
                ctx.call(self._segment_on_gl_thread, physics.contexts.mujoco.ptr, rgb)
        finally:
            scene.flags[seg] = scene.flags[idcolor] = 0
        codes = rgb[::-1].astype(np.int32)
        index = codes[..., 0] | (codes[..., 1] << 8) | (codes[..., 2] << 16)  # scene index + 1, 0: none
        lookup = np.full(scene.ngeom + 1, -1, dtype=np.int32)
        for i in range(scene.ngeom):
            g = scene.geoms[i]
            if g.objtype == mujoco.mjtObj.mjOBJ_GEOM:
                lookup[i + 1] = g.objid
        index[index > scene.ngeom] = 0
        return lookup[index]
