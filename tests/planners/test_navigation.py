"""The one navigation loop (`planners.navigation`): escape moves, the bump sensor, and `Navigator` itself
on hand-made maps: it reaches a goal through a door, answers None within tolerance, escapes after repeated
blocked FORWARDs, wiggles when no path exists, and starts afresh when another module drove in between."""

from __future__ import annotations

import math

import numpy as np
import pytest

from mjhot.grid import FREE, OCCUPIED, OccupancyGrid
from planners.follower import FORWARD, TURN_LEFT, TURN_RIGHT
from planners.navigation import BumpSensor, FixedMap, Navigator, NavigatorConfig, escape_moves
from tests.planners.maps import two_rooms


def _box_open_to(side: str) -> OccupancyGrid:
    """A 3 m x 3 m room, walls 0.5 m ahead (+x) and behind, open on the ``side`` only."""
    grid = OccupancyGrid.empty((-1.5, -1.5), (60, 60), 0.05, FREE)
    grid.data[:, 40:] = OCCUPIED  # x >= 0.5
    grid.data[:, :20] = OCCUPIED  # x < -0.5
    if side == "left":
        grid.data[:20, :] = OCCUPIED  # y < -0.5 closed; +y (left of a robot facing +x) open
    else:
        grid.data[40:, :] = OCCUPIED
    grid.invalidate()
    return grid


def test_turns_toward_the_open_side_then_steps_forward() -> None:
    left = escape_moves(_box_open_to("left"), np.zeros(3))
    assert left == [TURN_LEFT] * 3 + [FORWARD, FORWARD]
    right = escape_moves(_box_open_to("right"), np.zeros(3))
    assert right == [TURN_RIGHT] * 3 + [FORWARD, FORWARD]
    # Turns of 45 degrees: the open side (+y) is two turns away.
    assert escape_moves(_box_open_to("left"), np.zeros(3), turn_deg=45.0) == [TURN_LEFT] * 2 + [FORWARD] * 2


def test_bump_sensor_reads_a_forward_that_did_not_move() -> None:
    bumps = BumpSensor()
    pose = np.array([1.0, 1.0, 0.0])
    assert not bumps.check(pose)
    bumps.record(FORWARD, pose)
    assert bumps.check(pose + np.array([0.01, 0, 0])) and not bumps.check(pose + np.array([0.25, 0, 0]))
    bumps.record(TURN_LEFT, pose)
    assert not bumps.check(pose)  # a turn never moves the base
    assert np.array_equal(bumps.last_pose, pose)


def _simulate(nav: Navigator, grid: OccupancyGrid, pose, goal, steps: int = 200, tolerance: float = 0.3):
    """Apply the loop's moves kinematically (0.25 m / 30 degrees, a move into an obstacle does nothing)."""
    pose = np.asarray(pose, dtype=float)
    inflated = grid.inflate(0.18)
    bumps = BumpSensor()
    for t in range(steps):
        bumped = bumps.check(pose)
        action = nav.act(FixedMap(grid), pose, goal, t, bumped, tolerance)
        if action is None:
            return pose, t
        bumps.record(action, pose)
        if action == FORWARD:
            nxt = pose + np.array([0.25 * math.cos(pose[2]), 0.25 * math.sin(pose[2]), 0.0])
            if inflated.value_at(tuple(nxt[:2])) != OCCUPIED:
                pose = nxt
        else:
            pose = pose + np.array([0.0, 0.0, math.radians(30) * (1 if action == TURN_LEFT else -1)])
    return pose, None


def test_reaches_a_goal_through_a_door_and_stops_within_tolerance() -> None:
    grid = two_rooms()  # 3 m x 5 m, a wall at x = 2.5 m with a 1 m door in the middle
    nav = Navigator(NavigatorConfig(unknown_is_free=False, snap_radius=None, pullback=(), replan_every=0))
    pose, t = _simulate(nav, grid, (0.8, 0.8, 0.0), np.array([4.2, 2.2]))
    assert t is not None and float(np.hypot(*(pose[:2] - [4.2, 2.2]))) <= 0.3
    assert nav.stats["plans"] >= 1 and nav.stats["no_path"] == 0
    assert nav.act(FixedMap(grid), pose, np.array([4.2, 2.2]), t + 1) is None  # within tolerance: None


