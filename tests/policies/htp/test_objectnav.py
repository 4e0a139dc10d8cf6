"""The servo object navigation: turn toward the target's segment, step forward when it is centred -- and
when a turn would only undo the last one (a target a little over half a TURN off either heading), rather than
turn back and forth for ever, as it did in front of a container at +15.6 / -15.3 degrees."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from mjhot.robot import CameraConfig
from policies.htp.graph import TopoGraph
from policies.htp.modules import FORWARD, TURN_LEFT, TURN_RIGHT
from policies.htp.objectnav import ServoObjectNav
from policies.htp.perception import ColourSegmenter, Detection
from tests.policies.htp.contexts import K, make_ctx


def _ctx(t: int, bearing_deg: float):
    graph = TopoGraph(num_objects=K + 2, feature_dim=1)
    ctx = make_ctx(graph, (0.0, 0.0, 0.0), t)
    cam = CameraConfig()
    a = math.radians(bearing_deg)
    det = Detection(pixels=900, distance=0.35, xy=(0.35 * math.cos(a), 0.35 * math.sin(a)), bearing=a, column=128.0)
    return dataclasses.replace(
        ctx,
        depth=np.full((cam.height, cam.width), np.inf, np.float32),  # nothing in the way
        labels=np.full((cam.height, cam.width), -1),
        segmenter=ColourSegmenter(K, cam),
        detections={K: det},
    )


def test_a_turn_that_would_undo_the_last_one_becomes_a_step_forward() -> None:
    nav = ServoObjectNav()
    assert nav.act(_ctx(0, 15.6), K) == TURN_LEFT
    assert nav.act(_ctx(1, -15.3), K) == FORWARD  # turning right would bring it back to +15.6
    assert nav.act(_ctx(2, -15.3), K) == TURN_RIGHT  # a fresh start: centre it again


def test_turns_in_one_direction_go_on_until_the_target_is_centred() -> None:
    nav = ServoObjectNav()
    assert [nav.act(_ctx(t, b), K) for t, b in enumerate((-80.0, -50.0, -20.0, 5.0))] == [
        TURN_RIGHT,
        TURN_RIGHT,
        TURN_RIGHT,
        FORWARD,
    ]
    # A target that jumped far to the other side is turned to, not stepped toward.
    nav = ServoObjectNav()
    assert nav.act(_ctx(0, 20.0), K) == TURN_LEFT
    assert nav.act(_ctx(1, -60.0), K) == TURN_RIGHT


def _untrained_ppo(tmp_path, objects: int = K + 2, previous_action: bool = False, lstm_hidden: int = 0) -> str:
    import torch

    from policies.learned import store
    from policies.learned.networks.actors import ObjectNavActor

    torch.manual_seed(0)
    kwargs = {
        "resolution": 40,
        "objects": objects,
        "actions": 3,
        "previous_action": previous_action,
        "lstm_hidden": lstm_hidden,
    }
    path = tmp_path / f"objectnav_{objects}_{previous_action}_{lstm_hidden}.pt"
    store.save(path, store.pack("objectnav", ObjectNavActor(**kwargs), kwargs, {}))
    return str(path)


def test_the_ppo_policy_sees_the_frame_as_its_training_env_gives_it(tmp_path) -> None:
    from mjhot.gym import depth_image
    from policies.htp.objectnav import PPOObjectNav

    nav = PPOObjectNav(_untrained_ppo(tmp_path), deterministic=True)
    rng = np.random.default_rng(0)
    ctx = dataclasses.replace(
        _ctx(0, 0.0),
        rgb=rng.integers(0, 255, (256, 256, 3), dtype=np.uint8),
        depth=rng.uniform(0.1, 12.0, (256, 256)).astype(np.float32),
    )
    obs = nav.observation(ctx, K + 1)
    assert obs["robot/rgb"].shape == (3, 40, 40) and obs["robot/depth"].shape == (1, 40, 40)
    assert nav.net.observation_space.contains(obs)
    rows = ((np.arange(40) + 0.5) * 256 / 40).astype(int)  # the pixel under each small pixel's centre
    assert np.array_equal(obs["robot/rgb"][:, 3, 7], ctx.rgb[rows[3], rows[7]])
    assert np.array_equal(obs["robot/depth"], depth_image(ctx.depth[rows][:, rows]))
    assert obs["objectgoal"].tolist() == [0, 0, 0, 0, 0, 1]  # the goal: index K + 1
    assert nav.act(ctx, K + 1) == int(np.argmax(nav.net.probabilities(obs)))
    sampled = PPOObjectNav(_untrained_ppo(tmp_path), seed=3)
    again = PPOObjectNav(_untrained_ppo(tmp_path), seed=3)
    assert [sampled.act(ctx, 0) for _ in range(20)] == [again.act(ctx, 0) for _ in range(20)]  # seeded


def test_a_ppo_policy_for_another_k_is_refused(tmp_path) -> None:
    from policies.htp.objectnav import PPOObjectNav

    nav = PPOObjectNav(_untrained_ppo(tmp_path, objects=4))
    with pytest.raises(ValueError, match="trained for K = 2 targets"):
        nav.act(_ctx(0, 0.0), 0)


def test_a_policy_that_sees_its_last_move_gets_it_from_this_approach(tmp_path) -> None:
    from policies.htp.objectnav import PPOObjectNav
    from policies.learned.networks.actors import PREVIOUS_ACTION

    nav = PPOObjectNav(_untrained_ppo(tmp_path, previous_action=True), seed=1)
    ctx = dataclasses.replace(
        _ctx(0, 0.0),
        rgb=np.zeros((256, 256, 3), np.uint8),
        depth=np.full((256, 256), 3.0, np.float32),
    )
    assert nav.observation(ctx, 0)[PREVIOUS_ACTION].tolist() == [0, 0, 0]  # nothing moved yet
    moves = [nav.act(ctx, 0) for _ in range(6)]
    seen = nav.observation(ctx, 0)
    assert nav.net.observation_space.contains(seen)
    assert seen[PREVIOUS_ACTION].tolist() == np.eye(3)[moves[-1]].tolist()
    nav.reset()  # pick-drop starts a new approach
    assert nav.observation(ctx, 0)[PREVIOUS_ACTION].tolist() == [0, 0, 0]


def test_a_recurrent_policy_carries_its_state_over_an_approach(tmp_path) -> None:
    from policies.htp.objectnav import PPOObjectNav

    path = _untrained_ppo(tmp_path, lstm_hidden=8)
    nav = PPOObjectNav(path, deterministic=True)
    rng = np.random.default_rng(0)
    frames = [
        dataclasses.replace(
            _ctx(0, 0.0),
            rgb=rng.integers(0, 255, (256, 256, 3), dtype=np.uint8),
            depth=rng.uniform(0.1, 12.0, (256, 256)).astype(np.float32),
        )
        for _ in range(5)
    ]
    # Step by step with the state carried, the module's probabilities are the actor's over the same frames.
    state = None
    for ctx in frames:
        nav.act(ctx, 0)
        _, state = nav.net.step(nav.observation(ctx, 0), state)
        assert nav._state is not None and np.allclose(nav._state[0].numpy(), state[0].numpy())
    nav.reset()  # a new approach starts from the zero state
    assert nav._state is None
    first, _ = nav.net.step(nav.observation(frames[0], 0), None)
    assert nav.act(frames[0], 0) == int(np.argmax(first))
