"""HTPAgent: assembled from configuration, module slots swap independently, the controller interrupts on a
changed decision, no privileged observation is read, the Fig. 4 frame renders, and an episode succeeds."""

from __future__ import annotations

import json
from collections.abc import Mapping

import dm_env
import numpy as np
import pytest

from mjhot.agents import Agent
from mjhot.env import make_longhot_env
from mjhot.episodes.dataset import load_dataset
from policies.htp import PRESETS, HTPAgent, HTPConfig, HTPNearestFrontier
from policies.htp.closeness import ColourCloseness, RandomCloseness
from policies.htp.controller import PlannerController
from policies.htp.exploration import NearestFrontierScorer, RandomScorer
from policies.htp.memory import GraphMemory, ViewMemory
from policies.htp.objectnav import RandomizedObjectNav, ServoObjectNav
from policies.htp.render import render_frame, render_topdown
from tests.policies.htp.contexts import longhot_info

K = 4


# -- composition ----------------------------------------------------------------------------------------
def test_from_config_names_every_module() -> None:
    agent = HTPAgent.from_config(
        {"scorer": "nearest_frontier", "closeness": "colour", "object_nav": "servo", "planner": "astar"}
    )
    assert isinstance(agent, Agent) and not agent.requires_privileged
    m = agent.modules
    assert isinstance(m["scorer"], NearestFrontierScorer)
    assert isinstance(m["closeness"], ColourCloseness)
    assert isinstance(m["object_nav"], ServoObjectNav)
    assert isinstance(m["planner"], PlannerController) and m["planner"].name == "astar"
    assert all(isinstance(getattr(mod, "name", None), str) for mod in m.values())


def test_swapping_one_module_leaves_the_others_alone() -> None:
    base = {k: type(v) for k, v in HTPAgent().modules.items()}
    for slot, value, cls in (
        ("closeness", "random", RandomCloseness),
        ("scorer", "random", RandomScorer),
    ):
        swapped = {k: type(v) for k, v in HTPAgent(**{slot: value}).modules.items()}
        assert swapped[slot] is cls
        assert {k: v for k, v in swapped.items() if k != slot} == {k: v for k, v in base.items() if k != slot}
    ablated = HTPAgent(preset="random_object_nav")
    assert isinstance(ablated.object_nav, RandomizedObjectNav) and ablated.object_nav.p == 0.5
    assert isinstance(ablated.object_nav.inner, ServoObjectNav)
    no_graph = HTPAgent(preset="no_graph")
    assert isinstance(no_graph.memory, ViewMemory) and no_graph.pickdrop.memory is no_graph.memory
    assert isinstance(HTPAgent().memory, GraphMemory)
    assert HTPAgent(planner="ompl").controller.name == "ompl"


def test_module_options_presets_and_json_files(tmp_path) -> None:
    agent = HTPAgent(scorer={"name": "nearest_frontier", "commit": 2.5}, t_p=17)
    assert agent.scorer.commit == 2.5 and agent.pickdrop.t_p == 17
    ablations = {"no_graph", "random_closeness", "random_exploration", "random_object_nav"}
    assert set(PRESETS) == {"nearest_frontier", "cnn", "nearest_paper", "gcn", "potential", *ablations}
    path = tmp_path / "htp.json"
    path.write_text(json.dumps({"preset": "random_exploration", "l_th": 3.0}))
    agent = HTPAgent.from_config(path)
    assert isinstance(agent.scorer, RandomScorer) and agent.config.l_th == 3.0
    assert HTPConfig.from_dict({"preset": "no_graph"}).memory == "view"
    assert isinstance(HTPNearestFrontier().scorer, NearestFrontierScorer)


def test_bad_configuration_is_named() -> None:
    with pytest.raises(ValueError, match="unknown scorer 'gnn'"):
        HTPAgent(scorer="gnn")
    with pytest.raises(ValueError, match="unknown HTP config keys"):
        HTPAgent(lth=2.0)
    with pytest.raises(ValueError, match="unknown HTP preset"):
        HTPAgent(preset="oracle")
    with pytest.raises(ValueError, match="bad options for scorer"):
        HTPAgent(scorer={"name": "nearest_frontier", "speed": 3})
    with pytest.raises(ValueError, match="random_object_nav"):
        HTPAgent(random_object_nav=1.5)
    with pytest.raises(ValueError, match="drop_before_search"):
        HTPAgent(drop_before_search=-1)
    # A value of the wrong type is named with the type it needs, not a failed comparison's TypeError.
    with pytest.raises(ValueError, match=r"HTP config 't_p' must be an integer, got '30' \(str\)"):
        HTPConfig.from_dict({"t_p": "30"})
    with pytest.raises(ValueError, match="'l_th' must be a number, got '2'"):
        HTPAgent(l_th="2")
    with pytest.raises(ValueError, match="'initial_scan' must be true or false, got 1"):
        HTPAgent(initial_scan=1)
    with pytest.raises(ValueError, match=r"'scorer' must be a module name or \{\"name\""):
        HTPAgent(scorer=3)


