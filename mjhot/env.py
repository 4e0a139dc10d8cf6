"""Factories for composer environments set up the way mjhot tasks expect."""

from __future__ import annotations

import dm_env
import numpy as np
from dm_control import composer

from mjhot.episodes.dataset import EpisodeDataset, load_dataset
from mjhot.house import House, generate_house
from mjhot.house.appearance import DEFAULT_VISUALS
from mjhot.robot import CameraConfig, DiffDriveRobot, SensorNoise, sensor_noise
from mjhot.tasks.longhot import LongHOT
from mjhot.tasks.roam import Roam


class CompiledOnce(composer.Environment):
    """composer's Environment, compiling the house once. composer compiles the task's MJCF when the
    environment is built and, unless told to recompile every episode, again at the first reset, after the
    ``initialize_episode_mjcf`` hooks that may change the model; mjhot's tasks and entities change no MJCF
    between episodes (none has such a hook), so the first compile serves the first episode too: the same
    model, one MJCF text and compile (about a second in a large house) fewer per environment."""

    def __init__(self, *args, **kwargs) -> None:
        super().__init__(*args, **kwargs)
        self._mjcf_never_compiled = False


def make_environment(task: composer.Task, seed: int | np.random.RandomState = 0) -> composer.Environment:
    """A composer Environment over ``task``: the house compiles once, observations carry no buffer axis."""
    random_state = seed if isinstance(seed, np.random.RandomState) else np.random.RandomState(int(seed))
    return CompiledOnce(
        task,
        random_state=random_state,
        recompile_mjcf_every_episode=False,
        strip_singleton_obs_buffer_dim=True,
    )


def make_roam_env(
    seed: int = 0,
    size: str = "medium",
    *,
    house: House | None = None,
    camera: CameraConfig | None = None,
    sensors: str | SensorNoise = "paper",
    action_mode: str = "discrete",
    max_steps: int = 500,
    visuals: str = DEFAULT_VISUALS,
) -> composer.Environment:
    """The robot roaming house ``seed`` of ``size`` (or a given ``house``); see `mjhot.tasks.roam.Roam`.
    ``sensors``: the noise preset (`mjhot.robot.noise`: ``"paper"``, noiseless, or ``"noisy"``) or a
    `SensorNoise`. ``visuals``: the house's look, "flat" or "realistic" (`mjhot.house.appearance`)."""
    house = house or generate_house(seed, size)
    robot = DiffDriveRobot(camera=camera, sensors=sensors)
    return make_environment(Roam(house, robot, action_mode=action_mode, max_steps=max_steps, visuals=visuals), seed)


