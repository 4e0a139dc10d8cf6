"""What the trainer base checks before a run trains: a resume never mixes inputs (the datasets', frames' and
checkpoints' content recorded when the run started), every trainer reads only houses of the split its data
claims and validates on houses it does not train on, and a wrong setting is one line naming it and the fix.
No training here: each check refuses before the first step."""

from __future__ import annotations

import gzip
import json
import shutil
from dataclasses import replace

import numpy as np
import pytest

from mjhot.episodes.dataset import DATA_DIR
from policies.learned import store
from policies.learned.training import base
from policies.learned.training.flat import FlatTrainSettings, NoMapTrainer
from policies.learned.training.gcn import GCNTrainer, GCNTrainSettings
from policies.learned.training.objectnav import ObjectNavTrainer, ObjectNavTrainSettings
from policies.learned.training.perception import ClosenessTrainer, TrainSettings


def _copy(tmp_path, name: str, **changes) -> str:
    """A copy of shipped dataset ``name`` with top-level fields changed (e.g. its ``split`` relabelled)."""
    data = json.loads(gzip.decompress((DATA_DIR / f"{name}.json.gz").read_bytes()))
    path = tmp_path / f"{name}_{'_'.join(map(str, changes.values())) or 'copy'}.json.gz"
    path.write_bytes(gzip.compress(json.dumps({**data, **changes}).encode()))
    return str(path)


def _started(trainer: base.Trainer) -> None:
    """What a run folder holds once a run has begun: its settings, inputs and a checkpoint."""
    trainer.open()
    trainer.checkpoint.write_bytes(b"a checkpoint")


def test_a_resume_under_other_inputs_is_refused_naming_the_difference(tmp_path) -> None:
    train = _copy(tmp_path, "train_mini")
    settings = FlatTrainSettings(train=train)
    run = tmp_path / "run"
    _started(NoMapTrainer(settings, run))
    inputs = json.loads((run / base.INPUTS).read_text())
    assert set(inputs) == {"dataset train", "dataset val"}
    NoMapTrainer(settings, run).open()  # the same content: resumes
    shutil.copyfile(_copy(tmp_path, "train_mini", command="regenerated"), train)  # same path, other content
    other = r"other inputs \(dataset train: [0-9a-f]{16} then, [0-9a-f]{16} now\).*--fresh"
    with pytest.raises(ValueError, match=other):
        NoMapTrainer(settings, run).open()
    _started(NoMapTrainer(settings, run, fresh=True))  # starting over records the new content

    # A run from before runs recorded their inputs cannot be checked.
    (run / base.INPUTS).unlink()
    with pytest.raises(ValueError, match="before runs recorded their inputs"):
        NoMapTrainer(settings, run).open()

    # The --init policy, by the digest of its content.
    init = tmp_path / "init.pt"
    shutil.copyfile(store.checkpoint_path("objectnav"), init)
    on = ObjectNavTrainSettings(init=str(init))
    _started(ObjectNavTrainer(on, tmp_path / "on"))
    recorded = json.loads((tmp_path / "on" / base.INPUTS).read_text())["checkpoint init"]
    assert recorded == store.digest_of("objectnav", init)
    packed = store.safe.read_torch(init, "")
    store.save(init, {**packed, "card": {**packed["card"], "steps": 1}})
    with pytest.raises(ValueError, match="other inputs \\(checkpoint init: "):
        ObjectNavTrainer(on, tmp_path / "on").open()

    # What a run loads once set up (the GCN's HTP modules: `loaded_checkpoints`), and its resolved config.
    gcn = GCNTrainer(GCNTrainSettings(), tmp_path / "gcn")
    _started(gcn)
    assert json.loads((tmp_path / "gcn" / base.INPUTS).read_text())["htp config"]["encoder"] == "autoencoder"
    since = len(store.LOADED)
    store.load("autoencoder")
    found = gcn.loaded_checkpoints(since)
    assert found == {"checkpoint autoencoder": store.LOADED[-1][2]}
    gcn.check_inputs(found)
    with pytest.raises(ValueError, match="checkpoint autoencoder: "):
        gcn.check_inputs({"checkpoint autoencoder": "0" * 64})


