"""Every transition of the appendix B.3 high-level controller."""

from __future__ import annotations

import numpy as np

from policies.htp.fsm import Kind, Knowledge, SubTask, decide

K = 4
C, G = K, K + 1  # container, goal


def know(
    held=(),
    container_held=False,
    delivered=(),
    known=(),
    distance=None,
    steps_left=2000,
    done=False,
    current=None,
) -> Knowledge:
    hand = np.zeros(K + 1)
    hand[list(held)] = 1
    hand[K] = float(container_held)
    dl = np.zeros(K)
    dl[list(delivered)] = 1
    kn = np.zeros(K + 2, dtype=bool)
    kn[list(known)] = True
    dist = np.where(kn, 5.0, np.inf) if distance is None else np.asarray(distance, dtype=float)
    return Knowledge(K, hand, dl, kn, dist, steps_left, 2, 0.25, done, current)


EXPLORE = SubTask(Kind.EXPLORE)
DROP = SubTask(Kind.DROP, G)


def test_nothing_known_explores() -> None:
    assert decide(know()) == EXPLORE


def test_full_hands_drop_when_the_goal_is_known_else_explore() -> None:
    assert decide(know(held=(0, 1), known=(G, 2))) == DROP
    assert decide(know(held=(0, 1), known=(2, C))) == EXPLORE  # goal unknown: look for it, nothing else


def test_room_and_a_known_object_picks_it_up() -> None:
    assert decide(know(known=(2,))) == SubTask(Kind.PICKUP_OBJECT, 2)
    assert decide(know(held=(0,), known=(2, G))) == SubTask(Kind.PICKUP_OBJECT, 2)


def test_the_nearest_known_object_is_chosen_and_the_current_one_kept() -> None:
    dist = [9.0, 3.0, np.inf, 6.0, np.inf, np.inf]
    assert decide(know(known=(0, 1, 3), distance=dist)) == SubTask(Kind.PICKUP_OBJECT, 1)
    current = SubTask(Kind.PICKUP_OBJECT, 3)
    assert decide(know(known=(0, 1, 3), distance=dist, current=current)) == current


def test_held_and_delivered_objects_are_not_picked() -> None:
    assert decide(know(held=(2,), delivered=(1,), known=(1, 2))) == EXPLORE


def test_container_with_empty_hands_comes_first() -> None:
    assert decide(know(known=(C, 0))) == SubTask(Kind.PICKUP_CONTAINER, C)


def test_container_not_taken_with_something_in_hand_or_when_not_worth_it() -> None:
    assert decide(know(held=(0,), known=(C, 1))) == SubTask(Kind.PICKUP_OBJECT, 1)
    # Two targets left: the hands carry them anyway.
    assert decide(know(delivered=(0, 1), known=(C, 2))) == SubTask(Kind.PICKUP_OBJECT, 2)


def test_with_the_container_the_hands_are_never_full() -> None:
    s = know(held=(0, 1), container_held=True, known=(2, G))
    assert decide(s) == SubTask(Kind.PICKUP_OBJECT, 2)


def test_drop_once_every_remaining_object_is_held() -> None:
    assert decide(know(held=(0, 1, 2, 3), container_held=True, known=(G,))) == DROP
    assert decide(know(held=(3,), delivered=(0, 1, 2), known=(G,))) == DROP
    assert decide(know(held=(3,), delivered=(0, 1, 2))) == EXPLORE  # goal not found yet


def test_drop_when_exploration_is_exhausted_or_time_runs_out() -> None:
    assert decide(know(held=(0,), known=(G,))) == EXPLORE
    assert decide(know(held=(0,), known=(G,), done=True)) == DROP
    far = [np.inf] * (K + 1) + [20.0]  # 20 m: ~120 steps plus a margin
    assert decide(know(held=(0,), known=(G,), distance=far, steps_left=1000)) == EXPLORE
    assert decide(know(held=(0,), known=(G,), distance=far, steps_left=100)) == DROP


def test_drop_before_search_banks_what_is_held_before_searching_on() -> None:
    """With ``drop_before_search`` N, N or more held targets go to the known goal before a search for the
    rest; fewer held, a remaining target known, or the goal unknown, and the controller does as before."""
    from dataclasses import replace

    loaded = know(held=(0, 2), container_held=True, known=(G,))
    assert decide(loaded) == EXPLORE  # off (0): the container carries on searching
    assert decide(replace(loaded, drop_before_search=2)) == DROP
    assert decide(replace(loaded, drop_before_search=3)) == EXPLORE
    one_known = know(held=(0, 2), container_held=True, known=(1, G))
    assert decide(replace(one_known, drop_before_search=2)) == SubTask(Kind.PICKUP_OBJECT, 1)
    no_goal = know(held=(0, 2), container_held=True)
    assert decide(replace(no_goal, drop_before_search=2)) == EXPLORE
