"""The closeness CNN's calibration: fitted on val by the trainer (`policies.learned.training.calibration`),
applied by HTP (`policies.htp.closeness.calibrate`)."""

import numpy as np

from policies.htp.closeness import calibrate
from policies.learned.training.calibration import DISCOVER_THRESHOLD, PICK_THRESHOLD, fit_calibration


def test_calibration_maps_the_val_fitted_thresholds_onto_htps() -> None:
    rng = np.random.default_rng(0)
    truth = np.clip(rng.uniform(-0.5, 1.0, 5000), 0, None)
    raw = np.clip(truth * 0.6 + 0.2 * (truth > 0), 0, 1)  # a predictor that reads low, but in order
    cal = fit_calibration(raw, truth)
    lo, hi = cal["thresholds"]
    assert lo < hi and cal["targets"] == [DISCOVER_THRESHOLD, round(PICK_THRESHOLD, 4)]
    fixed = calibrate(raw, cal)
    assert ((fixed > DISCOVER_THRESHOLD) == (truth > DISCOVER_THRESHOLD)).mean() > 0.99
    assert ((fixed > PICK_THRESHOLD) == (truth > PICK_THRESHOLD)).mean() > 0.99
    assert np.all(np.diff(calibrate(np.linspace(0, 1, 50), cal)) >= 0)
    assert calibrate(raw, None) is raw
