"""The path-length histogram script: a PNG per call, and counts that add up to the set's episodes."""

from __future__ import annotations

import json

import cv2
import pytest

from tests.scripts.load import load_script


def _script():
    return load_script("path_length_histogram")


def test_histogram_counts_every_episode_once(tmp_path):
    from mjhot.episodes.dataset import load_dataset

    out = tmp_path / "h.png"
    assert _script().main(["--sets", "standard", "large_harder", "--bin", "5", "--out", str(out)]) == 0
    img = cv2.imread(str(out))
    assert img is not None and img.shape[0] > 100 and img.shape[1] > 500 and img.std() > 10
    record = json.loads(out.with_suffix(".json").read_text())
    assert record["bin_m"] == 5.0 and "commit" in record and "code_id" in record
    for name in ("standard", "large_harder"):
        eps = load_dataset(name).episodes
        s = record["sets"][name]
        assert sum(s["counts"]) == s["episodes"] == len(eps)
        assert s["min_m"] <= s["median_m"] <= s["max_m"]
    # The harder level walks further: its median reference path is longer.
    assert record["sets"]["large_harder"]["median_m"] > record["sets"]["standard"]["median_m"]


def test_a_bad_bin_is_refused(tmp_path):
    with pytest.raises(SystemExit):
        _script().main(["--bin", "0", "--out", str(tmp_path / "x.png")])
