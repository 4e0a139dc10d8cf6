"""A test for every Long-HOT pick and drop rule, on plain positions."""

from mjhot.tasks.rules import TransportState, Where

GOAL = (10.0, 0.0)


def state(objects, container=(50.0, 50.0), **kw) -> TransportState:
    return TransportState.new(objects, container, GOAL, **kw)


def spots(robot):
    return lambda n: [(robot[0] + 0.5 * (i + 1), robot[1]) for i in range(n)]


def test_pickup_takes_the_closest_pickable_object_within_radius():
    s = state([(1.0, 0.0), (0.5, 0.0), (3.0, 0.0)])
    out = s.pickup((0.0, 0.0))
    assert out.ok and out.picked == 1 and out.first_pick
    assert s.items[1].where is Where.HELD
    assert s.hand_state().tolist() == [0, 1, 0, 0]


def test_nothing_within_radius_is_a_wrong_pickup():
    s = state([(1.6, 0.0)])
    out = s.pickup((0.0, 0.0))
    assert not out.ok and out.wrong_pickup
    assert s.items[0].where is Where.FLOOR


def test_capacity_is_two_without_the_container():
    s = state([(0.1, 0.0), (0.2, 0.0), (0.3, 0.0)])
    assert s.pickup((0.0, 0.0)).ok
    assert s.pickup((0.0, 0.0)).ok
    third = s.pickup((0.0, 0.0))
    assert not third.ok and not third.wrong_pickup and "hands full" in third.message
    assert sum(it.where is Where.HELD for it in s.targets) == 2


def test_container_only_with_empty_hands_and_then_unlimited_capacity():
    s = state([(0.1, 0.0), (0.2, 0.0), (0.3, 0.0)], container=(0.05, 0.0))
    first = s.pickup((0.0, 0.0))  # the container is closest and the hand is empty
    assert first.ok and first.picked == 3 and not first.first_pick
    for _ in range(3):
        assert s.pickup((0.0, 0.0)).ok
    assert all(it.where is Where.HELD for it in s.items)


def test_container_refused_when_holding_an_object():
    s = state([(0.1, 0.0)], container=(0.5, 0.0))
    assert s.pickup((0.0, 0.0)).picked == 0
    out = s.pickup((0.0, 0.0))
    assert not out.ok and "container needs empty hands" in out.message
    assert s.container.where is Where.FLOOR


def test_delivery_only_within_radius_of_the_goal():
    s = state([(0.1, 0.0)])
    s.pickup((0.0, 0.0))
    far = s.drop((8.4, 0.0), spots((8.4, 0.0)))  # 1.6 m from the goal
    assert far.ok and not far.delivered and s.goal_state().tolist() == [0]
    s.pickup((8.4, 0.0))
    near = s.drop((8.6, 0.0), spots((8.6, 0.0)))  # 1.4 m
    assert near.delivered == (0,) and s.goal_state().tolist() == [1] and s.success()


def test_drop_away_from_the_goal_leaves_objects_pickable_at_their_new_place():
    s = state([(0.1, 0.0), (0.2, 0.0)])
    s.pickup((0.0, 0.0))
    s.pickup((0.0, 0.0))
    out = s.drop((5.0, 5.0), spots((5.0, 5.0)))
    assert set(out.dropped) == {0, 1}
    assert {it.xy for it in s.targets} == {(5.5, 5.0), (6.0, 5.0)}
    assert not s.pickup((0.0, 0.0)).ok  # no longer at the old place
    again = s.pickup((5.0, 5.0))
    assert again.ok and not again.first_pick  # picked before: no second first-pick reward


def test_delivered_objects_are_not_pickable_and_container_is_put_down_at_the_goal():
    s = state([(9.0, 0.0)], container=(9.15, 0.0))
    assert s.pickup((9.12, 0.0)).picked == 1  # the container, closest
    assert s.pickup((9.12, 0.0)).picked == 0  # the object, into the container
    out = s.drop((9.1, 0.0), spots((9.1, 0.0)))
    assert out.delivered == (0,) and out.dropped == (1,)
    assert s.container.where is Where.FLOOR and s.container.xy == (9.6, 0.0)
    nxt = s.pickup((9.5, 0.0))
    assert nxt.picked == 1  # the container again, never the delivered object
    assert s.targets[0].where is Where.DELIVERED


def test_drop_with_empty_hands_does_nothing():
    s = state([(0.1, 0.0)])
    out = s.drop((0.0, 0.0), spots((0.0, 0.0)))
    assert not out.ok and out.message == "nothing held"


def test_sight_gates_pickup_and_delivery():
    """With a sight test, an object within R but unseen is not pickable (a wrong pickup that names it), a
    seen one is; a drop near an unseen goal delivers nothing."""
    seen = {"ok": False}
    state = TransportState.new([(1.0, 0.0)], None, (0.0, 1.0), sees=lambda robot, xy, index: seen["ok"])
    out = state.pickup((0.0, 0.0))
    assert not out.ok and out.wrong_pickup and out.unseen == (0,) and "in sight" in out.message
    seen["ok"] = True
    assert state.pickup((0.0, 0.0)).ok
    seen["ok"] = False
    out = state.drop((0.0, 0.0), lambda n: [(0.5, 0.5)] * n)
    assert out.delivered == () and out.unseen == (-1,) and state.targets[0].where is Where.FLOOR
