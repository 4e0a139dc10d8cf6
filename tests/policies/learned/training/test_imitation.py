"""DAgger before PPO (`policies.learned.training.imitation`): the geodesic expert heads for the object and around
a wall, its labels reach an ObjectNav episode, and `mjhot train objectnav --imitation-frames` trains the policy
towards the expert, writes its rounds, and resumes after the last finished one."""

import json
import math

import numpy as np
import pytest
import torch

from mjhot.geodesic import distance_field
from mjhot.grid import OccupancyGrid
from planners.follower import FORWARD, TURN_LEFT, TURN_RIGHT
from policies.learned.training import imitation
from policies.learned.training import objectnav as on
from policies.learned.training.sb3 import read_run
from tests.policies.learned.training.test_objectnav import TINY as PPO_TINY
from tests.policies.learned.training.test_objectnav import train

CHECKPOINT = on.ObjectNavTrainer.CHECKPOINT

TURN = math.radians(30)
# The object-nav trainer's tiny run, with half its PPO steps, one val episode and two DAgger rounds.
TINY = {
    **PPO_TINY,
    "steps": 32,
    "val_per_house": 1,
    "imitation_frames": 192,
    "imitation_rounds": 2,
    "previous_action": True,
}


def _field(wall: bool):
    """A 6 m x 6 m room (10 cm cells), the object at (5, 3); ``wall``: a wall at x = 3 from y = 0 to 5."""
    data = np.zeros((60, 60), dtype=np.int8)
    if wall:
        data[0:50, 29:31] = 1
    grid = OccupancyGrid(data, (0.0, 0.0), 0.1)
    return distance_field(grid, data == 0, (5.0, 3.0))


def test_expert_heads_down_the_field():
    field = _field(wall=False)
    assert imitation.expert_move(field, (1.0, 3.0, 0.0), TURN) == FORWARD
    assert imitation.expert_move(field, (1.0, 3.0, math.pi / 2), TURN) == TURN_RIGHT  # facing +y
    assert imitation.expert_move(field, (1.0, 3.0, -math.pi / 2), TURN) == TURN_LEFT
    # Straight behind: both ways are as long; the tie goes left.
    assert imitation.expert_move(field, (1.0, 3.0, math.pi), TURN) == TURN_LEFT


def test_expert_goes_around_a_wall():
    field = _field(wall=True)
    # Facing the object through the wall, the way round is up (+y), past the wall's end at y = 5.
    assert imitation.expert_move(field, (2.0, 3.0, 0.0), TURN) == TURN_LEFT
    pose = np.array([2.0, 3.0, 0.0])
    for _ in range(200):  # drive the ideal moves on the grid: it must arrive without entering the wall
        move = imitation.expert_move(field, tuple(pose), TURN)
        if move == FORWARD:
            pose[:2] += 0.25 * np.array([math.cos(pose[2]), math.sin(pose[2])])
            assert np.isfinite(field.at(pose[:2])), f"drove into the wall at {pose}"
        else:
            pose[2] += TURN if move == TURN_LEFT else -TURN
        if math.hypot(pose[0] - 5.0, pose[1] - 3.0) < 0.3:
            break
    assert math.hypot(pose[0] - 5.0, pose[1] - 3.0) < 0.3


def test_labels_stop_when_labelling_is_off():
    settings = on.ObjectNavTrainSettings(**TINY)
    env = on.make_env(on._episodes("val_mini", 1, 0, houses=1), settings, seed=0, expert=True)
    try:
        _, info = env.reset()
        assert imitation.EXPERT_KEY in info
        env.labelling = False  # as the trainer sets it on its workers before PPO (VecEnv.set_attr)
        _, _, _, _, info = env.step(FORWARD)
        assert imitation.EXPERT_KEY not in info
    finally:
        env.close()


def test_expert_labels_solve_an_objectnav_episode():
    settings = on.ObjectNavTrainSettings(**{**TINY, "max_steps": 120})
    episodes = on._episodes("val_mini", 1, 0, houses=1)
    env = on.make_env(episodes, settings, seed=0, expert=True)
    try:
        _, info = env.reset()
        done = False
        while not done:
            _, _, terminated, truncated, info = env.step(info[imitation.EXPERT_KEY])
            done = terminated or truncated
        assert info["success"], f"the expert did not reach the object in {info['step']} steps"
    finally:
        env.close()


