import pytest

from mjhot.house import SIZE_CLASSES, generate_house
from mjhot.house.spec import resolve_spec


def test_unknown_size_names_the_accepted_values():
    with pytest.raises(ValueError, match=r"unknown size class 'huge'.*small.*medium.*large"):
        generate_house(0, "huge")


@pytest.mark.parametrize("seed", [1.5, "3", None, True])
def test_seed_must_be_an_integer(seed):
    with pytest.raises(TypeError, match="seed must be an integer"):
        generate_house(seed, "small")


def test_negative_seed_is_rejected():
    with pytest.raises(ValueError, match="non-negative"):
        generate_house(-1, "small")


def test_override_that_cannot_fit_names_the_limit():
    with pytest.raises(ValueError, match=r"rooms=40 cannot fit a 8(\.0)? x 6(\.0)? m footprint.*at most 6"):
        generate_house(0, "small", rooms=40, footprint=(8.0, 6.0))


@pytest.mark.parametrize(
    "kwargs, message",
    [
        (dict(rooms=0), "rooms must be a positive integer"),
        (dict(rooms=2.5), "rooms must be a positive integer"),
        (dict(footprint=(2.0, 10.0)), r"footprint sides must each lie in \[4, 120\]"),
        (dict(footprint="big"), "footprint must be"),
        (dict(grid_resolution=0.0), "grid_resolution"),
    ],
)
def test_bad_overrides(kwargs, message):
    with pytest.raises(ValueError, match=message):
        generate_house(0, "medium", **kwargs)


def test_overrides_are_honoured():
    house = generate_house(4, "small", rooms=5, footprint=(12.0, 10.0))
    assert house.footprint == (12.0, 10.0)
    assert len(house.rooms) == 5
    bigger = generate_house(4, "medium", rooms=12)
    assert len(bigger.rooms) == 12 and bigger.footprint[0] * bigger.footprint[1] > 150


@pytest.mark.parametrize("size", sorted(SIZE_CLASSES))
def test_size_classes_draw_within_their_ranges(size):
    cls = SIZE_CLASSES[size]
    for seed in range(30):
        spec = resolve_spec(seed, size)
        assert cls.length[0] - 0.05 <= spec.length <= cls.length[1] + 0.05
        assert cls.width[0] - 0.05 <= spec.width <= cls.width[1] + 0.05
        assert cls.rooms[0] <= spec.rooms <= cls.rooms[1]
