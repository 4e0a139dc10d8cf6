"""scripts/objectnav_breakdown.py groups val episodes by what the robot saw at the start, and names a policy
it cannot load."""

from __future__ import annotations

import pytest

from tests.scripts.load import load_script


def _module():
    return load_script("objectnav_breakdown")


def test_groups_split_successes_by_the_start():
    rows = [
        {
            "success": True,
            "in_sight": True,
            "in_picture": True,
            "geodesic_distance": 1.2,
            "size": "small",
            "object": "goal",
        },
        {
            "success": False,
            "in_sight": True,
            "in_picture": True,
            "geodesic_distance": 4.9,
            "size": "large",
            "object": "goal",
        },
        {
            "success": False,
            "in_sight": False,
            "in_picture": False,
            "geodesic_distance": 4.1,
            "size": "large",
            "object": "target",
        },
    ]
    g = _module().groups(rows)
    assert g["all"]["all"] == {"episodes": 3, "success": pytest.approx(0.333, abs=1e-3)}
    assert g["in_sight_and_picture"]["sight=True, picture=True"] == {"episodes": 2, "success": 0.5}
    assert g["in_sight_and_picture"]["sight=False, picture=False"]["success"] == 0.0
    assert g["geodesic_m"]["4-5 m"] == {"episodes": 2, "success": 0.0}
    assert g["size"]["small"]["success"] == 1.0 and g["object"]["target"]["episodes"] == 1


def test_a_folder_without_a_run_is_named(tmp_path):
    with pytest.raises(FileNotFoundError, match="no settings.json"):
        _module().load_policy(str(tmp_path))