def test_train_imitates_then_resumes(tmp_path, monkeypatch):
    settings = on.ObjectNavTrainSettings(**TINY)
    train(settings, tmp_path)
    rows = [json.loads(line) for line in (tmp_path / "imitation.jsonl").read_text().splitlines()]
    assert [r["round"] for r in rows] == [0, 1] and [r["beta"] for r in rows] == [1.0, 0.5]
    assert [r["frames_in_all"] for r in rows] == [96, 192]
    assert all(r["val"]["episodes"] == 1 for r in rows)
    assert (tmp_path / "imitation" / "round_1.npz").exists()

    # DAgger's fit learns the expert's moves: a fresh policy fitted as the rounds are (images shifted) on every
    # other frame of them predicts the frames in between, which it never saw, better than the moves' frequencies
    # do (0.69 of their cross-entropy; 1.07 with the moves shuffled against the frames, which fails).
    data = imitation._concat([imitation._load_round(tmp_path / "imitation", i) for i in range(2)])
    learn, held = _every_other(data, 0), _every_other(data, 1)
    env = _one_env(settings)
    model, fresh = on.make_ppo(env, settings), on.make_ppo(env, settings)
    env.close()
    model.policy.load_state_dict(imitation.load_round_policy(tmp_path / "imitation"))  # the run's rounds reload
    fit = imitation.ImitationSettings(frames=len(learn["expert"]), epochs=30, batch=32, shift=settings.imitation_shift)
    imitation.fit(fresh, learn, fit, np.random.default_rng(0))
    with torch.no_grad():
        obs, _ = fresh.policy.obs_to_tensor(held["obs"])
        logits = fresh.policy.get_distribution(obs).distribution.logits
    ce = float(torch.nn.functional.cross_entropy(logits, torch.as_tensor(held["expert"])))
    frequency = (np.bincount(learn["expert"], minlength=3) + 1) / (len(learn["expert"]) + 3)
    constant = float(-np.log(frequency[held["expert"]]).mean())
    assert ce < 0.85 * constant, (ce, constant)

    # A rerun after the rounds (the PPO checkpoint gone, as after a crash before its first save) does not
    # collect again: it loads the last round's policy.
    (tmp_path / CHECKPOINT).unlink()

    def no_collect(*args, **kwargs):
        raise AssertionError("a finished round was collected again")

    monkeypatch.setattr(imitation, "collect_round", no_collect)
    train(settings, tmp_path)
    assert len((tmp_path / "imitation.jsonl").read_text().splitlines()) == 2

    with pytest.raises(ValueError, match="other settings"):
        train(on.ObjectNavTrainSettings(**{**TINY, "imitation_frames": 96}), tmp_path)

    # --steps 0: no PPO; the run's checkpoint is the last round's policy, validated at step 0.
    (tmp_path / CHECKPOINT).unlink()
    alone = train(on.ObjectNavTrainSettings(**{**TINY, "steps": 0}), tmp_path)
    assert alone["finished"] and alone["steps"] == 0 and alone["val"]["steps"] == 0
    rounds = torch.load(tmp_path / "imitation" / "policy.pt")
    saved = read_run(tmp_path / CHECKPOINT)["policy"]
    assert all(torch.equal(v, rounds[k]) for k, v in saved.items())
    with pytest.raises(ValueError, match="0 only after --imitation-frames"):
        on.ObjectNavTrainSettings(**{**TINY, "steps": 0, "imitation_frames": 0})

    # The card names the imitation and its rounds.
    card = tmp_path / "card.md"
    run = on.ObjectNavTrainer.of_run(tmp_path)
    run.export("mjhot train objectnav --imitation-frames 192 --steps 0", card, dest=tmp_path / "objectnav.pt")
    text = card.read_text()
    assert "DAgger from the geodesic expert" in text and "| 2 | 0.5 | 192 |" in text
    assert "no PPO after it" in text