def test_a_variant_takes_a_json_file_as_its_content(tmp_path) -> None:
    """`mjhot evaluate --config FILE.json` hands the agent the file's content: a registered variant's preset
    under a partial file's slots, whether it is given the file or its content."""
    from policies.htp.agent import HTPNearestPaper

    path = tmp_path / "partial.json"
    path.write_text(json.dumps({"t_p": 40}))
    by_file = HTPNearestPaper(path).config
    assert by_file == HTPConfig.from_dict({"preset": "nearest_paper", "t_p": 40}) and by_file.closeness == "cnn"


# -- the high-level controller inside the agent, on synthetic frames ------------------------------------
def _frame(patches: dict[tuple[int, int, int], float] | None = None) -> tuple[np.ndarray, np.ndarray]:
    """A grey view of a wall 3 m ahead, with coloured patches (rgb -> depth) standing on the floor."""
    rgb = np.full((256, 256, 3), 128, np.uint8)
    depth = np.full((256, 256), 3.0, np.float32)
    for i, (colour, d) in enumerate((patches or {}).items()):
        cols = slice(100 + 30 * i, 116 + 30 * i)
        rgb[145:165, cols] = colour
        depth[145:165, cols] = d
    return rgb, depth


def _obs(rgb, depth, hand=None, delivered=None) -> dict:
    return {
        "robot/rgb": rgb,
        "robot/depth": depth,
        "robot/pose": np.array([1.0, 2.0, 0.0]),
        "hand_state": np.zeros(K + 1, np.float32) if hand is None else np.asarray(hand, np.float32),
        "goal_state": np.zeros(K, np.float32) if delivered is None else np.asarray(delivered, np.float32),
        "prev_action": np.array(-1),
    }


def _ts(obs, first=False) -> dm_env.TimeStep:
    return dm_env.restart(obs) if first else dm_env.transition(0.0, obs)


RED = (230, 13, 13)
YELLOW = (250, 217, 0)


def test_the_controller_interrupts_when_the_decision_changes() -> None:
    agent = HTPAgent()
    agent.configure(longhot_info())
    blank = _obs(*_frame())
    for t in range(11):  # the initial look around
        agent(_ts(blank, first=t == 0))
    assert agent.subtask is None
    agent(_ts(blank))
    assert agent.history == ["11:explore"]
    agent(_ts(_obs(*_frame({RED: 2.5}))))  # a red target comes into view: exploration is interrupted
    assert agent.history[-1] == "12:pickup_object[0]" and agent.pickdrop.phase != "idle"
    assert agent.graph.best_closeness(0)[2] == pytest.approx(1 - (2.5 + 0.13 + 0.12) / 5, abs=0.02)
    # The container shows up while the hands are still empty: Pickup[Container] interrupts Pickup[Object].
    agent(_ts(_obs(*_frame({YELLOW: 3.0}))))
    assert agent.history[-1] == "13:pickup_container[4]"
    # The container is picked: it leaves the memory, and the object is next.
    agent(_ts(_obs(*_frame(), hand=[0, 0, 0, 0, 1])))
    assert agent.history[-1] == "14:pickup_object[0]"
    assert agent.graph.best_closeness(K)[2] == 0.0
    # The object is picked too and nothing else is known: back to exploring.
    agent(_ts(_obs(*_frame(), hand=[1, 0, 0, 0, 1])))
    assert agent.history[-1] == "15:explore"


# -- real environment ---------------------------------------------------------------------------------
class GuardedObservation(Mapping):
    """An observation that fails the test if a privileged entry is read."""

    def __init__(self, obs: Mapping) -> None:
        self._obs = obs

    def __getitem__(self, key):
        if str(key).startswith("privileged/"):
            raise AssertionError(f"HTP read the privileged observation {key}")
        return self._obs[key]

    def __iter__(self):
        return iter(self._obs)

    def __len__(self) -> int:
        return len(self._obs)


@pytest.fixture(scope="module")
def episode_env():
    from mjhot.tasks.longhot import LongHOTConfig

    ds = load_dataset("standard")
    ep = ds.episodes[0]
    eps = [e for e in ds.episodes if (e.house_size, e.house_seed) == (ep.house_size, ep.house_seed)]
    env = make_longhot_env(episodes=eps, config=LongHOTConfig(privileged=True))
    yield env, ep
    env.close()


