"""scripts/paired_variants.py: the sign test and the paired comparison, and their rendering in the README."""

from __future__ import annotations

import pytest

from tests.scripts.load import load_script


@pytest.fixture
def pv():
    return load_script("paired_variants")


def test_the_sign_test_is_exact_and_two_sided(pv) -> None:
    assert pv.sign_test(0, 5) == pytest.approx(2 / 32)  # 5 of 5 discordant one way: 2 * (1/2)^5
    assert pv.sign_test(1, 4) == pytest.approx(2 * 6 / 32)
    assert pv.sign_test(4, 1) == pv.sign_test(1, 4)
    assert pv.sign_test(3, 3) == 1.0 and pv.sign_test(0, 0) == 1.0


def test_a_variant_is_an_agent_with_keyword_arguments_under_its_own_label(pv) -> None:
    given = [["htp-oracle-scorer", "htp", '{"config": {"preset": "nearest_paper", "scorer": "oracle"}}']]
    assert pv.parse_variants(given) == {
        "htp-oracle-scorer": ("htp", {"config": {"preset": "nearest_paper", "scorer": "oracle"}})
    }
    with pytest.raises(ValueError, match="x: KWARGS_JSON is not JSON"):
        pv.parse_variants([["x", "htp", "{config"]])
    with pytest.raises(ValueError, match="a JSON object"):
        pv.parse_variants([["x", "htp", "[1]"]])


def test_pairs_count_the_episodes_each_solved_alone_and_bound_the_spl_difference(pv) -> None:
    a = {"success": [True, True, False, False, True], "spl": [0.5, 0.4, 0.0, 0.0, 0.3]}
    b = {"success": [True, False, True, False, True], "spl": [0.3, 0.0, 0.2, 0.0, 0.3]}
    q = pv.paired(a, b)
    assert (q["both"], q["a_only"], q["b_only"], q["neither"]) == (2, 1, 1, 1)
    assert q["sign_test_p"] == 1.0
    assert q["spl_diff"] == pytest.approx(100 * (0.2 + 0.4 - 0.2) / 5)
    lo, hi = q["spl_diff_ci95"]
    assert lo <= q["spl_diff"] <= hi and lo >= -20.0 and hi <= 40.0  # within the per-episode differences
    assert pv.paired(a, b) == q  # seeded
    with pytest.raises(ValueError, match="same episodes"):
        pv.paired(a, {"success": [True], "spl": [0.1]})
    with pytest.raises(ValueError, match="one house per episode"):
        pv.paired(a, b, houses=["h0", "h1"])


def test_the_bootstrap_resamples_whole_houses(pv) -> None:
    """A constant difference has a point interval; a house that favours one agent throughout widens the
    interval over houses beyond the one over episodes taken as independent."""
    same = {"success": [True] * 4, "spl": [0.5, 0.4, 0.3, 0.2]}
    better = {"success": [True] * 4, "spl": [0.6, 0.5, 0.4, 0.3]}
    assert pv.paired(better, same, houses=["h0", "h0", "h1", "h1"])["spl_diff_ci95"] == [10.0, 10.0]
    a = {"success": [True] * 8, "spl": [0.9, 0.9, 0.9, 0.9, 0.1, 0.1, 0.1, 0.1]}
    b = {"success": [True] * 8, "spl": [0.1, 0.1, 0.1, 0.1, 0.9, 0.9, 0.8, 0.9]}
    by_episode = pv.paired(a, b)["spl_diff_ci95"]
    by_house = pv.paired(a, b, houses=["h0"] * 4 + ["h1"] * 4)["spl_diff_ci95"]
    assert by_house[1] - by_house[0] > by_episode[1] - by_episode[0]


def test_agents_are_paired_only_on_the_same_episodes(pv) -> None:
    assert pv.same_episodes({"x": ["e1", "e2"], "y": ["e1", "e2"]}) == ["e1", "e2"]
    with pytest.raises(ValueError, match="y ran other episodes than x"):
        pv.same_episodes({"x": ["e1", "e2"], "y": ["e2", "e1"]})


def test_the_readme_block_names_the_variants_and_each_pair(pv) -> None:
    figures = load_script("readme_figures")
    per = {
        "htp-gcn": {"success": [True, True, False], "spl": [0.5, 0.4, 0.0]},
        "htp-nearest-paper": {"success": [True, False, False], "spl": [0.4, 0.0, 0.0]},
    }
    rows = [
        {"agent": n, "episodes": 3, "success": 100 * sum(p["success"]) / 3, "spl": 30.0, "progress": 50.0}
        | {"mean_steps": 1000.0}
        for n, p in per.items()
    ]
    data = {
        "command": "python scripts/paired_variants.py",
        "dataset": "standard",
        "stride": 2,
        "episode_ids": ["a", "b", "c"],
        "rows": rows,
        "pairs": [{"a": "htp-gcn", "b": "htp-nearest-paper", **pv.paired(per["htp-gcn"], per["htp-nearest-paper"])}],
    }
    text = figures.paired_block(data)
    assert "| HTP-GCN | 3 | 66.7 | 30.0 |" in text
    assert "| HTP-GCN against HTP-NearestFrontier (paper) | 1 | 1 | 0 | 1 | 1.000 | +16.7 [" in text
    assert "houses resampled" in text
