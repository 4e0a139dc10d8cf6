"""`mjhot failures RUN`: a run's failures rerun alone with the recorder repeat as recorded, their strips and
the JSON the report's failures block reads are written (with the run's setting and fingerprint), and a
folder that is no run is named."""

import json

import cv2
import pytest

from mjhot.cli import main
from mjhot.evaluate import evaluate
from mjhot.failures import choose, failure_mode
from mjhot.tasks.longhot import LongHOTConfig


def test_failures_are_rerun_and_strips_written(tmp_path) -> None:
    run = tmp_path / "run"
    # 30 steps: the oracle fails every episode, some targets never picked (flat visuals: faster).
    evaluate("oracle", "standard", run, episodes=2, progress=False, config=LongHOTConfig(max_steps=30, visuals="flat"))
    summary = json.loads((run / "summary.json").read_text())
    recorded = {"setting": {"agent": "oracle"}, "fingerprint": {"digest": "0" * 16}}  # as a fingerprinted run's
    (run / "summary.json").write_text(json.dumps({**summary, **recorded}))
    media = tmp_path / "media"
    assert main(["failures", str(run), "--n", "1", "--media", str(media)]) == 0
    report = json.loads((media / "failures.json").read_text())
    assert report["command"] == f"mjhot failures {run} --n 1 --media {media}"
    assert report["episodes"] == report["failures"] == 2 and report["run_title"] == summary["title"]
    assert sum(report["modes"].values()) == 2 and all("never picked up" in m for m in report["modes"])
    (shown,) = report["shown"]
    assert shown["repeated"] is True and shown["image"] == "failure_1.png" and shown["steps"] == 30
    assert (run / "failure_videos" / f"{shown['episode_id']}.mp4").stat().st_size > 1000
    assert cv2.imread(str(media / "failure_1.png")) is not None
    assert report["setting"] == recorded["setting"] and report["fingerprint"] == recorded["fingerprint"]
    # --reuse makes the strip from the video and keeps what the rerun found.
    assert main(["failures", str(run), "--n", "1", "--media", str(media), "--reuse"]) == 0
    assert json.loads((media / "failures.json").read_text())["shown"][0]["repeated"] is True


def test_the_shown_failures_take_the_modes_in_turn() -> None:
    rows = [
        {"episode_id": str(i), "target_picked": picked}
        for i, picked in enumerate([[True, False], [True, False], [False, False], [True, True]])
    ]
    assert failure_mode(rows[3]) == "every target picked up, not all delivered"
    assert [r["episode_id"] for r in choose(rows, 3)] == ["0", "2", "3"]  # the commonest mode first
    assert [r["episode_id"] for r in choose(rows, 9)] == ["0", "2", "3", "1"]


@pytest.mark.parametrize("args", [[], ["--n", "0"]])
def test_bad_input_is_named(tmp_path, capsys, args) -> None:
    if args:
        (tmp_path / "run.json").write_text("{}")
        (tmp_path / "results.jsonl").write_text("")
    assert main(["failures", str(tmp_path), *args]) == 2
    err = capsys.readouterr().err
    assert ("--n must be a positive number" in err) if args else ("holds no run.json: give a folder" in err)