def _run(env, ep, agent, steps: int | None = None):
    env.task.set_next_episode(ep)
    ts = env.reset()
    agent.configure(env.task.env_info())
    agent.reset()
    n = 0
    while not ts.last() and (steps is None or n < steps):
        ts = env.step(agent(ts._replace(observation=GuardedObservation(ts.observation))))
        n += 1
    return ts


def test_renders_a_fig4_style_frame_from_the_agents_own_state(episode_env) -> None:
    env, ep = episode_env
    agent = HTPAgent()
    ts = _run(env, ep, agent, steps=40)
    frame = render_frame(agent, ts.observation)
    top = render_topdown(agent, 300)
    assert frame.ndim == 3 and frame.shape[2] == 3 and frame.shape[0] >= 300
    assert top.shape == (300, 300, 3)
    unused = HTPAgent()
    unused.configure(longhot_info())
    assert agent.render().shape == render_frame(unused, None).shape  # one size, so videos can be written
    colours = {tuple(c) for c in top.reshape(-1, 3)[::7]}
    assert len(colours) > 20  # map, graph, frontiers, text: not a blank image
    from policies.htp.render import FREE_RGB, FRONTIER_RGB, OCCUPIED_RGB, ROBOT_RGB, STAR_RGB

    def has(c):
        return bool((np.abs(top.astype(int) - c).sum(-1) < 8).any())

    assert has(FREE_RGB) and has(OCCUPIED_RGB) and has(ROBOT_RGB)
    assert has(FRONTIER_RGB) or not agent.graph.frontier_mask.any()
    assert has(STAR_RGB) or agent.controller.subgoal is None
    assert agent.graph.num_nodes >= 1


def test_an_episode_succeeds_without_privileged_observations(episode_env) -> None:
    env, ep = episode_env
    agent = HTPAgent()
    _run(env, ep, agent)
    m = env.task.episode_metrics()
    assert m.success, (m, agent.history)
    kinds = {h.split(":")[1].split("[")[0] for h in agent.history}
    assert {"explore", "pickup_object", "drop"} <= kinds


def test_only_the_oracle_scorer_asks_for_the_privileged_environment() -> None:
    """HTP reads no privileged observation (the test above runs without them) unless its scorer is the
    oracle, an upper bound: then the harness is asked for the privileged environment."""
    assert HTPAgent().requires_privileged is False
    assert HTPAgent(scorer="random").requires_privileged is False
    assert HTPAgent(scorer="oracle").requires_privileged is True


def test_random_object_nav_replaces_half_the_actions() -> None:
    class Forward:
        name = "forward"

        def reset(self) -> None: ...

        def seed(self, seed: int) -> None: ...

        def act(self, ctx, target, hint=None):
            return 0

    nav = RandomizedObjectNav(Forward(), p=0.5, seed=3)
    actions = np.array([nav.act(None, 0) for _ in range(3000)])
    # Half are replaced by a uniform move, a third of which is FORWARD again: 1/3 of all actions are turns.
    assert abs(float((actions != 0).mean()) - 1 / 3) < 0.03
    assert set(np.unique(actions)) == {0, 1, 2}
    assert all(RandomizedObjectNav(Forward(), p=0.0).act(None, 0) == 0 for _ in range(100))


def test_htp_nearest_keeps_its_scorer() -> None:
    with pytest.raises(ValueError, match="use --agent htp"):
        HTPNearestFrontier(config="random_exploration")
    assert isinstance(HTPNearestFrontier(config="no_graph").scorer, NearestFrontierScorer)


def test_evaluate_by_registered_name_with_a_preset_and_a_fig4_video(tmp_path) -> None:
    import imageio.v3 as iio

    from mjhot.agents import registered_agents
    from mjhot.evaluate import evaluate
    from mjhot.tasks.longhot import LongHOTConfig

    assert {"htp", "htp-nearest"} <= set(registered_agents())
    summary = evaluate(
        "htp",
        "standard",
        tmp_path,
        episodes=1,
        video=1,
        agent_kwargs={"config": "no_graph"},
        config=LongHOTConfig(max_steps=25),
        progress=False,
    )
    assert summary["episodes"] == 1
    (video,) = (tmp_path / "videos").glob("*.mp4")
    frames = iio.imread(video, index=None)
    assert len(frames) == 26  # one per observation the agent acted on, and the last
    # rgb | depth | ground-truth map | the agent's own map: four panels, the last one square.
    assert frames.shape[2] > frames.shape[1] * 3.5


def test_shipped_configuration_files_load() -> None:
    from pathlib import Path

    files = sorted((Path(__file__).resolve().parents[3] / "configs").glob("htp_*.json"))
    assert files
    for path in files:
        agent = HTPAgent(path)
        assert agent.config.to_dict()["l_th"] == 2.0, path
    assert HTPAgent(files[0]).config == HTPAgent().config  # the written-out defaults are the defaults
