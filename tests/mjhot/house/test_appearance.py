"""The realistic look changes materials and light only: same geometry, deterministic per seed, another image."""

import mujoco
import numpy as np
import pytest

from mjhot.house import generate_house
from mjhot.house.appearance import kelvin_rgb, room_lights


def _model(house, visuals):
    return mujoco.MjModel.from_xml_string(house.to_xml(visuals))


def test_realistic_keeps_the_geometry_and_repeats_itself():
    house = generate_house(3, "small")
    flat, real = _model(house, "flat"), _model(house, "realistic")
    assert flat.ngeom == real.ngeom
    assert np.array_equal(flat.geom_size, real.geom_size) and np.array_equal(flat.geom_pos, real.geom_pos)
    assert np.array_equal(flat.geom_contype, real.geom_contype) and np.array_equal(flat.geom_group, real.geom_group)
    names = [mujoco.mj_id2name(real, mujoco.mjtObj.mjOBJ_MATERIAL, i) for i in range(real.nmat)]
    lit = {n.rsplit(".r", 1)[1] for n in names if ".r" in n}
    assert len(lit) == len(house.plan.rooms)  # each room's surfaces under its own light
    again = generate_house(3, "small")
    assert again.to_xml("realistic") == house.to_xml("realistic")
    other = generate_house(4, "small")
    assert [lt.kelvin for lt in room_lights(other)] != [lt.kelvin for lt in room_lights(house)]


def test_room_lights_vary_in_colour_and_brightness():
    lights = room_lights(generate_house(1, "large"))
    kelvins = [lt.kelvin for lt in lights]
    assert max(kelvins) - min(kelvins) > 1500
    warm, cool = kelvin_rgb(2700.0), kelvin_rgb(6500.0)
    assert warm[0] > warm[2] and np.allclose(cool, 1.0, atol=0.02)


def test_unknown_visuals_are_named():
    with pytest.raises(ValueError, match="unknown visuals 'photoreal'"):
        generate_house(0, "small").to_xml("photoreal")
