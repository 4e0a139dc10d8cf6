"""`mjhot calibrate` on a small budget: frames of one train and one val episode, a grid of two settings;
the JSON records the command, the frames and the choice, and a bad budget is named."""

import dataclasses
import json

import pytest

from mjhot.cli import main
from policies.htp import calibrate


@pytest.fixture
def small(monkeypatch):
    """Each dataset's first episode only, and two colour settings instead of the grid's 240."""
    whole = calibrate.load_dataset

    def first(name):
        ds = whole(name)
        return dataclasses.replace(ds, episodes=ds.episodes[:1])

    monkeypatch.setattr(calibrate, "load_dataset", first)
    monkeypatch.setattr(
        calibrate, "GRID", {"hue_tol": (4, 5), "sat_tol": (15,), "value_frac": (0.55,), "min_pixels": (20,)}
    )


def test_a_small_calibration_writes_its_choice(tmp_path, small) -> None:
    out = tmp_path / "calibration.json"
    assert main(["calibrate", "--per-aim", "1", "--out", str(out)]) == 0
    report = json.loads(out.read_text())
    assert report["command"] == f"mjhot calibrate --per-aim 1 --out {out}"
    assert set(report["frames"]) == {"train_mini", "val_mini"} and min(report["frames"].values()) > 4
    chosen = report["chosen"]
    assert chosen["hue_tol"] in (4, 5) and chosen["drop_margin"] == pytest.approx(chosen["pick_margin"] + 0.1)
    assert 0 < report["pick_threshold"] < report["drop_threshold"] < 1
    assert report["grid"] == {k: list(v) for k, v in calibrate.GRID.items()} and "behaviour" not in report


def test_a_bad_budget_is_named(tmp_path, capsys) -> None:
    assert main(["calibrate", "--per-aim", "0", "--out", str(tmp_path / "c.json")]) == 2
    assert "--per-aim must be a positive integer, got 0" in capsys.readouterr().err
