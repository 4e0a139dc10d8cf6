"""How sure a table is: 95% intervals by a bootstrap over houses, and the paired comparison of two agents.

A set has several episodes per house, and episodes of one house are alike, so the unit resampled is the
house, with all its episodes (a cluster bootstrap). Resampling is stratified as rliable's is (Agarwal et
al., NeurIPS 2021: runs resampled within each task): houses are drawn within their size class, so a
resample keeps the set's mix of small, medium and large houses. Percentile intervals, 10,000 resamples,
seeded: the same inputs give the same interval.

Two agents on the same episodes are compared by the exact two-sided sign test on the episodes only one of
them solved, and by the mean per-episode SPL difference with a house-resampled 95% interval.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

RESAMPLES = 10_000


def size_class(house: str) -> str:
    """A house's size class from its ``size/seed`` name (results rows name houses so)."""
    return house.split("/", 1)[0]


def _clusters(houses: Sequence[str], n: int) -> tuple[np.ndarray, np.ndarray]:
    """Each episode's house index, and each house's stratum index."""
    if len(houses) != n:
        raise ValueError(f"{len(houses)} houses for {n} episodes: give one house per episode")
    names, cluster = np.unique(np.asarray(houses, dtype=str), return_inverse=True)
    _, stratum = np.unique([size_class(h) for h in names], return_inverse=True)
    return cluster, stratum


def _resampled_means(
    values: np.ndarray, cluster: np.ndarray, stratum: np.ndarray, resamples: int, seed: int
) -> np.ndarray:
    """Means of ``values`` over ``resamples`` stratified draws of houses (each with all its episodes)."""
    sums = np.bincount(cluster, values, minlength=stratum.size)
    counts = np.bincount(cluster, minlength=stratum.size).astype(float)
    rng = np.random.default_rng(seed)
    total_sum = np.zeros(resamples)
    total_count = np.zeros(resamples)
    for s in range(int(stratum.max()) + 1):
        members = np.flatnonzero(stratum == s)
        drawn = members[rng.integers(0, members.size, size=(resamples, members.size))]
        total_sum += sums[drawn].sum(axis=1)
        total_count += counts[drawn].sum(axis=1)
    return total_sum / total_count


def house_interval(
    values: Sequence[float], houses: Sequence[str], resamples: int = RESAMPLES, seed: int = 0, level: float = 0.95
) -> tuple[float, float]:
    """The ``level`` interval of the mean of per-episode ``values`` by a stratified bootstrap over houses.

    :param values: one value per episode (e.g. success as 0/1 times 100, or SPL in percent).
    :param houses: each episode's house, ``size/seed``; the size class is the stratum.
    """
    v = np.asarray(values, dtype=float)
    if v.size == 0:
        raise ValueError("no episodes: an interval needs at least one")
    cluster, stratum = _clusters(houses, v.size)
    means = _resampled_means(v, cluster, stratum, resamples, seed)
    tail = 100 * (1 - level) / 2
    lo, hi = np.percentile(means, [tail, 100 - tail])
    return float(lo), float(hi)


def sign_test(a_only: int, b_only: int) -> float:
    """Exact two-sided sign test on the discordant episodes: P(a split at least this uneven | p = 1/2)."""
    n = a_only + b_only
    if n == 0:
        return 1.0
    tail = sum(math.comb(n, i) for i in range(min(a_only, b_only) + 1)) / 2**n
    return min(1.0, 2 * tail)


def paired(a: dict, b: dict, houses: Sequence[str] | None = None, resamples: int = RESAMPLES, seed: int = 0) -> dict:
    """Agent ``a`` against ``b`` on the same episodes.

    :param a: per-episode ``success`` (bools) and ``spl`` (0..1) lists.
    :param b: the same for the other agent, over the same episodes in the same order.
    :param houses: each episode's house (``size/seed``), resampled as clusters within size classes (None:
        every episode its own house).
    :return: episodes both / only a / only b / neither solved, the sign test's p, the mean SPL difference
        (points) and its house-resampled 95% interval.
    """
    sa, sb = np.asarray(a["success"], bool), np.asarray(b["success"], bool)
    if sa.shape != sb.shape:
        raise ValueError(f"the two agents ran {sa.size} and {sb.size} episodes: pair them on the same episodes")
    diff = 100.0 * (np.asarray(a["spl"], float) - np.asarray(b["spl"], float))
    houses = list(houses) if houses is not None else [f"episode/{i}" for i in range(diff.size)]
    cluster, stratum = _clusters(houses, diff.size)
    means = _resampled_means(diff, cluster, stratum, resamples, seed)
    a_only, b_only = int((sa & ~sb).sum()), int((~sa & sb).sum())
    return {
        "both": int((sa & sb).sum()),
        "a_only": a_only,
        "b_only": b_only,
        "neither": int((~sa & ~sb).sum()),
        "sign_test_p": round(sign_test(a_only, b_only), 4),
        "spl_diff": round(float(diff.mean()), 2),
        "spl_diff_ci95": [round(float(q), 2) for q in np.percentile(means, [2.5, 97.5])],
    }
