import numpy as np
import pytest
import torch

from policies.learned import store
from policies.learned.infer import FrameModel
from policies.learned.train import TrainSettings, train


# The auto-encoder (the slowest) trains and reloads in the export test of the default run too.
@pytest.mark.parametrize("module", ["closeness", "exploration", pytest.param("autoencoder", marks=pytest.mark.slow)])
def test_training_lowers_the_loss_and_the_checkpoint_reloads(frames_dir, tmp_path, module) -> None:
    settings = TrainSettings(module, (str(frames_dir),), (str(frames_dir),), epochs=6, batch=8, lr=3e-3)
    summary = train(settings, tmp_path / "run", progress=False)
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
    first = train(s1, tmp_path, progress=False)
    again = train(s1, tmp_path, progress=False)
    assert again["steps"] == first["steps"] and len(again["history"]) == 1  # nothing left to do
    s2 = TrainSettings("closeness", (str(frames_dir),), (str(frames_dir),), epochs=2, batch=8)
    more = train(s2, tmp_path, progress=False)
    assert more["epochs"] == 2 and more["steps"] == 2 * first["steps"]
    other = TrainSettings("closeness", (str(frames_dir),), (str(frames_dir),), epochs=2, batch=4)
    with pytest.raises(ValueError, match="--fresh"):
        train(other, tmp_path, progress=False)


def test_bad_checkpoints_name_the_file_and_the_fix(tmp_path) -> None:
    with pytest.raises(FileNotFoundError, match="mjhot train closeness --export"):
        store.load("closeness", tmp_path / "none.pt")
    bad = tmp_path / "bad.pt"
    bad.write_bytes(b"garbage")
    with pytest.raises(ValueError, match="bad.pt is not a readable checkpoint.*mjhot train closeness"):
        store.load("closeness", bad)
    from policies.learned.models import ExplorationCNN

    store.save(tmp_path / "other.pt", store.pack("exploration", ExplorationCNN(64), {"resolution": 64}, {}))
    with pytest.raises(ValueError, match="not a format-1 closeness checkpoint"):
        store.load("closeness", tmp_path / "other.pt")
    with pytest.raises(ValueError, match="unknown learned module"):
        store.checkpoint_path("resnet")


def test_export_writes_the_checkpoint_and_its_card(frames_dir, tmp_path) -> None:
    from policies.learned.train import export

    settings = TrainSettings("autoencoder", (str(frames_dir),), (str(frames_dir),), epochs=2, batch=8)
    train(settings, tmp_path / "run", progress=False)
    dest = export(
        "autoencoder", tmp_path / "run", "mjhot train autoencoder", tmp_path / "docs" / "ae.md", tmp_path / "a.pt"
    )
    _, card = store.load("autoencoder", dest)
    assert card["command"] == "mjhot train autoencoder"
    text = (tmp_path / "docs" / "ae.md").read_text()
    assert "mjhot train autoencoder" in text and "reconstruction MSE" in text and "16 frames" in text
    for png in ("autoencoder_curve.png", "autoencoder_reconstructions.png"):
        assert (tmp_path / "docs" / png).stat().st_size > 1000


def test_calibration_maps_the_val_fitted_thresholds_onto_htps() -> None:
    from policies.learned.calibration import DISCOVER_THRESHOLD, PICK_THRESHOLD, calibrate, fit_calibration

    rng = np.random.default_rng(0)
    truth = np.clip(rng.uniform(-0.5, 1.0, 5000), 0, None)
    raw = np.clip(truth * 0.6 + 0.2 * (truth > 0), 0, 1)  # a predictor that reads low, but in order
    cal = fit_calibration(raw, truth)
    lo, hi = cal["thresholds"]
    assert lo < hi and cal["targets"] == [DISCOVER_THRESHOLD, round(PICK_THRESHOLD, 4)]
    fixed = calibrate(raw, cal)
    assert ((fixed > DISCOVER_THRESHOLD) == (truth > DISCOVER_THRESHOLD)).mean() > 0.99
    assert ((fixed > PICK_THRESHOLD) == (truth > PICK_THRESHOLD)).mean() > 0.99
    assert np.all(np.diff(calibrate(np.linspace(0, 1, 50), cal)) >= 0)
    assert calibrate(raw, None) is raw
