"""The closeness CNN's calibration onto HTP's thresholds, fitted on val by `mjhot train closeness` and applied
by `policies.htp.closeness.CNNCloseness` at run time (`policies.htp.closeness.calibrate`).

HTP acts on two closeness thresholds: the discover threshold (an object counts as found) and F_O^th (pick
and drop act), both read here from their homes (`HTPConfig`, and the task's default pick radius R). A
network's raw scores need not mean the same distances; `fit_calibration` finds, by F1 on val frames, the raw
score that best separates each threshold's positives, and `calibrate` (in HTP, where it runs) maps those raw
scores onto the two thresholds, linearly in between.
"""

from __future__ import annotations

import numpy as np

from mjhot.tasks.longhot import LongHOTConfig
from policies.htp.config import HTPConfig

_HTP = HTPConfig()
# F_O^th (pick) of HTP's defaults for the task's default pick radius, and its discover threshold: the
# "within reach" and "found" lines of the cards.
PICK_THRESHOLD = _HTP.act_thresholds(LongHOTConfig().pick_radius)[0]
DISCOVER_THRESHOLD = _HTP.discover_threshold


def fit_calibration(pred: np.ndarray, truth: np.ndarray) -> dict:
    """Raw-score thresholds that best tell, by F1, "found" (truth > `DISCOVER_THRESHOLD`) and "within reach"
    (truth > `PICK_THRESHOLD`), the second above the first."""
    grid = np.round(np.arange(0.02, 0.98, 0.01), 2)
    out: dict = {"targets": [DISCOVER_THRESHOLD, round(PICK_THRESHOLD, 4)], "thresholds": []}
    lower = 0.0
    for target in out["targets"]:
        t_true = truth > target
        best, best_f1 = None, -1.0
        for t in grid[grid > lower]:
            p = pred > t
            tp = int((p & t_true).sum())
            f1 = 2 * tp / max(int(p.sum()) + int(t_true.sum()), 1)
            if f1 > best_f1 + 1e-9:
                best, best_f1 = float(t), f1
        out["thresholds"].append(best)
        lower = best
    return out
