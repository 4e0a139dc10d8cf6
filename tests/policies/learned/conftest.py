"""Small real collections shared by the learned-module tests: a val_mini episode (64 x 64 frames, `frames_dir`),
and two train_mini episodes split frame by frame into the frames a trainer learns from and frames held apart
from it (`train_frames`), to check what it learnt against a constant predictor."""

import numpy as np
import pytest

from policies.learned.collect import CollectSettings, collect
from policies.learned.frames import ARRAYS, read_meta, write_shard

SETTINGS = CollectSettings("val_mini", frames=16, every=2, resolution=64, random_share=0.0, seed=0, episodes=1)
TRAIN = CollectSettings("train_mini", frames=96, every=2, resolution=64, random_share=0.0, seed=0, episodes=2)


@pytest.fixture(scope="session")
def frames_dir(tmp_path_factory):
    out = tmp_path_factory.mktemp("frames")
    collect(SETTINGS, out, workers=1, progress=False)
    return out


@pytest.fixture(scope="session")
def train_frames(tmp_path_factory):
    """(learn, held): the even and the odd frames of two train_mini episodes (48 each, every 2nd step), as shards
    of the same episodes."""
    out = tmp_path_factory.mktemp("train_frames")
    collect(TRAIN, out / "all", workers=1, progress=False)
    learn, held = out / "learn", out / "held"
    learn.mkdir()
    held.mkdir()
    for path in sorted((out / "all").glob("frames-*.npz")):
        with np.load(path) as z:
            arrays = {k: z[k] for k in ARRAYS}
        meta = read_meta(path)
        write_shard(learn / path.name, {k: v[0::2] for k, v in arrays.items()}, meta)
        write_shard(held / path.name, {k: v[1::2] for k, v in arrays.items()}, meta)
    return learn, held
