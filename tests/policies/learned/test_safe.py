"""Nothing mjhot reads runs code from it: a payload that creates a file when unpickled, planted on every load
path (module checkpoints, run checkpoints, SB3 files, the agents that take a checkpoint, DAgger rounds, frame
shards, datasets), is refused with a named error and the file is never created. And a checkpoint is what it
claims to be: flipped bytes, an altered tensor or non-finite weights are refused, naming the file and the fix.
No training here: the files are written directly."""

from __future__ import annotations

import base64
import gzip
import io
import json
import pickle
import zipfile
from pathlib import Path

import numpy as np
import pytest
import torch

from policies.learned import safe, store
from policies.learned.networks.perception import ExplorationCNN


class Payload:
    """Creates ``marker`` when unpickled (what a planted pickle would do, harmlessly)."""

    def __init__(self, marker: Path) -> None:
        self.marker = str(marker)

    def __reduce__(self):
        return (open, (self.marker, "w"))


@pytest.fixture
def marker(tmp_path) -> Path:
    return tmp_path / "payload-ran"


def plant_torch(path: Path, marker: Path) -> Path:
    """A torch file whose plain data hides the payload (torch.save pickles it)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    torch.save({"format": 2, "name": "closeness", "state_dict": {"w": torch.zeros(2)}, "x": Payload(marker)}, path)
    return path


def plant_npz(path: Path, marker: Path, **arrays) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    np.savez(path, meta=np.array([Payload(marker)], dtype=object), **arrays)
    return path


def plant_sb3_zip(path: Path, marker: Path) -> Path:
    """An SB3 checkpoint whose ``data`` holds a cloudpickled payload, as SB3's own save writes it."""
    path.parent.mkdir(parents=True, exist_ok=True)
    blob = base64.b64encode(pickle.dumps(Payload(marker))).decode()
    with zipfile.ZipFile(path, "w") as z:
        z.writestr("data", json.dumps({"policy_class": {":serialized:": blob}, "num_timesteps": 1}))
    return path


def test_the_payloads_are_live(tmp_path, marker) -> None:
    """Loaded the unsafe way, each planted file runs its payload (so refusing it below means something)."""
    torch.load(plant_torch(tmp_path / "a.pt", marker), weights_only=False)
    assert marker.exists()
    marker.unlink()
    np.load(plant_npz(tmp_path / "a.npz", marker), allow_pickle=True)["meta"]
    assert marker.exists()
    marker.unlink()
    from stable_baselines3.common.save_util import json_to_data

    with zipfile.ZipFile(plant_sb3_zip(tmp_path / "a.zip", marker)) as z:
        json_to_data(z.read("data").decode())
    assert marker.exists()


def _refused(call, marker: Path, match: str, error: type[Exception] = safe.UnsafeFileError) -> None:
    with pytest.raises(error, match=match):
        call()
    assert not marker.exists(), "the payload ran"


def test_module_checkpoints_refuse_a_payload(tmp_path, marker) -> None:
    """`store.load` and everything that loads a shipped-format checkpoint through it."""
    from policies.htp.exploration import GCNScorer
    from policies.htp.objectnav import PPOObjectNav
    from policies.learned.baselines.flat import NoMapAgent
    from policies.learned.infer import FrameModel
    from policies.learned.training.flat import NoMapTrainer
    from policies.learned.training.objectnav import warm_start

    bad = plant_torch(tmp_path / "bad.pt", marker)
    why = r"bad.pt holds Python objects beyond tensors.*\(it imports io.open\); rebuild it with `mjhot train"
    for name in store.SHIPPED:
        _refused(lambda name=name: store.load(name, bad), marker, why)
    _refused(lambda: FrameModel("closeness", bad), marker, why)
    _refused(lambda: GCNScorer(checkpoint=str(bad)), marker, why)
    _refused(lambda: PPOObjectNav(checkpoint=str(bad)), marker, why)
    _refused(lambda: NoMapAgent(checkpoint=str(bad)), marker, "bad.pt holds Python objects")
    _refused(lambda: warm_start(None, str(bad), tmp_path), marker, why)
    _refused(lambda: NoMapTrainer.remeasure("x", None, bad), marker, why)