def test_wiggles_when_no_path_exists_and_escapes_after_repeated_blocks() -> None:
    walled = two_rooms(door=False)
    nav = Navigator(NavigatorConfig(unknown_is_free=False, snap_radius=None, pullback=()), seed=3)
    moves = {nav.act(FixedMap(walled), np.array([0.8, 1.5, 0.0]), np.array([4.2, 1.5]), t) for t in range(20)}
    assert nav.no_path and nav.stats["no_path"] == 20 and moves <= {FORWARD, TURN_LEFT, TURN_RIGHT}
    assert len(moves) > 1  # a random wiggle, not one move repeated

    # An obstacle the map does not show blocks every FORWARD: after three the loop turns away and steps.
    open_grid = OccupancyGrid.empty((0.0, 0.0), (60, 100), 0.05, FREE)
    nav = Navigator(NavigatorConfig(unknown_is_free=False, snap_radius=None, pullback=(), stuck_limit=3))
    pose, goal = np.array([1.0, 1.5, 0.0]), np.array([4.0, 1.5])
    actions = [nav.act(FixedMap(open_grid), pose, goal, t, bumped=t > 0) for t in range(5)]
    # Open all round, the escape's heading is straight on: two steps, not a turn.
    assert actions == [FORWARD] * 5 and nav.stats["escapes"] == 1 and nav.stats["plans"] == 3
    # Arriving drops what is left of an escape: a new goal starts with a plan, not a stale escape move.
    blocked = Navigator(NavigatorConfig(unknown_is_free=False, snap_radius=None, pullback=(), stuck_limit=1))
    assert blocked.act(FixedMap(open_grid), pose, goal, 0) == FORWARD
    assert blocked.act(FixedMap(open_grid), pose, goal, 1, bumped=True) == FORWARD  # escape: two steps
    assert blocked.act(FixedMap(open_grid), pose, pose[:2], 2) is None  # at a goal right here
    assert blocked.act(FixedMap(open_grid), pose, np.array([1.0, 2.6]), 3) == TURN_LEFT  # planned: turn left
    assert not blocked.no_path


def test_a_gap_in_steps_drops_the_path() -> None:
    grid = two_rooms()
    nav = Navigator(NavigatorConfig(unknown_is_free=False, snap_radius=None, pullback=(), replan_every=0))
    pose, goal = np.array([0.8, 0.8, 0.0]), np.array([4.2, 2.2])
    nav.act(FixedMap(grid), pose, goal, 0)
    nav.act(FixedMap(grid), pose, goal, 1)
    assert nav.stats["plans"] == 1
    nav.act(FixedMap(grid), pose, goal, 5)  # another module drove for three steps
    assert nav.stats["plans"] == 2


def test_bad_configuration_is_named() -> None:
    with pytest.raises(ValueError, match="planner must be one of"):
        NavigatorConfig(planner="dijkstra")
    with pytest.raises(ValueError, match="margins"):
        NavigatorConfig(margins=())


def test_a_start_wedged_at_the_widest_margin_plans_at_a_narrower_one_when_asked() -> None:
    """In a corridor 0.5 m wide the body radius plus the widest margin (0.18 + 0.12 m) fits nowhere, plus
    0.06 m it does: ``wedged_tries_narrower`` plans there; off (as the shipped results were made), the
    narrower margins are skipped and the loop finds no path."""
    grid = OccupancyGrid.empty((0.0, 0.0), (40, 100), 0.05, OCCUPIED)
    grid.data[12:22, 4:96] = FREE  # y in [0.6, 1.1), x in [0.2, 4.8)
    grid.invalidate()
    pose, goal = np.array([1.0, 0.85, 0.0]), np.array([4.0, 0.85])
    opts = {"unknown_is_free": False, "pullback": ()}
    stuck = Navigator(NavigatorConfig(**opts))
    stuck.act(FixedMap(grid), pose, goal, 0)
    assert stuck.no_path
    freed = Navigator(NavigatorConfig(**opts, wedged_tries_narrower=True))
    assert freed.act(FixedMap(grid), pose, goal, 0) == FORWARD and not freed.no_path
    reached, t = _simulate(Navigator(NavigatorConfig(**opts, wedged_tries_narrower=True)), grid, pose, goal)
    assert t is not None and float(np.hypot(*(reached[:2] - goal))) <= 0.3
