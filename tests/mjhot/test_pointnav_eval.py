"""`mjhot evaluate --task pointnav`: the registered PointNav agent in both modes on the same sampled
episodes, written as the JSON docs/results.md's pointnav block renders; options of the other task are
refused by name."""

import json

from mjhot.cli import main


def test_both_modes_on_the_same_episodes(tmp_path, capsys) -> None:
    out = tmp_path / "pn"
    args = ["evaluate", "--task", "pointnav", "--medium-seeds", "0", "--large-seeds", "--episodes-per-house", "1"]
    assert main([*args, "--max-steps", "150", "--workers", "1", "--out", str(out)]) == 0
    result = json.loads((out / "pointnav.json").read_text())  # a folder: OUT/pointnav.json
    assert result["command"] == "mjhot " + " ".join([*args, "--max-steps", "150", "--workers", "1", "--out", str(out)])
    setup = result["setup"]
    assert setup["agent"] == "policies.pointnav.PointNavAgent(mode, planner='astar')"
    assert setup["houses"] == ["medium/0"] and setup["episodes_per_house"] == 1 and setup["max_steps"] == 150
    modes = [r["mode"] for r in result["episodes"]]
    assert modes == ["ground_truth", "mapping"]
    assert len({r["episode_id"] for r in result["episodes"]}) == 1  # the same episode in both
    assert result["summary"]["ground_truth"]["all"]["episodes"] == 1 and result["summary"]["mapping"]["large"] == {
        "episodes": 0
    }
    assert result["table_markdown"].splitlines()[2].startswith("| ground_truth | all | 1 |")
    assert result["table_markdown"] in capsys.readouterr().out


def test_options_of_the_other_task_are_refused(tmp_path, capsys) -> None:
    assert main(["evaluate", "--task", "pointnav", "--stride", "2", "--video", "1", "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert "--stride, --video: options of Long-HOT (--task longhot, the default), not of --task pointnav" in err
    assert main(["evaluate", "--modes", "mapping", "--out", str(tmp_path)]) == 2
    assert "--modes: options of PointNav (--task pointnav), not of --task longhot" in capsys.readouterr().err
    assert main(["evaluate", "--task", "pointnav", "--medium-seeds", "--large-seeds", "--out", str(tmp_path)]) == 2
    assert "no houses" in capsys.readouterr().err