def test_run_checkpoints_refuse_a_payload(tmp_path, marker) -> None:
    """A run folder's checkpoint.pt on resume (the base's trainers and SB3's), at export, as an agent, and read
    as a model (`saved_model`, what experiments/objectnav_breakdown.py loads a run with); a run's model.pt at
    export."""
    from policies.learned.baselines.flat import NoMapAgent
    from policies.learned.training.flat import FlatTrainSettings, NoMapTrainer
    from policies.learned.training.gcn import GCNTrainer, GCNTrainSettings
    from policies.learned.training.objectnav import ObjectNavTrainer, ObjectNavTrainSettings
    from policies.learned.training.perception import ClosenessTrainer
    from policies.learned.training.sb3 import saved_model

    run = tmp_path / "run"
    plant_torch(run / "checkpoint.pt", marker)
    (run / "settings.json").write_text(json.dumps({}))
    why = "checkpoint.pt holds Python objects beyond tensors.*--fresh"
    for trainer in (
        ClosenessTrainer(ClosenessTrainer.settings(["f"], ["v"]), run),
        GCNTrainer(GCNTrainSettings(), run),
    ):
        _refused(trainer.load_checkpoint, marker, why)
    for trainer in (NoMapTrainer(FlatTrainSettings(), run), ObjectNavTrainer(ObjectNavTrainSettings(), run)):
        _refused(lambda trainer=trainer: trainer.load_model(None), marker, why)  # refused before an env is used
        _refused(trainer.finished_model, marker, why)
    _refused(lambda: NoMapAgent(checkpoint=str(run / "checkpoint.pt")), marker, "checkpoint.pt holds Python objects")
    _refused(lambda: saved_model(run / "checkpoint.pt"), marker, "checkpoint.pt holds Python objects")
    plant_torch(run / "model.pt", marker)
    _refused(lambda: ClosenessTrainer(ClosenessTrainer.settings(["f"], ["v"]), run).shippable("x"), marker, "model.pt")
    _refused(lambda: GCNTrainer(GCNTrainSettings(), run).shippable("x"), marker, "model.pt")


def test_sb3_files_are_refused_unread(tmp_path, marker) -> None:
    """An SB3 .zip as a flat baseline's checkpoint (`mjhot evaluate --agent nomap --agent-kwargs '{"checkpoint":
    "x.zip"}'`), and a run folder still holding SB3's checkpoint.zip."""
    from mjhot.agents import make_agent
    from policies.learned.training.flat import FlatTrainSettings, NoMapTrainer

    zipped = plant_sb3_zip(tmp_path / "x.zip", marker)
    for agent in ("nomap", "oraclemap-occ", "oraclemap-occobj", "oraclemap-waypoints"):
        _refused(lambda agent=agent: make_agent(agent, {"checkpoint": str(zipped)}), marker, "x.zip: an SB3 .zip")
    run = tmp_path / "run"
    plant_sb3_zip(run / "checkpoint.zip", marker)
    _refused(lambda: NoMapTrainer(FlatTrainSettings(), run).train(progress=False), marker, "checkpoint.zip is an SB3")


def test_dagger_rounds_frames_and_datasets_refuse_a_payload(tmp_path, marker) -> None:
    from mjhot.episodes.dataset import DatasetError, load_dataset
    from policies.learned.collect import CollectSettings, collect
    from policies.learned.frames import load_frames, read_meta
    from policies.learned.training import imitation

    rounds = tmp_path / "run" / "imitation"
    plant_npz(rounds / "round_0.npz", marker, expert=np.zeros(3, np.int64))
    _refused(lambda: imitation._load_round(rounds, 0), marker, "round_0.npz holds pickled Python objects.*--fresh")
    plant_torch(rounds / "policy.pt", marker)
    _refused(lambda: imitation.load_round_policy(rounds), marker, "policy.pt holds Python objects.*--fresh")

    shards = tmp_path / "frames"
    shard = plant_npz(shards / "frames-val-small-1000000-default-k4-000.npz", marker, step=np.zeros(2))
    why = "frames-val.*holds pickled Python objects.*mjhot collect"
    _refused(lambda: load_frames(shards), marker, why)
    _refused(lambda: read_meta(shard), marker, why)
    _refused(lambda: safe.read_npz(shard, "mjhot collect", ["step", "meta"]), marker, why)  # what the collector counts
    settings = CollectSettings("val_mini", frames=4, every=2, resolution=64, random_share=0.0, seed=0, episodes=1)
    _refused(lambda: collect(settings, shards, workers=1, progress=False), marker, why)  # its resume check
    pickled = tmp_path / "frames-x.npz"
    pickled.write_bytes(pickle.dumps(Payload(marker)))  # a bare pickle named as a shard
    _refused(lambda: read_meta(pickled), marker, "holds pickled Python objects")

    # Datasets are JSON: a planted pickle in a .json.gz is no dataset.
    data = tmp_path / "bad.json.gz"
    data.write_bytes(gzip.compress(pickle.dumps(Payload(marker))))
    _refused(lambda: load_dataset(data), marker, "bad.json.gz: not a readable json.gz episode dataset", DatasetError)