def _every_other(data: dict, first: int) -> dict:
    """Every other frame of DAgger's rounds (`imitation._concat`), from ``first``, as one env's stream."""
    idx = np.arange(first, len(data["expert"]), 2)
    return {
        "obs": {k: v[idx] for k, v in data["obs"].items()},
        **{k: data[k][idx] for k in ("expert", "returns", "start")},
        "frames": [len(idx)],
        "envs": [1],
    }


def _one_env(settings):
    from stable_baselines3.common.vec_env import DummyVecEnv

    episodes = on._episodes("train_mini", 1, 0, houses=1)
    return DummyVecEnv([lambda: on.make_env(episodes, settings, seed=0)])


def test_bad_imitation_settings_are_named():
    with pytest.raises(ValueError, match="imitation_frames"):
        on.ObjectNavTrainSettings(imitation_frames=-1)
    with pytest.raises(ValueError, match="imitation_rounds"):
        on.ObjectNavTrainSettings(imitation_rounds=0)


def test_previous_action_is_the_last_move_and_zero_after_a_reset():
    from policies.learned.networks.actors import PREVIOUS_ACTION

    settings = on.ObjectNavTrainSettings(**TINY)
    env = on.make_env(on._episodes("val_mini", 1, 0, houses=1), settings, seed=0)
    try:
        obs, _ = env.reset()
        assert env.observation_space.contains(obs) and obs[PREVIOUS_ACTION].tolist() == [0, 0, 0]
        for move in (TURN_LEFT, FORWARD, TURN_RIGHT):
            obs, *_ = env.step(move)
            assert obs[PREVIOUS_ACTION].tolist() == np.eye(3)[move].tolist()
        obs, _ = env.reset()
        assert obs[PREVIOUS_ACTION].tolist() == [0, 0, 0]
    finally:
        env.close()
    plain = on.make_env(
        on._episodes("val_mini", 1, 0, houses=1),
        on.ObjectNavTrainSettings(**{**TINY, "previous_action": False}),
        seed=0,
    )
    assert PREVIOUS_ACTION not in plain.observation_space.spaces
    plain.close()


def test_collection_runs_one_torch_thread_and_restores():
    threads = torch.get_num_threads()
    torch.set_num_threads(2)
    try:
        with imitation.collecting_threads():
            assert torch.get_num_threads() == 1
        assert torch.get_num_threads() == 2
    finally:
        torch.set_num_threads(threads)


def test_sequences_are_one_envs_consecutive_frames():
    # Two rounds: 10 frames of 2 envs (frame t * 2 + i is env i's t-th), then 6 frames of 3 envs.
    data = {"frames": [10, 6], "envs": [2, 3]}
    got = imitation.sequences(data, 2)
    assert got.tolist() == [[0, 2], [4, 6], [1, 3], [5, 7], [10, 13], [11, 14], [12, 15]]
    assert imitation.sequences(data, 6).shape == (0, 6)


