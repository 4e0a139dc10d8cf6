import json

import numpy as np
import pytest

from policies.learned.collect import CollectSettings, agent_of, collect
from policies.learned.frames import MIN_VISIBLE_PX, load_frames

from .conftest import SETTINGS


@pytest.mark.xdist_group("frames")  # one worker collects the shared frames once
def test_frames_have_consistent_labels(frames_dir) -> None:
    fs = load_frames(frames_dir)
    a = fs.arrays
    assert len(fs) == 16 and fs.resolution == 64 and fs.k == 4
    assert fs.metas[0]["split"] == "val" and fs.metas[0]["agent"] == "htp"
    assert fs.metas[0]["mode"] == "episodes" and fs.metas[0]["explore_labels"] is True and fs.metas[0]["frames"] == 16
    c, d, px = a["closeness"], a["distance"], a["visible_px"]
    seen = (px >= MIN_VISIBLE_PX) & (d < 5.0)
    np.testing.assert_allclose(c[seen], 1 - d[seen] / 5, rtol=1e-5)
    assert (c[~seen] == 0).all()
    assert seen.any(), "the first 32 steps of this episode (a scan) show some object"
    # A frame whose label says an object is in view has its pixels in the mask (64 x 64 keeps every object).
    for f, obj in zip(*np.nonzero(seen), strict=True):
        assert (a["mask"][f] == obj).any()
    assert (a["explore"] >= 0).all() and (a["explore"][~a["explore_frontier"]] == 0).all()
    assert np.array_equal(a["step"], np.arange(0, 32, 2))


@pytest.mark.xdist_group("frames")  # one worker collects the shared frames once
def test_collect_resumes_and_refuses_other_settings(frames_dir) -> None:
    manifest = collect(SETTINGS, frames_dir, workers=1, progress=False)
    assert manifest["this_run"]["episodes"] == 0 and manifest["frames"] == 16
    assert json.loads((frames_dir / "manifest.json").read_text())["frames"] == 16
    other = CollectSettings("val_mini", 16, 3, 64, 0.0, 0, 1)
    with pytest.raises(ValueError, match="other settings"):
        collect(other, frames_dir, workers=1, progress=False)


def test_bad_settings_are_named(tmp_path) -> None:
    with pytest.raises(ValueError, match="test split"):
        collect(CollectSettings("standard", 10, 2, 64, 0.0, 0, 1), tmp_path, progress=False)
    with pytest.raises(ValueError, match="--every"):
        collect(CollectSettings("val_mini", 10, 0, 64, 0.0, 0, 1), tmp_path, progress=False)


def test_random_walk_share_is_spread() -> None:
    s = CollectSettings("train_mini", 100, 2, 64, 0.25, 0)
    who = [agent_of(s, i, 12) for i in range(12)]
    assert who.count("random") == 3 and who[0] == "random" and who[1] == "htp"
