"""`mjhot train`: one registry of trainable modules, each a subclass of the one base; every option of the
commands that made the shipped checkpoints (their cards' ``command``) still parses and means what it meant."""

import json
import shlex
from dataclasses import asdict
from pathlib import Path

import pytest

from policies.learned import store
from policies.learned.training.base import Trainer
from policies.learned.training.registry import TRAINERS, build_parser, main

DOCS = Path(__file__).resolve().parents[4] / "docs" / "models"


def test_every_trainable_module_is_a_trainer_of_the_registry(capsys) -> None:
    assert set(TRAINERS) == set(store.MODEL_CLASSES)  # what the store loads, the registry trains
    for name, trainer in TRAINERS.items():
        assert issubclass(trainer, Trainer) and trainer.name == name and trainer.description
        assert trainer.build_parser().prog == f"mjhot train {name}"
    with pytest.raises(SystemExit):
        main(["--help"])
    text = capsys.readouterr().out
    assert all(name in text and TRAINERS[name].description.split()[0] in text for name in TRAINERS)
    with pytest.raises(SystemExit):
        build_parser().parse_args(["resnet"])
    assert "invalid choice: 'resnet'" in capsys.readouterr().err


@pytest.mark.parametrize("name", store.SHIPPED)
def test_the_shipped_cards_commands_parse_to_their_settings(name) -> None:
    """Each shipped card's command parses with its trainer's options; where the card stores its settings,
    the parsed ones are those (a setting added since counts at its default, which is what it ran)."""
    record = json.loads((DOCS / f"{store.default_stem(name)}.json").read_text())
    argv = shlex.split(record["command"])
    assert argv[:3] == ["mjhot", "train", name]
    trainer = TRAINERS[name]
    args = trainer.build_parser().parse_args(argv[3:])
    settings = asdict(trainer.settings_from(args))
    assert args.export or "--remeasure" in argv
    if "settings" in record:
        assert {**settings, **record["settings"]} == settings, (settings, record["settings"])
    else:  # the perception modules: their defaults
        assert settings["model"] == name and settings["epochs"] == trainer.EPOCHS
