"""`mjhot media`: the path-length histograms count every episode once, the world's pictures are written with
the JSON the README's caption is made from, and bad arguments are named."""

import functools
import json

import cv2
import pytest

from mjhot import media
from mjhot.cli import main
from mjhot.episodes.dataset import load_dataset


def test_histogram_counts_every_episode_once(tmp_path) -> None:
    out = tmp_path / "h.png"
    assert main(["media", "paths", "--sets", "standard", "large_harder", "--bin", "5", "--out", str(out)]) == 0
    img = cv2.imread(str(out))
    assert img is not None and img.shape == (media.PANEL_H, 2 * media.PANEL_W, 3) and img.std() > 10
    record = json.loads(out.with_suffix(".json").read_text())
    assert record["bin_m"] == 5.0 and "commit" in record and "code_id" in record
    assert record["command"] == f"mjhot media paths --sets standard large_harder --bin 5 --out {out}"
    for name in ("standard", "large_harder"):
        eps = load_dataset(name).episodes
        s = record["sets"][name]
        assert sum(s["counts"]) == s["episodes"] == len(eps)
        assert s["min_m"] <= s["median_m"] <= s["max_m"]
    # The harder level walks further: its median reference path is longer.
    assert record["sets"]["large_harder"]["median_m"] > record["sets"]["standard"]["median_m"]


@pytest.mark.slow  # CI time: mjhot media's paths and its errors are checked by default
def test_the_world_pictures_and_their_record(tmp_path, monkeypatch) -> None:
    # HTP's view after 5 steps instead of 400: what is drawn is under test, not how far HTP gets.
    monkeypatch.setattr(media, "htp_frame", functools.partial(media.htp_frame, step=5))
    assert main(["media", "world", "--size", "small", "--steps", "5", "--out", str(tmp_path)]) == 0
    record = json.loads((tmp_path / "media.json").read_text())
    assert record["images"] == list(media.IMAGES) and record["command"].startswith("mjhot media world")
    for name in media.IMAGES:
        img = cv2.imread(str(tmp_path / name))
        assert img is not None and img.std() > 5, name
    assert cv2.imread(str(tmp_path / "htp.png")).shape[0] == 384  # the camera beside HTP's own panel


def test_bad_arguments_are_named(tmp_path, capsys) -> None:
    assert main(["media", "paths", "--bin", "0", "--out", str(tmp_path / "x.png")]) == 2
    assert "--bin must be a width > 0 m, got 0.0" in capsys.readouterr().err
    assert main(["media", "paths", "--out", str(tmp_path / "x.jpg")]) == 2
    assert "give a .png path" in capsys.readouterr().err
    assert main(["media", "world", "--steps", "0", "--out", str(tmp_path)]) == 2
    assert "--steps must be a positive number of moves" in capsys.readouterr().err
