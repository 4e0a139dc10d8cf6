import numpy as np
import pytest
import torch

from policies.learned import store
from policies.learned.frames import load_frames
from policies.learned.infer import FrameModel
from policies.learned.training import perception as pm
from policies.learned.training.perception import AutoEncoderTrainer, TrainSettings
from policies.learned.training.registry import trainer


def train(settings: TrainSettings, out) -> dict:
    return trainer(settings.model)(settings, out).train(progress=False)


# What each module's training must reach on the held-apart frames: its own loss (closeness: objects in view
# weighed up, `ClosenessTrainer.loss`) as a share of a constant predictor's (the learnt frames' mean label, or
# for the auto-encoder their mean image). Measured (20 epochs): closeness 0.78, exploration 0.54, the
# auto-encoder 0.53; with the labels shuffled against the images (the auto-encoder's targets: other frames)
# 1.05, 1.26 and 1.00, each test failing.
BEATS_THE_MEAN = {"closeness": 0.9, "exploration": 0.8, "autoencoder": 0.9}


def held_apart_loss(module: str, model, learnt, held) -> tuple[float, float]:
    """``model``'s loss on the frames ``held`` (a `FrameSet`) and a constant predictor's, the mean label (or
    image) of the frames ``learnt``."""
    x, _ = pm._batch(held, np.arange(len(held)), None, torch)
    with torch.no_grad():
        if module == "autoencoder":
            target = model.target(x)
            xl, _ = pm._batch(learnt, np.arange(len(learnt)), None, torch)
            mean = model.target(xl).mean(0, keepdim=True)
            w = pm._ae_weights(torch.from_numpy(held.arrays["mask"]), target.shape[-1], torch)
            return float((w * (model(x) - target) ** 2).mean()), float((w * (mean - target) ** 2).mean())
        key = {"closeness": "closeness", "exploration": "explore"}[module]
        y = torch.from_numpy(held.arrays[key]).float()
        mean = torch.from_numpy(learnt.arrays[key]).float().mean(0, keepdim=True)
        w = 1.0 + 4.0 * (y > 0).float() if module == "closeness" else torch.ones_like(y)
        return float((w * (model(x) - y) ** 2).mean()), float((w * (mean - y) ** 2).mean())


# The auto-encoder (the slowest) trains and reloads in the export test of the default run too.
@pytest.mark.parametrize("module", ["closeness", "exploration", pytest.param("autoencoder", marks=pytest.mark.slow)])
@pytest.mark.xdist_group("frames")  # one worker collects the shared frames once
def test_training_beats_a_constant_on_held_apart_frames_and_reloads(train_frames, frames_dir, tmp_path, module):
    """Trained on the even frames of two train episodes (validated on a val house's), the module predicts the
    odd frames, which it never saw, better than their mean label does: it learnt the images' labels, which a
    training whose labels are shuffled against the images does not (its loss falls all the same)."""
    learn, held = train_frames
    settings = TrainSettings(module, (str(learn),), (str(frames_dir),), epochs=20, batch=8, lr=3e-3)
    summary = train(settings, tmp_path / "run")
    losses = [h["train_loss"] for h in summary["history"]]
    assert summary["finished"] and len(losses) == 20
    assert losses[-1] < losses[0], losses
    model, card = store.load(module, tmp_path / "run" / "model.pt")
    assert card["steps"] == summary["steps"] and card["train_data"]["frames"] == 48
    keys = ("rgb", "depth", *trainer(module).KEYS)
    loss, constant = held_apart_loss(module, model, load_frames(learn, keys), load_frames(held, keys))
    assert loss < BEATS_THE_MEAN[module] * constant, (loss, constant)
    # The shipped (float16) weights give the trained model's outputs to float16 precision.
    net = FrameModel(module, tmp_path / "run" / "model.pt")
    rgb = np.random.default_rng(0).integers(0, 255, (256, 256, 3), dtype=np.uint8)
    depth = np.full((256, 256), 2.0, np.float32)
    out = net.encode(rgb, depth) if module == "autoencoder" else net(rgb, depth)
    ckpt = torch.load(tmp_path / "run" / "checkpoint.pt", weights_only=True)
    full = type(model)(**torch.load(tmp_path / "run" / "model.pt", weights_only=True)["kwargs"])
    full.load_state_dict(ckpt["model"])
    full.eval()
    with torch.no_grad():
        x = net._input(rgb, depth)
        ref = (full.encode(x) if module == "autoencoder" else full(x))[0].numpy()
    np.testing.assert_allclose(out, ref, atol=0.05 * (1 + np.abs(ref).max()))


