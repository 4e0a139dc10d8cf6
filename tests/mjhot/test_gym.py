from dataclasses import replace

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from stable_baselines3.common.env_checker import check_env as sb3_check_env

import mjhot  # noqa: F401 - registers mjhot/LongHOT-v0 and mjhot/ObjectNav-v0
from mjhot.episodes.dataset import load_dataset


@pytest.fixture(scope="module")
def env():
    # One house of train_mini: the checkers reset many times, and another house at a reset is a new build.
    ds = load_dataset("train_mini")
    first = (ds.episodes[0].house_size, ds.episodes[0].house_seed)
    one_house = replace(ds, episodes=[e for e in ds.episodes if (e.house_size, e.house_seed) == first])
    e = gym.make("mjhot/LongHOT-v0", dataset=one_house, max_steps=30)
    yield e
    e.close()


def test_gymnasium_and_sb3_checkers_pass(env):
    check_env(env.unwrapped, skip_render_check=True)
    sb3_check_env(env.unwrapped, warn=True)


def test_camera_frames_are_sb3_images(env):
    """Channel-first uint8 RGB and depth (depth over 0..DEPTH_IMAGE_RANGE_M m), which SB3 sends to CNNs."""
    from stable_baselines3.common.preprocessing import is_image_space

    from mjhot.gym import DEPTH_IMAGE_RANGE_M, depth_image

    rgb, depth = env.observation_space["robot/rgb"], env.observation_space["robot/depth"]
    assert rgb.shape == (3, 256, 256) and depth.shape == (1, 256, 256)
    assert rgb.dtype == depth.dtype == np.uint8 and is_image_space(rgb) and is_image_space(depth)
    obs, _ = env.reset(seed=1)
    frame = env.unwrapped._last.observation
    assert np.array_equal(obs["robot/rgb"], np.moveaxis(frame["robot/rgb"], -1, 0))
    assert np.array_equal(obs["robot/depth"], depth_image(frame["robot/depth"]))
    assert depth_image(np.array([[0.0, DEPTH_IMAGE_RANGE_M / 2, 99.0]]))[0].tolist() == [[0, 128, 255]]


def test_spaces_steps_and_truncation(env):
    assert env.action_space == gym.spaces.Discrete(5)
    assert set(env.observation_space) == {"robot/rgb", "robot/depth", "hand_state", "goal_state", "prev_action"}
    obs, info = env.reset(seed=3)
    assert env.observation_space.contains(obs)
    for i in range(40):
        obs, reward, terminated, truncated, info = env.step(i % 3)
        assert np.isfinite(reward) and "reward_terms" in info
        if terminated or truncated:
            break
    assert truncated and not terminated and i == 29


def test_seeded_resets_repeat(env):
    a, _ = env.reset(seed=11)
    b, _ = env.reset(seed=11)
    assert all(np.array_equal(a[k], b[k]) for k in a)


@pytest.mark.slow  # tests/policies/learned/test_objectnav_training.py trains SB3 PPO on this env by default
def test_objectnav_env_trains_with_sb3_ppo_as_it_is():
    """`PPO("MultiInputPolicy", gymnasium.make("mjhot/ObjectNav-v0", ...))`: CNNs on the images, a small
    policy at 64 x 64, and a few updates run."""
    from stable_baselines3 import PPO
    from stable_baselines3.common.torch_layers import NatureCNN

    from mjhot.house import generate_house
    from mjhot.tasks.objectnav import sample_objectnav_episodes

    scenes = load_dataset("val_mini").episodes[:2]
    house = generate_house(scenes[0].house_seed, scenes[0].house_size)
    episodes = sample_objectnav_episodes(house, scenes, 3, seed=0)
    e = gym.make("mjhot/ObjectNav-v0", episodes=episodes, camera={"width": 64, "height": 64}, max_steps=20)
    try:
        assert e.action_space == gym.spaces.Discrete(3)
        assert set(e.observation_space) == {"robot/rgb", "robot/depth", "objectgoal"}
        sb3_check_env(e.unwrapped, warn=True)
        model = PPO("MultiInputPolicy", e, n_steps=16, batch_size=8, n_epochs=1, device="cpu", seed=0)
        extractors = model.policy.features_extractor.extractors
        assert isinstance(extractors["robot/rgb"], NatureCNN) and isinstance(extractors["robot/depth"], NatureCNN)
        assert sum(p.numel() for p in model.policy.parameters()) < 2_000_000
        model.learn(32)
        assert model.num_timesteps == 32
    finally:
        e.close()


