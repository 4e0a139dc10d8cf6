"""The one adapter between composer and Gymnasium: a dm_env environment as a `gymnasium.Env` with a Dict
observation space and a Discrete action space, ready for stable-baselines3.

With ``images=True`` (the default of the mjhot envs) the camera's frames are what SB3 takes as images: the
RGB frame as (3, H, W) uint8 and the depth as (1, H, W) uint8 over 0..`DEPTH_IMAGE_RANGE_M` m (about 4 cm a
level), both channel-first, so `PPO("MultiInputPolicy", env)` gives each a CNN (NatureCNN) instead of
flattening a float depth image into an MLP (21M parameters at 256 x 256). ``images=False`` keeps the
observations as the composer task gives them (H, W, 3 uint8 and H, W float metres).

`import mjhot` registers ``mjhot/LongHOT-v0`` and ``mjhot/ObjectNav-v0``, so
`gymnasium.make("mjhot/LongHOT-v0", dataset="train_mini")` works after it (``render_mode="rgb_array"``, the
one mode, for Gymnasium's ``RecordVideo`` and SB3's ``VecVideoRecorder``: `render` gives the camera's frame);
``gymnasium.make("mjhot.gym:mjhot/LongHOT-v0")`` needs no import at all (Gymnasium 1.x dropped entry-point
plugins).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any, ClassVar

import dm_env
import gymnasium as gym
import numpy as np
from dm_env import specs
from gymnasium import spaces

from mjhot import GYM_ENV_IDS
from mjhot.env import make_longhot_env
from mjhot.robot import CameraConfig
from mjhot.tasks.longhot import LongHOTConfig
from mjhot.tasks.objectnav import ObjectNavConfig, make_objectnav_env, objectnav_episodes

# Depth images for SB3: 0..DEPTH_IMAGE_RANGE_M metres onto 0..255 (farther saturates; indoors most returns are
# nearer, and the robot's obstacle band is under 1 m).
DEPTH_IMAGE_RANGE_M = 10.0
IMAGE_KEYS = ("robot/rgb", "robot/depth")

# Known ranges of observations whose composer specs carry no bounds.
BOUNDS: dict[str, tuple[float, float]] = {
    "hand_state": (0.0, 1.0),
    "goal_state": (0.0, 1.0),
    "prev_action": (-1.0, 4.0),
    "objectgoal": (0.0, 1.0),
    "robot/depth": (0.0, 30.0),
}


def _space(spec: specs.Array, bounds: tuple[float, float] | None = None) -> spaces.Space:
    dtype = np.dtype(spec.dtype)
    if bounds is not None:
        low, high = np.full(spec.shape, bounds[0], dtype), np.full(spec.shape, bounds[1], dtype)
        return spaces.Box(low, high, spec.shape, dtype)
    if isinstance(spec, specs.DiscreteArray):
        return spaces.Discrete(spec.num_values)
    if isinstance(spec, specs.BoundedArray):
        return spaces.Box(
            np.broadcast_to(spec.minimum, spec.shape).astype(dtype),
            np.broadcast_to(spec.maximum, spec.shape).astype(dtype),
            spec.shape,
            dtype,
        )
    if dtype == np.uint8:
        return spaces.Box(0, 255, spec.shape, dtype)
    if np.issubdtype(dtype, np.integer):
        info = np.iinfo(dtype)
        return spaces.Box(info.min, info.max, spec.shape, dtype)
    return spaces.Box(-np.inf, np.inf, spec.shape, dtype)


def depth_image(depth: np.ndarray) -> np.ndarray:
    """(H, W) metres -> (1, H, W) uint8 over 0..`DEPTH_IMAGE_RANGE_M` (see the module docstring)."""
    scaled = np.asarray(depth, dtype=np.float32) * (255.0 / DEPTH_IMAGE_RANGE_M) + 0.5
    return np.clip(scaled, 0, 255).astype(np.uint8)[None]


def subsample(image: np.ndarray, size: int) -> np.ndarray:
    """The pixels of an (H, W, ...) frame nearest the pixel centres of a ``size`` x ``size`` camera with the
    same field of view: what that camera's own (point-sampled) render shows, near enough."""
    h, w = image.shape[:2]
    rows = ((np.arange(size) + 0.5) * h / size).astype(np.int64)
    cols = ((np.arange(size) + 0.5) * w / size).astype(np.int64)
    return image[rows][:, cols]


