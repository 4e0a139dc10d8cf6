"""mjhot.stats: the house bootstrap (stratified by size class), the sign test and the paired comparison."""

from __future__ import annotations

import numpy as np
import pytest

from mjhot.stats import house_interval, paired, sign_test


def test_the_sign_test_is_exact_and_two_sided() -> None:
    assert sign_test(0, 5) == pytest.approx(2 / 32)  # 5 of 5 discordant one way: 2 * (1/2)^5
    assert sign_test(1, 4) == pytest.approx(2 * 6 / 32)
    assert sign_test(4, 1) == sign_test(1, 4)
    assert sign_test(3, 3) == 1.0 and sign_test(0, 0) == 1.0


def test_pairs_count_the_episodes_each_solved_alone_and_bound_the_spl_difference() -> None:
    a = {"success": [True, True, False, False, True], "spl": [0.5, 0.4, 0.0, 0.0, 0.3]}
    b = {"success": [True, False, True, False, True], "spl": [0.3, 0.0, 0.2, 0.0, 0.3]}
    q = paired(a, b)
    assert (q["both"], q["a_only"], q["b_only"], q["neither"]) == (2, 1, 1, 1)
    assert q["sign_test_p"] == 1.0
    assert q["spl_diff"] == pytest.approx(100 * (0.2 + 0.4 - 0.2) / 5)
    lo, hi = q["spl_diff_ci95"]
    assert lo <= q["spl_diff"] <= hi and lo >= -20.0 and hi <= 40.0  # within the per-episode differences
    assert paired(a, b) == q  # seeded
    with pytest.raises(ValueError, match="same episodes"):
        paired(a, {"success": [True], "spl": [0.1]})
    with pytest.raises(ValueError, match="one house per episode"):
        paired(a, b, houses=["small/0", "small/1"])


def test_the_bootstrap_resamples_whole_houses() -> None:
    """A constant difference has a point interval; a house that favours one agent throughout widens the
    interval over houses beyond the one over episodes taken as independent."""
    same = {"success": [True] * 4, "spl": [0.5, 0.4, 0.3, 0.2]}
    better = {"success": [True] * 4, "spl": [0.6, 0.5, 0.4, 0.3]}
    houses = ["small/0", "small/0", "small/1", "small/1"]
    assert paired(better, same, houses=houses)["spl_diff_ci95"] == [10.0, 10.0]
    a = {"success": [True] * 8, "spl": [0.9, 0.9, 0.9, 0.9, 0.1, 0.1, 0.1, 0.1]}
    b = {"success": [True] * 8, "spl": [0.1, 0.1, 0.1, 0.1, 0.9, 0.9, 0.8, 0.9]}
    by_episode = paired(a, b)["spl_diff_ci95"]
    by_house = paired(a, b, houses=["small/0"] * 4 + ["small/1"] * 4)["spl_diff_ci95"]
    assert by_house[1] - by_house[0] > by_episode[1] - by_episode[0]


def test_a_house_interval_covers_the_mean_and_keeps_the_size_mix() -> None:
    """Stratified by size class: every resample has as many small as large houses, so a set whose small
    houses all succeed and large all fail has a point interval at the share of small episodes."""
    houses = [f"small/{i}" for i in range(5)] + [f"large/{i}" for i in range(5)]
    values = [100.0] * 5 + [0.0] * 5
    assert house_interval(values, houses) == (50.0, 50.0)
    rng = np.random.default_rng(0)
    noisy = list(rng.random(40) * 100)
    lo, hi = house_interval(noisy, [f"medium/{i // 2}" for i in range(40)])
    assert lo < float(np.mean(noisy)) < hi and hi - lo < 40
    assert house_interval(noisy, [f"medium/{i // 2}" for i in range(40)]) == (lo, hi)  # seeded
    with pytest.raises(ValueError, match="no episodes"):
        house_interval([], [])