@pytest.mark.xdist_group("frames")  # one worker collects the shared frames once
def test_a_rerun_resumes_and_a_longer_budget_continues(train_frames, frames_dir, tmp_path) -> None:
    data, val = (str(train_frames[0]),), (str(frames_dir),)
    s1 = TrainSettings("closeness", data, val, epochs=1, batch=8)
    first = train(s1, tmp_path)
    again = train(s1, tmp_path)
    assert again["steps"] == first["steps"] and len(again["history"]) == 1  # nothing left to do
    s2 = TrainSettings("closeness", data, val, epochs=2, batch=8)
    more = train(s2, tmp_path)
    assert more["epochs"] == 2 and more["steps"] == 2 * first["steps"]
    other = TrainSettings("closeness", data, val, epochs=2, batch=4)
    with pytest.raises(ValueError, match="--fresh"):
        train(other, tmp_path)


def test_bad_checkpoints_name_the_file_and_the_fix(tmp_path) -> None:
    with pytest.raises(FileNotFoundError, match="mjhot train closeness --export"):
        store.load("closeness", tmp_path / "none.pt")
    bad = tmp_path / "bad.pt"
    bad.write_bytes(b"garbage")
    with pytest.raises(ValueError, match="bad.pt is not a readable checkpoint.*mjhot train closeness"):
        store.load("closeness", bad)
    from policies.learned.networks.perception import ExplorationCNN

    store.save(tmp_path / "other.pt", store.pack("exploration", ExplorationCNN(64), {"resolution": 64}, {}))
    with pytest.raises(ValueError, match="not a format-2 closeness checkpoint"):
        store.load("closeness", tmp_path / "other.pt")
    with pytest.raises(ValueError, match="unknown learned module"):
        store.checkpoint_path("resnet")


@pytest.mark.xdist_group("frames")  # one worker collects the shared frames once
def test_export_writes_the_checkpoint_and_its_card(train_frames, frames_dir, tmp_path) -> None:
    settings = AutoEncoderTrainer.settings((str(train_frames[0]),), (str(frames_dir),), epochs=2, batch=8)
    train(settings, tmp_path / "run")
    run = AutoEncoderTrainer.of_run(tmp_path / "run")
    dest = run.export("mjhot train autoencoder", tmp_path / "docs" / "ae.md", tmp_path / "a.pt")
    _, card = store.load("autoencoder", dest)
    assert card["command"] == "mjhot train autoencoder"
    text = (tmp_path / "docs" / "ae.md").read_text()
    assert "mjhot train autoencoder" in text and "reconstruction MSE" in text and "48 frames" in text
    for png in ("ae_curve.png", "autoencoder_reconstructions.png"):  # the curve beside its card, as named
        assert (tmp_path / "docs" / png).stat().st_size > 1000


def test_val_houses_split_in_two_for_the_calibration_and_its_judgement() -> None:
    """Every other val house fits the thresholds, the others judge them; no house is in both halves; frames of
    one house cannot be split (the calibration is then fitted and judged on them, and the card says so)."""
    from policies.learned.frames import FrameSet

    metas = [
        {"house": {"size": size, "seed": seed}, "frames": n}
        for size, seed, n in [
            ("small", 1000002, 3),
            ("large", 1000010, 2),
            ("small", 1000000, 4),
            ("small", 1000002, 1),
        ]
    ]
    frames = FrameSet({"step": np.arange(10)}, metas)
    fit, held = pm.val_halves(frames)
    houses = pm._frame_houses(frames)
    assert set(houses[fit]) == {"large/1000010", "small/1000002"} and set(houses[held]) == {"small/1000000"}
    assert fit.sum() + held.sum() == 10 and not (fit & held).any()
    assert pm.val_halves(FrameSet({"step": np.arange(4)}, metas[2:3])) is None