@pytest.mark.slow  # for CI time: the recurrent objnav run is not shipped; RecurrentPPO baselines train by default
def test_recurrent_run_fits_stretches_and_ships_a_policy_that_carries_its_state(tmp_path):
    """A tiny run with an LSTM policy: the DAgger rounds record each env's stream, the fit lowers the
    cross-entropy on its stretches, and the shipped actor stepping frame by frame gives the probabilities the
    fit computed over the whole stretch (one state carried, not each frame alone)."""
    from policies.learned import store
    from policies.learned.networks.actors import policy_step

    settings = on.ObjectNavTrainSettings(**{**TINY, "lstm_hidden": 16, "lstm_sequence": 8})
    train(settings, tmp_path)
    data = imitation._concat([imitation._load_round(tmp_path / "imitation", i) for i in range(2)])
    assert data["envs"] == [1, 1] and data["start"][0] and data["start"].sum() >= 2
    stretches = imitation.sequences(data, 8)
    assert stretches.shape == (24, 8)

    # The fit learns from stretches: a fresh recurrent policy fitted on the even stretches predicts the odd ones,
    # which it never saw, better than the moves' frequencies do (0.73 of their cross-entropy; 1.03 with the
    # moves shuffled against the frames, which fails).
    env = _one_env(settings)
    fresh = on.make_ppo(env, settings)
    env.close()
    learn, held = stretches[0::2], stretches[1::2]
    stream = learn.reshape(-1)  # the even stretches end to end: one env's stream whose sequences they are
    one = {
        "obs": {k: v[stream] for k, v in data["obs"].items()},
        **{k: data[k][stream] for k in ("expert", "returns", "start")},
        "frames": [len(stream)],
        "envs": [1],
    }
    fit = imitation.ImitationSettings(
        frames=len(stream), epochs=30, batch=16, sequence=8, shift=settings.imitation_shift
    )
    imitation.fit(fresh, one, fit, np.random.default_rng(0))
    idx = held.reshape(-1)
    flags = data["start"][held].astype(np.float32)
    flags[:, 0] = 1.0
    target = torch.as_tensor(data["expert"][idx])
    with torch.no_grad():
        obs, _ = fresh.policy.obs_to_tensor({k: v[idx] for k, v in data["obs"].items()})
        logits, _ = imitation._heads(fresh.policy, obs, torch.as_tensor(flags.reshape(-1)), len(held))
    ce = float(torch.nn.functional.cross_entropy(logits, target))
    frequency = (np.bincount(data["expert"][stream], minlength=3) + 1) / (len(stream) + 3)
    constant = float(-np.log(frequency[data["expert"][idx]]).mean())
    assert ce < 0.85 * constant, (ce, constant)

    on.ObjectNavTrainer.of_run(tmp_path).export(
        "mjhot train objectnav --lstm-hidden 16", dest=tmp_path / "objectnav.pt"
    )
    actor, card = store.load("objectnav", tmp_path / "objectnav.pt")
    assert actor.recurrent and actor.lstm_hidden == 16 and card["settings"]["lstm_hidden"] == 16
    with pytest.raises(TypeError, match="step"):
        actor.probabilities({k: v[0] for k, v in data["obs"].items()})
    # One stretch from an episode start, fed frame by frame, against the same stretch fitted at once.
    first = int(np.flatnonzero(data["start"][stretches[:, 0]])[0])
    frames = stretches[first]
    one = {k: v[frames] for k, v in data["obs"].items()}
    starts = torch.as_tensor(data["start"][frames].astype(np.float32))
    starts[0] = 1.0
    with torch.no_grad():
        obs, _ = actor.policy.obs_to_tensor(one)
        whole = torch.softmax(imitation._heads(actor.policy, obs, starts, 1)[0], dim=1).numpy()
    state, stepped, alone = None, [], []
    for t, i in enumerate(frames):
        frame = {k: v[i] for k, v in data["obs"].items()}
        if t and data["start"][i]:
            state = None  # a new episode inside the stretch
        p, state = actor.step(frame, state)
        stepped.append(p)
        alone.append(policy_step(actor.policy, frame, None)[0])
    np.testing.assert_allclose(np.array(stepped), whole, atol=1e-5)
    assert not np.allclose(np.array(stepped)[1:], np.array(alone)[1:], atol=1e-4)  # the state matters


def test_bad_lstm_settings_are_named():
    with pytest.raises(ValueError, match="lstm_hidden"):
        on.ObjectNavTrainSettings(lstm_hidden=-1)
    with pytest.raises(ValueError, match="lstm_sequence"):
        on.ObjectNavTrainSettings(lstm_hidden=16, lstm_sequence=0)


def test_random_shift_moves_images_and_repeats_the_edges():
    images = torch.arange(2 * 1 * 4 * 4, dtype=torch.uint8).reshape(2, 1, 4, 4)
    offsets = torch.tensor([[2, 2], [0, 4]])  # the first unmoved; the second's content 2 px down and 2 px left
    out = imitation.random_shift(images, offsets, pad=2)
    assert out.dtype == torch.uint8 and out.shape == images.shape
    assert torch.equal(out[0], images[0])
    second = images[1, 0]
    # Rows 0-2 show row 0 (the repeated edge), row 3 row 1; columns 0-3 show columns 2, 3, 3, 3.
    assert out[1, 0, 0].tolist() == [second[0, 2], second[0, 3], second[0, 3], second[0, 3]]
    assert torch.equal(out[1, 0, 2], out[1, 0, 0])
    assert out[1, 0, 3].tolist() == [second[1, 2], second[1, 3], second[1, 3], second[1, 3]]