@pytest.mark.xdist_group("frames")  # one worker collects the shared frames once
def test_trainers_refuse_houses_of_another_split(tmp_path, train_frames, frames_dir) -> None:
    """A test dataset relabelled "split": "train" (or "val") is refused by every trainer that reads episodes,
    and by the collector; frames whose meta claims a split their house is not of, by the perception trainers."""
    from policies.learned.collect import CollectSettings, collect
    from policies.learned.training import flat as ft
    from policies.learned.training import objectnav as on

    relabelled = _copy(tmp_path, "standard", split="train")
    # The dataset's own check on load (mjhot.episodes.dataset.check_split) fires before the trainers' (which
    # also covers frame shards, whose meta no dataset load checks).
    why = "split 'train', but .* is a test house|claims the 'train' split, but .* in houses of another .*a test house"
    with pytest.raises(ValueError, match=why):
        ft._dataset(relabelled, "train")
    with pytest.raises(ValueError, match=why):
        NoMapTrainer(FlatTrainSettings(train=relabelled), tmp_path / "flat").train(progress=False)
    with pytest.raises(ValueError, match=why):
        ObjectNavTrainer(ObjectNavTrainSettings(train=relabelled), tmp_path / "on").train(progress=False)
    with pytest.raises(ValueError, match=why):
        GCNTrainer(GCNTrainSettings(dataset=relabelled), tmp_path / "gcn").train(progress=False)
    with pytest.raises(ValueError, match=why):
        collect(CollectSettings(relabelled, 4, 2, 64, 0.0, 0, 1), tmp_path / "frames", progress=False)
    as_val = _copy(tmp_path, "standard", split="val")
    with pytest.raises(ValueError, match="split 'val', but .* is a test house|claims the 'val' split.*a test house"):
        on.val_episodes(ObjectNavTrainSettings(val=as_val))
    with pytest.raises(ValueError, match="is a val-split dataset.*reads train houses only"):
        on._episodes("val_mini", 1, 0, houses=1, split="train")

    # Frames: a shard's meta relabelled to another split; train and val frames of the same houses.
    from policies.learned.frames import read_meta, write_shard

    shard = sorted(frames_dir.glob("frames-*.npz"))[0]
    with np.load(shard) as z:
        arrays = {k: z[k] for k in z.files if k != "meta"}
    (tmp_path / "relabelled").mkdir()
    write_shard(tmp_path / "relabelled" / shard.name, arrays, {**read_meta(shard), "split": "train"})
    learn, held = train_frames
    with pytest.raises(ValueError, match="claim the 'train' split, but episode .* is a val house"):
        ClosenessTrainer(
            TrainSettings("closeness", (str(tmp_path / "relabelled"),), (str(held),), 1), tmp_path / "p"
        ).train(progress=False)
    with pytest.raises(ValueError, match="the train and val data share 1 house\\(s\\) \\(small 0\\)"):
        ClosenessTrainer(TrainSettings("closeness", (str(learn),), (str(held),), 1), tmp_path / "q").train(
            progress=False
        )


def test_user_errors_are_one_line_naming_the_setting_and_the_fix(tmp_path, capsys) -> None:
    """`mjhot train closeness --epochs 0` is refused (it trained the default 10: 0 read as "not given"); a value
    of the wrong type, in Python or a run's settings.json, names the setting, what it got and what it takes."""
    from mjhot.cli import main

    args = ["train", "closeness", "--epochs", "0", "--data", str(tmp_path), "--val", str(tmp_path)]
    assert main(args) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "--epochs 0: a run trains at least one epoch" in err
    assert ClosenessTrainer.settings_from(ClosenessTrainer.build_parser().parse_args([])).epochs == 10  # the default
    with pytest.raises(ValueError, match="--epochs 0"):
        ClosenessTrainer.settings(["d"], ["v"], epochs=0)

    wrong = [
        (lambda: TrainSettings("closeness", ("d",), ("v",), epochs="3"), "epochs = '3' is a str; epochs takes a whole"),
        (
            lambda: TrainSettings("closeness", "d", ("v",), epochs=3),
            "data = 'd' is a str; data takes a list of strings",
        ),
        (lambda: FlatTrainSettings(lr="fast"), "lr = 'fast' is a str; lr takes a number"),
        (lambda: FlatTrainSettings(steps=1e5), "steps = 100000.0 is a float; steps takes a whole number"),
        (lambda: ObjectNavTrainSettings(previous_action=1), "previous_action = 1 is a int; previous_action takes true"),
        (lambda: GCNTrainSettings(steps="100"), "steps = '100' is a str; steps takes a whole number .--steps"),
        (lambda: replace(GCNTrainSettings(), held_decisions="no"), "held_decisions = 'no' is a str"),
    ]
    for make, why in wrong:
        with pytest.raises(ValueError, match=why):
            make()
    run = tmp_path / "run"
    run.mkdir()
    (run / base.SETTINGS).write_text(json.dumps({"steps": "many"}))
    with pytest.raises(ValueError, match="steps = 'many' is a str"):
        GCNTrainer.of_run(run)
    (run / base.SETTINGS).write_text(json.dumps({"stepz": 10}))
    with pytest.raises(ValueError, match="settings this code does not know \\(stepz\\)"):
        GCNTrainer.of_run(run)