def sb3_images(rgb: np.ndarray, depth: np.ndarray, size: int) -> tuple[np.ndarray, np.ndarray]:
    """A camera's (H, W, 3) RGB and (H, W) depth frames as a policy trained at ``size`` px on these envs sees
    them: (3, size, size) and (1, size, size) uint8 (`subsample`, `depth_image`)."""
    small = np.ascontiguousarray(np.moveaxis(subsample(rgb, size), -1, 0))
    return small, depth_image(subsample(depth, size))


def _image(key: str, spec: specs.Array) -> tuple[spaces.Box, Callable[[np.ndarray], np.ndarray]]:
    """The channel-first uint8 space of a camera observation, and the conversion to it."""
    h, w = spec.shape[:2]
    if key == "robot/depth":
        return spaces.Box(0, 255, (1, h, w), np.uint8), depth_image
    return spaces.Box(0, 255, (3, h, w), np.uint8), lambda rgb: np.ascontiguousarray(np.moveaxis(rgb, -1, 0))


def _gym_shape(spec: specs.Array) -> specs.Array:
    """Scalars become (1,) vectors and single-channel images (H, W, 1), the layouts SB3's policies read."""
    if spec.shape == ():
        return spec.replace(shape=(1,))
    if len(spec.shape) == 2 and min(spec.shape) > 8:
        return spec.replace(shape=(*spec.shape, 1))
    return spec


RENDER_MODES = ("rgb_array",)


def _render_mode(mode: str | None) -> str | None:
    if mode is not None and mode not in RENDER_MODES:
        raise ValueError(
            f"render_mode {mode!r}: these environments render {', '.join(map(repr, RENDER_MODES))} only (the "
            "camera's frame; Gymnasium's RecordVideo and SB3's VecVideoRecorder take it) or None"
        )
    return mode


class DmEnvToGym(gym.Env):
    """Wraps a dm_env.Environment. ``keys`` picks observations (default: all); ``info_fn(env)`` adds info;
    ``images``: the camera's frames as SB3 images (see the module docstring); ``render_mode``: "rgb_array"
    (`render` gives the camera's last RGB frame, H x W x 3) or None (no frames)."""

    metadata: ClassVar[dict] = {"render_modes": list(RENDER_MODES), "render_fps": 10}

    def __init__(
        self,
        env: dm_env.Environment,
        keys: Sequence[str] | None = None,
        info_fn: Callable[[dm_env.Environment], dict] | None = None,
        render_key: str = "robot/rgb",
        images: bool = False,
        render_mode: str | None = "rgb_array",
    ) -> None:
        self.render_mode = _render_mode(render_mode)
        self._env = env
        obs_spec = env.observation_spec()
        self._keys = list(keys) if keys is not None else sorted(obs_spec)
        missing = [k for k in self._keys if k not in obs_spec]
        if missing:
            raise ValueError(f"observations {missing} not in the environment; it has {sorted(obs_spec)}")
        self._convert: dict[str, Callable[[np.ndarray], np.ndarray]] = {}
        obs_spaces: dict[str, spaces.Space] = {}
        for k in self._keys:
            if images and k in IMAGE_KEYS:
                obs_spaces[k], self._convert[k] = _image(k, obs_spec[k])
            else:
                obs_spaces[k] = _space(_gym_shape(obs_spec[k]), BOUNDS.get(k))
        self.observation_space = spaces.Dict(obs_spaces)
        self.action_space = _space(env.action_spec())
        self._info_fn = info_fn
        self._render_key = render_key
        self._last: dm_env.TimeStep | None = None

    @property
    def dm_env(self) -> dm_env.Environment:
        return self._env

    def _obs(self, ts: dm_env.TimeStep) -> dict[str, np.ndarray]:
        out = {}
        for k in self._keys:
            space = self.observation_space[k]
            if k in self._convert:
                out[k] = self._convert[k](np.asarray(ts.observation[k]))
            else:
                out[k] = np.asarray(ts.observation[k], dtype=space.dtype).reshape(space.shape)
        return out

    def _info(self) -> dict:
        return self._info_fn(self._env) if self._info_fn else {}

    def reset(self, *, seed: int | None = None, options: dict | None = None) -> tuple[dict, dict]:
        super().reset(seed=seed)
        if seed is not None:
            if hasattr(self._env, "seed"):
                self._env.seed(seed)
            elif hasattr(self._env, "random_state"):
                self._env.random_state.seed(seed)
        self._last = self._env.reset()
        return self._obs(self._last), self._info()

    def step(self, action: Any) -> tuple[dict, float, bool, bool, dict]:
        if isinstance(self.action_space, spaces.Discrete):
            action = int(np.asarray(action).reshape(()))
            if not self.action_space.contains(action):
                raise ValueError(f"action {action} outside {self.action_space}")
        ts = self._env.step(action)
        self._last = ts
        terminated = ts.last() and ts.discount == 0.0
        truncated = ts.last() and not terminated
        return self._obs(ts), float(ts.reward or 0.0), bool(terminated), bool(truncated), self._info()

    def render(self) -> np.ndarray | None:
        if self._last is None or self.render_mode is None:
            return None
        return np.asarray(self._last.observation[self._render_key])  # H, W, 3 as the camera gives it

    def close(self) -> None:
        # Idempotent, as Gymnasium asks: a second close would free the dm_control physics twice.
        if not getattr(self, "_closed", False):
            self._closed = True
            self._env.close()


