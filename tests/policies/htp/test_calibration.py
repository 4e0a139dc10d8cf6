"""HTP's default thresholds are the ones mjhot calibrate chose on train houses (docs/results/), so a
default changed by hand, or a calibration rerun without updating the defaults, fails here."""

import json
from pathlib import Path

from policies.htp.config import HTPConfig

CALIBRATION = Path(__file__).resolve().parents[3] / "docs" / "results" / "calibration_htp.json"


def test_the_defaults_are_the_calibrated_choices():
    report = json.loads(CALIBRATION.read_text())
    defaults = HTPConfig()
    assert report["chosen"], "the calibration chose nothing"
    for key, value in report["chosen"].items():
        assert getattr(defaults, key) == value, f"HTPConfig.{key} = {getattr(defaults, key)}, calibrated {value}"
    # The calibration fitted on train houses and checked on val; no test house was looked at.
    assert set(report["frames"]) == {"train_mini", "val_mini"}
