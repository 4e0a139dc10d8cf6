"""One small real collection shared by the learned-module tests (a val_mini episode, 64 x 64 frames)."""

import pytest

from policies.learned.collect import CollectSettings, collect

SETTINGS = CollectSettings("val_mini", frames=16, every=2, resolution=64, random_share=0.0, seed=0, episodes=1)


@pytest.fixture(scope="session")
def frames_dir(tmp_path_factory):
    out = tmp_path_factory.mktemp("frames")
    collect(SETTINGS, out, workers=1, progress=False)
    return out