def _longhot_info(env: dm_env.Environment) -> dict:
    task = env.task
    info = dict(task.last_info)
    info["episode_id"] = task.episode.episode_id
    return info


def make_longhot_gym(
    dataset: str = "train_mini",
    keys: Sequence[str] | None = ("robot/rgb", "robot/depth", "hand_state", "goal_state", "prev_action"),
    seed: int = 0,
    order: str = "random",
    images: bool = True,
    render_mode: str | None = "rgb_array",
    **config: Any,
) -> DmEnvToGym:
    """Long-HOT over ``dataset`` as a Gymnasium env; ``config`` fields go to `LongHOTConfig`, except
    ``camera`` (`CameraConfig` or its fields as a dict) and ``sensors`` (the noise preset, ``"paper"`` by
    default), which go to the robot. ``images``: SB3 images (see the module docstring). ``render_mode``:
    "rgb_array" (the camera's frame) or None."""
    _render_mode(render_mode)
    camera = _camera(config.pop("camera", None))
    sensors = config.pop("sensors", "paper")
    env = make_longhot_env(
        dataset, config=LongHOTConfig(**config), camera=camera, sensors=sensors, seed=seed, order=order
    )
    return DmEnvToGym(env, keys=keys, info_fn=_longhot_info, images=images, render_mode=render_mode)


def _camera(camera: Any) -> Any:
    if camera is None or isinstance(camera, CameraConfig):
        return camera
    try:
        return CameraConfig(**dict(camera))
    except TypeError as e:
        raise ValueError(f"camera: {e} (fields: width, height, fovy, mount_height)") from None


def _objectnav_info(env: dm_env.Environment) -> dict:
    task = env.task
    info = dict(task.last_info)
    info["episode_id"] = task.episode.episode_id
    info["target"] = int(task.episode.target)
    return info


def make_objectnav_gym(
    dataset: str = "train_mini",
    per_house: int = 20,
    episodes: Sequence[Any] | None = None,
    keys: Sequence[str] | None = ("robot/rgb", "robot/depth", "objectgoal"),
    seed: int = 0,
    sampling_seed: int = 0,
    order: str = "random",
    images: bool = True,
    starts: str = "any",
    render_mode: str | None = "rgb_array",
    **config: Any,
) -> DmEnvToGym:
    """ObjectNav (`mjhot.tasks.objectnav`) as a Gymnasium env: ``episodes``, or ``per_house`` sampled in each
    house of the Long-HOT ``dataset`` (from ``sampling_seed``, with ``starts`` "any" or "in_view").
    ``config`` fields go to `ObjectNavConfig`, except ``camera`` and ``sensors``, which go to the robot.
    ``images``: SB3 images. ``render_mode``: "rgb_array" (the camera's frame) or None."""
    _render_mode(render_mode)
    camera = _camera(config.pop("camera", None))
    sensors = config.pop("sensors", "paper")
    cfg = ObjectNavConfig(**config)
    if episodes is None:
        episodes = objectnav_episodes(dataset, per_house=per_house, seed=sampling_seed, starts=starts)
    env = make_objectnav_env(episodes, config=cfg, camera=camera, sensors=sensors, seed=seed, order=order)
    return DmEnvToGym(env, keys=keys, info_fn=_objectnav_info, images=images, render_mode=render_mode)


def register_envs() -> None:
    """Gymnasium entry point: registers `mjhot.GYM_ENV_IDS`."""
    for env_id, entry_point in GYM_ENV_IDS.items():
        if env_id not in gym.registry:
            gym.register(id=env_id, entry_point=entry_point, disable_env_checker=True)


register_envs()