class HouseSwitchingEnvironment(dm_env.Environment):
    """A dm_env over episodes in several houses: one composer Environment per house, built when the next
    episode is in another house (a new house costs one MJCF compile; episodes are grouped by house).
    ``keep_houses``: how many built houses stay open (the most recently used), so that cycling through a few
    houses, as a trainer does with short episodes, compiles each once and keeps its task's geodesic fields;
    each open house holds its own model, data and renderer (tens of MB for a large house)."""

    def __init__(
        self, episodes: list, make_task, seed: int = 0, order: str = "sequential", keep_houses: int = 1
    ) -> None:
        if not episodes:
            raise ValueError("no episodes")
        if order not in ("sequential", "random"):
            raise ValueError(f"order must be 'sequential' or 'random', got {order!r}")
        if int(keep_houses) < 1:
            raise ValueError(f"keep_houses must be at least 1 (the house in use), got {keep_houses}")
        self._episodes = list(episodes)
        self._make_task = make_task
        self._rng = np.random.default_rng(seed)
        self._seed = seed
        self._order = order
        self._cursor = 0
        self._generate = generate_house
        self._keep = int(keep_houses)
        self._open: dict[tuple[str, int], composer.Environment] = {}  # least recently used first
        self._env: composer.Environment | None = None
        self._key: tuple[str, int] | None = None
        self._next = None
        self._switch(self._episodes[0])

    def _switch(self, episode) -> bool:
        key = (episode.house_size, episode.house_seed)
        if key == self._key:
            return False
        env = self._open.pop(key, None)
        if env is None:
            while len(self._open) >= self._keep:
                self._open.pop(next(iter(self._open))).close()
            house = self._generate(episode.house_seed, episode.house_size)
            mine = [e for e in self._episodes if (e.house_size, e.house_seed) == key]
            env = make_environment(self._make_task(house, mine), 0)  # reseeded on every reset
        self._open[key] = env
        self._env, self._key = env, key
        return True

    @property
    def env(self) -> composer.Environment:
        assert self._env is not None
        return self._env

    @property
    def task(self):
        return self.env.task

    @property
    def physics(self):
        return self.env.physics

    def seed(self, seed: int) -> None:
        """Restart the episode order and the inner environment's random state from ``seed``."""
        self._rng = np.random.default_rng(seed)
        self._cursor = 0
        self._seed = seed
        self.env.random_state.seed(seed)

    def set_next_episode(self, episode) -> None:
        self._next = episode

    def reset(self) -> dm_env.TimeStep:
        if self._next is not None:
            episode, self._next = self._next, None
        elif self._order == "random":
            episode = self._episodes[int(self._rng.integers(len(self._episodes)))]
        else:
            episode = self._episodes[self._cursor % len(self._episodes)]
            self._cursor += 1
        # Drawn on every reset, whether or not the house changes, so the sequence depends only on the seed.
        state_seed = int(self._rng.integers(2**31))
        self._switch(episode)
        self.env.random_state.seed(state_seed)
        self.env.task.set_next_episode(episode)
        return self.env.reset()

    def step(self, action) -> dm_env.TimeStep:
        return self.env.step(action)

    def observation_spec(self):
        return self.env.observation_spec()

    def action_spec(self):
        return self.env.action_spec()

    def reward_spec(self):
        return self.env.reward_spec()

    def discount_spec(self):
        return self.env.discount_spec()

    def close(self) -> None:
        for env in self._open.values():
            env.close()
        self._open.clear()
        self._env, self._key = None, None


def make_longhot_env(
    dataset: str | object = "standard",
    *,
    config=None,
    camera: CameraConfig | None = None,
    sensors: str | SensorNoise = "paper",
    seed: int = 0,
    order: str = "sequential",
    episodes: list | None = None,
) -> dm_env.Environment:
    """Long-HOT over a dataset (a shipped name, a json.gz path, or an EpisodeDataset).

    One house: the composer Environment itself. Several: a `HouseSwitchingEnvironment`. ``sensors``: the
    robot's noise preset (``"paper"``, noiseless as in the paper; ``"noisy"``) or a `SensorNoise`.
    """
    sensors = sensor_noise(sensors)  # an unknown preset fails here, not at the first house

    if episodes is None:
        ds = dataset if isinstance(dataset, EpisodeDataset) else load_dataset(dataset)  # type: ignore[arg-type]
        episodes = ds.episodes

    def make_task(house: House, eps: list) -> LongHOT:
        robot = DiffDriveRobot(camera=camera, sensors=sensors)
        return LongHOT(house, eps, robot, config)

    return make_episodes_env(list(episodes), make_task, seed=seed, order=order)


def make_episodes_env(
    episodes: list, make_task, seed: int = 0, order: str = "sequential", keep_houses: int = 1
) -> dm_env.Environment:
    """An environment over ``episodes`` (anything with ``house_size`` and ``house_seed``), with
    ``make_task(house, episodes_of_that_house)`` building the task: one house, the composer Environment
    itself; several, a `HouseSwitchingEnvironment` (``keep_houses`` of them open at once)."""
    if not episodes:
        raise ValueError("no episodes: an environment needs at least one")
    houses = {(e.house_size, e.house_seed) for e in episodes}
    if len(houses) == 1:
        first = episodes[0]
        return make_environment(make_task(generate_house(first.house_seed, first.house_size), list(episodes)), seed)
    return HouseSwitchingEnvironment(list(episodes), make_task, seed=seed, order=order, keep_houses=keep_houses)
