import numpy as np
import pytest
import torch

from policies.learned import store
from policies.learned.infer import FrameModel
from policies.learned.training.perception import AutoEncoderTrainer, TrainSettings
from policies.learned.training.registry import trainer


def train(settings: TrainSettings, out) -> dict:
    return trainer(settings.model)(settings, out).train(progress=False)


# The auto-encoder (the slowest) trains and reloads in the export test of the default run too.
@pytest.mark.parametrize("module", ["closeness", "exploration", pytest.param("autoencoder", marks=pytest.mark.slow)])
def test_training_lowers_the_loss_and_the_checkpoint_reloads(frames_dir, tmp_path, module) -> None:
    settings = TrainSettings(module, (str(frames_dir),), (str(frames_dir),), epochs=6, batch=8, lr=3e-3)
    summary = train(settings, tmp_path / "run")
    losses = [h["train_loss"] for h in summary["history"]]
    assert summary["finished"] and len(losses) == 6
    assert losses[-1] < losses[0], losses
    model, card = store.load(module, tmp_path / "run" / "model.pt")
    assert card["steps"] == summary["steps"] and card["train_data"]["frames"] == 16
    # The shipped (float16) weights give the trained model's outputs to float16 precision.
    net = FrameModel(module, tmp_path / "run" / "model.pt")
    rgb = np.random.default_rng(0).integers(0, 255, (256, 256, 3), dtype=np.uint8)
    depth = np.full((256, 256), 2.0, np.float32)
    out = net.encode(rgb, depth) if module == "autoencoder" else net(rgb, depth)
    ckpt = torch.load(tmp_path / "run" / "checkpoint.pt", weights_only=False)
    full = type(model)(**torch.load(tmp_path / "run" / "model.pt", weights_only=True)["kwargs"])
    full.load_state_dict(ckpt["model"])
    full.eval()
    with torch.no_grad():
        x = net._input(rgb, depth)
        ref = (full.encode(x) if module == "autoencoder" else full(x))[0].numpy()
    np.testing.assert_allclose(out, ref, atol=0.05 * (1 + np.abs(ref).max()))


def test_a_rerun_resumes_and_a_longer_budget_continues(frames_dir, tmp_path) -> None:
    s1 = TrainSettings("closeness", (str(frames_dir),), (str(frames_dir),), epochs=1, batch=8)
    first = train(s1, tmp_path)
    again = train(s1, tmp_path)
    assert again["steps"] == first["steps"] and len(again["history"]) == 1  # nothing left to do
    s2 = TrainSettings("closeness", (str(frames_dir),), (str(frames_dir),), epochs=2, batch=8)
    more = train(s2, tmp_path)
    assert more["epochs"] == 2 and more["steps"] == 2 * first["steps"]
    other = TrainSettings("closeness", (str(frames_dir),), (str(frames_dir),), epochs=2, batch=4)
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


def test_export_writes_the_checkpoint_and_its_card(frames_dir, tmp_path) -> None:
    settings = AutoEncoderTrainer.settings((str(frames_dir),), (str(frames_dir),), epochs=2, batch=8)
    train(settings, tmp_path / "run")
    run = AutoEncoderTrainer.of_run(tmp_path / "run")
    dest = run.export("mjhot train autoencoder", tmp_path / "docs" / "ae.md", tmp_path / "a.pt")
    _, card = store.load("autoencoder", dest)
    assert card["command"] == "mjhot train autoencoder"
    text = (tmp_path / "docs" / "ae.md").read_text()
    assert "mjhot train autoencoder" in text and "reconstruction MSE" in text and "16 frames" in text
    for png in ("ae_curve.png", "autoencoder_reconstructions.png"):  # the curve beside its card, as named
        assert (tmp_path / "docs" / png).stat().st_size > 1000