@pytest.fixture
def moviepy(monkeypatch):
    """MoviePy, which Gymnasium's RecordVideo and SB3's VecVideoRecorder write videos with; where it is not
    installed (the pinned Pillow is newer than MoviePy takes), a stand-in of its one class they use,
    writing the frames with imageio-ffmpeg as mjhot's own videos are."""
    try:
        import moviepy  # noqa: F401

        return
    except ImportError:
        pass
    import sys
    import types

    from mjhot.render.video import VideoWriter

    class ImageSequenceClip:
        def __init__(self, frames, fps):
            self.frames, self.fps = list(frames), fps

        def write_videofile(self, path, logger=None):
            with VideoWriter(path, fps=self.fps) as writer:
                for frame in self.frames:
                    writer.write(frame)

    names = ("moviepy", "moviepy.video", "moviepy.video.io", "moviepy.video.io.ImageSequenceClip")
    for name in names:
        monkeypatch.setitem(sys.modules, name, types.ModuleType(name))
    sys.modules["moviepy.video.io.ImageSequenceClip"].ImageSequenceClip = ImageSequenceClip


def _frames(path) -> int:
    import imageio.v3 as iio

    return len(list(iio.imiter(path)))


def test_render_mode_and_the_video_recorders_of_gymnasium_and_sb3(tmp_path, moviepy):
    """`gymnasium.make(..., render_mode="rgb_array")` for both envs, as the video recorders need."""
    from gymnasium.wrappers import RecordVideo
    from stable_baselines3.common.vec_env import DummyVecEnv, VecVideoRecorder

    from mjhot.house import generate_house
    from mjhot.tasks.objectnav import sample_objectnav_episodes

    ds = load_dataset("train_mini")
    scenes = [
        e for e in ds.episodes if (e.house_size, e.house_seed) == (ds.episodes[0].house_size, ds.episodes[0].house_seed)
    ]
    one_house = replace(ds, episodes=scenes)
    small = dict(camera={"width": 64, "height": 48}, max_steps=5, visuals="flat")
    base = gym.make("mjhot/LongHOT-v0", dataset=one_house, render_mode="rgb_array", **small)
    env = RecordVideo(base, str(tmp_path / "gym"), episode_trigger=lambda e: e == 0, disable_logger=True)
    env.reset(seed=0)
    assert env.render().shape == (48, 64, 3)
    done = False
    while not done:
        _, _, terminated, truncated, _ = env.step(1)
        done = terminated or truncated
    # SB3's recorder over the same env (its reset ends RecordVideo's first episode, which writes the video).
    venv = VecVideoRecorder(DummyVecEnv([lambda: env]), str(tmp_path / "sb3"), lambda step: step == 0, video_length=3)
    venv.reset()
    for _ in range(3):
        venv.step([2])
    venv.close()
    assert [_frames(p) for p in (tmp_path / "gym").glob("*.mp4")] == [6]  # the reset's frame and 5 steps'
    assert [_frames(p) for p in (tmp_path / "sb3").glob("*.mp4")] == [4]
    house = generate_house(scenes[0].house_seed, scenes[0].house_size)
    episodes = sample_objectnav_episodes(house, scenes[:1], 1, seed=0)
    nav = gym.make("mjhot/ObjectNav-v0", episodes=episodes, render_mode="rgb_array", **small)
    try:
        assert nav.unwrapped.render_mode == "rgb_array"
        nav.reset(seed=0)
        assert nav.render().shape == (48, 64, 3)
    finally:
        nav.close()
    with pytest.raises(ValueError, match=r"render_mode 'human': these environments render 'rgb_array' only"):
        gym.make("mjhot/LongHOT-v0", dataset=one_house, render_mode="human")
