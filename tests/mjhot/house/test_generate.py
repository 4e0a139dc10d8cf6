"""Every generated house compiles without warnings, is connected, and its grid agrees with MuJoCo rays.

The seed sweeps (200 houses per size class) judge houses with the validator's own thresholds;
`mjhot bench world --validate 10000` runs the same checks over 10,000.
"""

import hashlib
import json
import subprocess
import sys

import numpy as np
import pytest

from mjhot.house import generate_house
from mjhot.house.validate import check_house, sweep_verdict

SEEDS = 200  # per size in the slow sweep; the default run checks the first few of each size (~10 s a size)
QUICK = {"small": 20, "medium": 10, "large": 4}


@pytest.mark.parametrize(
    "size, seeds",
    [
        *[(size, n) for size, n in QUICK.items()],
        *[pytest.param(size, SEEDS, marks=pytest.mark.slow) for size in QUICK],
    ],
)
def test_houses_compile_connect_and_match_rays(size, seeds):
    """The validator's own verdict (one set of thresholds for this sweep and the 10,000-house one)."""
    verdict = sweep_verdict([check_house(generate_house(seed, size), rays=200, seed=seed) for seed in range(seeds)])
    assert verdict["houses"] == seeds
    assert verdict["passed"], {k: verdict[k] for k in ("failed", "failures", "ray_mismatch_rate")}


def test_large_houses_are_large_buildings_with_corridors():
    for seed in range(5):
        house = generate_house(seed, "large")
        assert max(house.footprint) > 40.0
        assert len(house.rooms) >= 20
        kinds = [r.kind for r in house.rooms]
        assert "corridor" in kinds
        assert len(set(kinds)) >= 4


def test_small_houses_are_small_apartments():
    for seed in range(10):
        house = generate_house(seed, "small")
        assert 3 <= len(house.rooms) <= 4
        assert max(house.footprint) <= 10.0 and min(house.footprint) >= 7.0


def test_houses_have_furniture_meshes_and_varied_materials():
    house = generate_house(5, "medium")
    labels = {s.label for s in house.solids}
    assert {"wall", "floor", "ceiling", "lamp"} <= labels
    assert len(labels - {"wall", "floor", "ceiling", "lamp", "lintel", "corner"}) >= 6  # furniture kinds
    assert any(s.kind == "mesh" for s in house.solids) and house.meshes
    assert len({r.floor_material for r in house.rooms}) >= 2
    assert len({r.wall_material for r in house.rooms}) >= 2


def test_every_room_has_a_door_and_extra_loops_exist():
    loops = 0
    for seed in range(20):
        house = generate_house(seed, "medium")
        assert all(r.doors >= 1 for r in house.rooms)
        loops += len(house.plan.doors) - (len(house.rooms) - 1)
    assert loops > 0  # a spanning tree alone has rooms - 1 doors


def test_unreachable_space_is_marked_and_excluded():
    house = generate_house(1, "large")
    inflated_free = house.grid.inflate(house.spec.robot_radius).free
    assert not (house.reachable & ~inflated_free).any()
    rng = np.random.default_rng(0)
    pts = house.sample_reachable(rng, 500)
    assert house.is_reachable(pts).all()


def _digest(seed: int, size: str) -> str:
    house = generate_house(seed, size)
    h = hashlib.sha256(house.to_xml().encode())
    h.update(house.grid.data.tobytes())
    h.update(house.reachable.tobytes())
    return h.hexdigest()


@pytest.mark.slow  # two fresh interpreters: out of the default run for time
def test_same_seed_same_mjcf_and_grid_in_a_fresh_process():
    cases = [(3, "small"), (8, "medium"), (2, "large")]
    code = (
        "import json, sys; from tests.mjhot.house.test_generate import _digest; "
        f"print(json.dumps([_digest(s, z) for s, z in {cases!r}]))"
    )
    out = subprocess.run(
        [sys.executable, "-c", code],
        capture_output=True,
        text=True,
        check=True,
        env={"PYTHONHASHSEED": "123", "MUJOCO_GL": "egl", "PATH": ""},
    )
    fresh = json.loads(out.stdout.strip().splitlines()[-1])
    assert fresh == [_digest(s, z) for s, z in cases]
    assert generate_house(3, "small").to_xml() != generate_house(4, "small").to_xml()
