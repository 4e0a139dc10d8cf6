"""The checkpoints shipped in the package: each loads by name, is small, and its card says what made it and
how it measured on val (the numbers docs/models/<module>.json and the README show)."""

import json
from pathlib import Path

import pytest

from policies.learned import store

DOCS = Path(__file__).resolve().parents[3] / "docs" / "models"


@pytest.mark.parametrize("name", store.SHIPPED)
def test_shipped_checkpoint_loads_with_its_card(name) -> None:
    model, card = store.load(name)
    assert not model.training
    # PPO steps, or DAgger rounds alone (the object-nav policy's recipe)
    assert card["command"].startswith(f"mjhot train {name}") and (card["steps"] > 0 or card.get("imitation"))
    if name == "potential":  # trained on train houses explored on maps, checked on val houses
        from policies.learned.training.potential import PotentialTrainSettings

        data, settings = card["data"], card["settings"]
        assert data["train_houses"] == settings["houses"] >= PotentialTrainSettings().houses
        assert data["train_samples"] > 0 and card["val"]["choice"]["samples"] > 0
    elif name not in store.PERCEPTION:  # trained by RL on episodes of a train set, checked on a val set
        from mjhot.episodes.dataset import load_dataset

        settings = card["settings"]
        train = settings["dataset"] if name == "gcn" else settings["train"]
        assert load_dataset(train).split == "train" and load_dataset(settings["val"]).split == "val"
        if name in store.BASELINES_SHIPPED:  # the shipped weights measured again on the run's val episodes
            assert card["val_shipped"]["episodes"] == card["val"]["episodes"] > 0
            assert card["settings"]["baseline"] == name
        elif name == "objectnav":
            assert card["val_sampled"]["episodes"] == card["val"]["episodes"] > 0
        else:  # the GCN's figure beside the nearest frontier's, on the same val episodes
            assert card["val"]["gcn"]["episodes"] == card["val"]["nearest_frontier"]["episodes"] > 0
    else:
        assert card["train_data"]["splits"] == ["train"] and card["val_data"]["splits"] == ["val"]
    stem = store.default_stem(name)  # the card is named as the checkpoint file is
    record = json.loads((DOCS / f"{stem}.json").read_text())
    assert record["val"] == card["val"] and record["steps"] == card["steps"]
    assert record.get("checkpoint", f"{stem}.pt") == store.checkpoint_path(name).name
    assert (DOCS / f"{stem}.md").exists() and (DOCS / f"{stem}_curve.png").exists()
    # a bare stem names a file in the package's checkpoints folder, whatever the cwd
    assert store.resolve(name, stem) == store.checkpoint_path(name)


def test_the_object_nav_default_is_the_in_view_policy() -> None:
    """HTP's object_nav="ppo" loads the policy trained on the starts HTP hands over from (docs/models)."""
    _, card = store.load("objectnav")
    assert store.checkpoint_path("objectnav").name == "objectnav_inview.pt"
    assert card["settings"]["starts"] == "in_view" and card["val_sampled"]["success"] >= 0.8


def test_shipped_checkpoints_are_small() -> None:
    """HTP's learned perception within 20 MB together (its issue's budget); everything, the four baselines'
    recurrent policies (two LSTMs each, the map encoder's 2.7M-weight layer) included, within 45 MB, and no
    one checkpoint above 12 MB (an OracleMap policy is 10.7 MB in float16)."""
    assert {p.stem for p in store.CHECKPOINT_DIR.glob("*.pt")} == {store.default_stem(n) for n in store.SHIPPED}
    perception = sum(store.checkpoint_path(n).stat().st_size for n in store.PERCEPTION)
    assert perception < 20e6, f"the perception checkpoints take {perception / 1e6:.1f} MB (the budget is 20 MB)"
    total = sum(store.checkpoint_path(n).stat().st_size for n in store.SHIPPED)
    assert total < 45e6, f"the shipped checkpoints take {total / 1e6:.1f} MB (the budget is 45 MB)"
    largest = max(store.SHIPPED, key=lambda n: store.checkpoint_path(n).stat().st_size)
    assert store.checkpoint_path(largest).stat().st_size < 12e6, f"{store.checkpoint_path(largest).name} is above 12 MB"


def test_the_gcn_trainer_defaults_are_the_shipped_gcns_recipe() -> None:
    """`mjhot train gcn --export` (the card's command) makes the shipped GCN: the trainer's defaults equal the
    settings its card stored, field for field (the first card predates `composition`, `distances` and
    `held_decisions`, whose defaults then are what it ran: the colour agent, no distance features, a fresh
    choice every step)."""
    from dataclasses import asdict

    from policies.learned.training.gcn import GCNTrainSettings

    _, card = store.load("gcn")
    stored = {"composition": "colour", "distances": False, "held_decisions": False, **card["settings"]}
    assert card["command"] == "mjhot train gcn --export"
    assert asdict(GCNTrainSettings()) == stored
