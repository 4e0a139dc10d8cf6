"""The high-level controller pi_H: a finite-state machine over {Explore, Pickup[Object], Pickup[Container],
Drop} (paper section 4.2 and appendix B.3), as a pure function of what the agent knows.

Appendix B.3, and where it is silent (marked *):

* hands full (``capacity`` targets and no container): Drop if the goal was discovered, else Explore;
* Pickup[Container] when the container was discovered and the hands are empty (* and more targets remain
  than the hands can carry: with two or fewer left the container saves nothing);
* Pickup[Object] when a target that is neither held nor delivered was discovered and there is room, for the
  one whose best node is nearest (* the current one is kept while it stays discovered, so two targets do
  not take turns);
* * Drop also when something is held, the goal is known, and nothing more can be gained first: every
  remaining target is held, or exploration is exhausted with no target known, or the steps left barely
  cover the way to the goal; or (``drop_before_search`` N > 0) at least N targets are held and no remaining
  target is known, so that a search for the rest, which can outlast the episode, starts with them banked;
* otherwise Explore.

"Discovered" means a closeness score above the discovery threshold at some node-direction. The agent
interrupts the running sub-task whenever the decision differs from it.
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass

import numpy as np


class Kind(enum.StrEnum):
    EXPLORE = "explore"
    PICKUP_OBJECT = "pickup_object"
    PICKUP_CONTAINER = "pickup_container"
    DROP = "drop"


@dataclass(frozen=True)
class SubTask:
    kind: Kind
    target: int | None = None  # object index: a target, the container (K) or the goal (K + 1)

    def __str__(self) -> str:
        return self.kind.value if self.target is None else f"{self.kind.value}[{self.target}]"


@dataclass(frozen=True)
class Knowledge:
    """The controller's inputs. Object indices: 0..K-1 targets, K container, K+1 goal."""

    k: int
    hand: np.ndarray  # K+1 hand state
    delivered: np.ndarray  # K goal state
    known: np.ndarray  # K+2 bools: discovered (closeness above the threshold at some node-direction)
    distance: np.ndarray  # K+2: metres from the robot to each object's best node (inf if unknown)
    steps_left: int
    capacity: int  # targets the hands hold without the container (the environment's rule)
    step_m: float  # metres of one FORWARD (the environment's)
    exploration_done: bool = False
    current: SubTask | None = None
    drop_before_search: int = 0  # HTPConfig's: 0 off


def decide(s: Knowledge) -> SubTask:
    k = s.k
    hand = np.asarray(s.hand) > 0.5
    delivered = np.asarray(s.delivered) > 0.5
    known = np.asarray(s.known, dtype=bool)
    held = int(hand[:k].sum())
    has_container = bool(hand[k])
    remaining = [i for i in range(k) if not hand[i] and not delivered[i]]
    goal_known = bool(known[k + 1])
    full = not has_container and held >= s.capacity
    drop = SubTask(Kind.DROP, k + 1)

    if full:
        return drop if goal_known else SubTask(Kind.EXPLORE)
    known_targets = [i for i in remaining if known[i]]
    if held and goal_known:
        # Steps to the goal: about 1.5 steps per 0.25 m (turns), plus a margin for the last metre.
        need = 1.5 * float(s.distance[k + 1]) / s.step_m + 30 if math.isfinite(s.distance[k + 1]) else 0.0
        searching = not known_targets and 0 < s.drop_before_search <= held
        if not remaining or (s.exploration_done and not known_targets) or s.steps_left <= need or searching:
            return drop
    if not has_container and held == 0 and known[k] and len(remaining) > s.capacity:
        return SubTask(Kind.PICKUP_CONTAINER, k)
    if known_targets:
        if s.current is not None and s.current.kind is Kind.PICKUP_OBJECT and s.current.target in known_targets:
            return s.current
        best = min(known_targets, key=lambda i: (float(s.distance[i]), i))
        return SubTask(Kind.PICKUP_OBJECT, best)
    return SubTask(Kind.EXPLORE)