def _module(tmp_path: Path) -> Path:
    torch.manual_seed(0)
    path = tmp_path / "exploration.pt"
    store.save(path, store.pack("exploration", ExplorationCNN(64), {"resolution": 64}, {"steps": 1}))
    return path


def test_a_checkpoint_is_what_it_claims_to_be(tmp_path) -> None:
    """Flipped bytes, a changed weight, a card that no longer matches, NaN weights and a file without a digest
    (format 1) are each refused, naming the file and the command that rebuilds it."""
    path = _module(tmp_path)
    store.load("exploration", path)
    assert store.LOADED[-1][1] == str(path.resolve())
    fix = "rebuild it with `mjhot train exploration --export`"

    flipped = tmp_path / "flipped.pt"
    raw = bytearray(path.read_bytes())
    rng = np.random.default_rng(0)
    at = rng.choice(np.arange(len(raw) // 4, len(raw) * 3 // 4), size=2000, replace=False)  # in the tensors
    for i in at:
        raw[i] ^= 0xFF
    flipped.write_bytes(bytes(raw))
    with pytest.raises(ValueError, match=f"flipped.pt.*{fix}"):
        store.load("exploration", flipped)

    packed = torch.load(path, weights_only=True)
    name = next(iter(packed["state_dict"]))
    altered = {**packed, "state_dict": {**packed["state_dict"], name: packed["state_dict"][name] + 1}}
    torch.save(altered, tmp_path / "altered.pt")  # keeps the old digest
    with pytest.raises(safe.CorruptFileError, match=f"altered.pt's content does not match the digest.*{fix}"):
        store.load("exploration", tmp_path / "altered.pt")
    torch.save({**packed, "card": {"steps": 2}}, tmp_path / "card.pt")
    with pytest.raises(safe.CorruptFileError, match="card.pt's content does not match the digest"):
        store.load("exploration", tmp_path / "card.pt")

    nan = {k: torch.full_like(v, float("nan")) if v.is_floating_point() else v for k, v in packed["state_dict"].items()}
    store.save(tmp_path / "nan.pt", {**packed, "state_dict": nan})  # a valid digest of NaN weights
    with pytest.raises(safe.CorruptFileError, match=f"nan.pt's weights .* hold NaN or infinity: {fix}"):
        store.load("exploration", tmp_path / "nan.pt")
    broken = ExplorationCNN(64)
    with torch.no_grad():
        next(broken.parameters()).fill_(float("inf"))
    with pytest.raises(ValueError, match="hold NaN or infinity.*nothing to ship"):
        store.pack("exploration", broken, {"resolution": 64}, {})

    old = {k: v for k, v in packed.items() if k != safe.DIGEST}
    torch.save({**old, "format": 1}, tmp_path / "old.pt")
    with pytest.raises(safe.CorruptFileError, match="old.pt is not a format-2.*migrate_checkpoints.py"):
        store.load("exploration", tmp_path / "old.pt")


def test_digests_are_of_the_content() -> None:
    a = {"w": torch.arange(4, dtype=torch.float16), "n": 1, "s": ("x", None, 0.5)}
    assert safe.digest(a) == safe.digest(json.loads(json.dumps({"n": 1})) | {"s": ("x", None, 0.5), "w": a["w"]})
    assert safe.digest(a) != safe.digest({**a, "s": ["x", None, 0.5]})  # a list is not a tuple
    assert safe.digest(a) != safe.digest({**a, "w": a["w"].float()})  # nor float32 float16
    buf = io.BytesIO()
    torch.save(a, buf)
    buf.seek(0)
    assert safe.digest(torch.load(buf, weights_only=True)) == safe.digest(a)
    with pytest.raises(TypeError, match="plain data only"):
        safe.digest({"x": Payload(Path("nowhere"))})
