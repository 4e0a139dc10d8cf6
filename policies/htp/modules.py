"""The one small protocol HTP's modules share, and the per-step context the agent hands them.

The context carries only what the agent derived from its permitted observations (RGB-D, odometry, hand and
goal state); no module sees the raw observation dict, so none can reach a privileged entry. The one exception
is declared: a module with a true ``requires_privileged`` (the oracle exploration scorer, an upper bound, not
an agent of the benchmark) makes the agent ask the harness for the privileged environment and hand the
privileged observations over in ``StepContext.privileged``; every other module sees None there.

Every module (node encoder, closeness source, exploration scorer, object-navigation policy, low-level
controller) has a ``name``, ``reset()`` (a new episode) and ``seed(int)`` (evaluation seeds each episode),
plus one call of its kind, which reads a `StepContext` and nothing else. The agent builds the context once
per step from the observations and its own state (map, graph, frontiers), so a module can be swapped (e.g.
random closeness for an ablation) without touching any other: modules never call each other except through
what the context carries (the object-navigation policy may drive the low-level controller it finds there).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Protocol, runtime_checkable

import numpy as np

# The Long-HOT action indices, re-exported for the modules from their one home (the robot's moves, the
# task's pick and drop).
from mjhot.tasks.longhot import ACTION_NAMES as ACTION_NAMES
from mjhot.tasks.longhot import DROP as DROP
from mjhot.tasks.longhot import PICKUP as PICKUP
from planners.egomap import EgoMap
from planners.follower import FORWARD as FORWARD
from planners.follower import TURN_LEFT as TURN_LEFT
from planners.follower import TURN_RIGHT as TURN_RIGHT
from policies.htp.graph import Localisation, TopoGraph
from policies.htp.perception import ColourSegmenter, Detection

if TYPE_CHECKING:
    from planners.path import Path
    from policies.htp.frontiers import TrackedFrontier
    from policies.htp.fsm import SubTask


@dataclass
class StepContext:
    """What one step's modules may read. Object indices: 0..K-1 targets, K container, K+1 goal."""

    t: int  # steps taken so far in the episode
    max_steps: int
    k: int
    rgb: np.ndarray
    depth: np.ndarray
    pose: np.ndarray  # odometry (x, y, yaw)
    hand: np.ndarray  # K+1 hand state
    delivered: np.ndarray  # K goal state
    labels: np.ndarray  # (H, W) colour labels (ColourSegmenter.labels)
    detections: dict[int, Detection]
    segmenter: ColourSegmenter
    map: EgoMap
    graph: TopoGraph
    loc: Localisation
    bumped: bool  # the last FORWARD did not move the robot
    rng: np.random.Generator
    turn_deg: float  # the environment's TURN (EnvInfo): what a look around and a centring are made of
    closeness: np.ndarray = field(default_factory=lambda: np.zeros(0))  # this view's, set by the closeness source
    frontiers: list[TrackedFrontier] = field(default_factory=list)
    controller: LowLevelController | None = None
    # The privileged observations (`mjhot.tasks.longhot`'s "privileged/..." entries), only for an agent whose
    # modules declare ``requires_privileged``; and the objects the memory counts as discovered, only for a
    # scorer that ``reads_knowledge`` (both None otherwise).
    privileged: dict[str, np.ndarray] | None = None
    known: np.ndarray | None = None

    @property
    def full_turn(self) -> int:
        """TURNs in a full circle."""
        return max(1, round(360.0 / self.turn_deg))

    @property
    def container(self) -> int:
        return self.k

    @property
    def goal(self) -> int:
        return self.k + 1


@runtime_checkable
class HTPModule(Protocol):
    name: str

    def reset(self) -> None: ...

    def seed(self, seed: int) -> None: ...


class Module:
    """A convenience base: a name, no state to reset, an optional generator to seed."""

    name = "module"

    def __init__(self, seed: int = 0) -> None:
        self.rng = np.random.default_rng(seed)

    def reset(self) -> None:
        return None

    def seed(self, seed: int) -> None:
        self.rng = np.random.default_rng(seed)


class NodeEncoder(HTPModule, Protocol):
    """F_A: a frame -> the node-direction feature vector of length ``dim``."""

    dim: int

    def encode(self, rgb: np.ndarray, depth: np.ndarray) -> np.ndarray: ...


class ClosenessSource(HTPModule, Protocol):
    """F_O: the current view -> a closeness score in [0, 1] for each of the K + 2 objects, and, where the
    source can tell, where each object is ((K + 2, 2) world points, NaN rows unknown; None: no positions)."""

    def closeness(self, ctx: StepContext) -> np.ndarray: ...

    def positions(self, ctx: StepContext) -> np.ndarray | None: ...


class ExplorationScorer(HTPModule, Protocol):
    """F_E: an exploration score per node-direction, (N, D), -inf where no frontier has it as parent. A scorer
    that reads the graph's node features says so with a true ``reads_features`` attribute: the agent runs
    the encoder F_A only then (it costs a network pass a step, and nothing else reads the features). One
    that reads ``StepContext.known`` says so with ``reads_knowledge``, and one that reads the privileged
    observations with ``requires_privileged`` (it then takes the environment's `EnvInfo` in ``configure``)."""

    def scores(self, ctx: StepContext) -> np.ndarray: ...


class ObjectNavPolicy(HTPModule, Protocol):
    """Last-mile navigation toward object ``target``: FORWARD / TURN_LEFT / TURN_RIGHT, or None to give up.
    ``hint`` is where the graph last saw it, if it knows."""

    def act(self, ctx: StepContext, target: int, hint: np.ndarray | None = None) -> int | None: ...


class ObjectMemory(HTPModule, Protocol):
    """What the agent keeps of the objects it has seen (`policies.htp.memory`): it stores each view's
    closeness, says which objects are discovered and how far, and how pick-drop and the controller use it."""

    drives_to_views: bool  # pick-drop drives to the best stored view before object navigation
    redecides_after_give_up: bool  # after pick-drop gives up, decide again at once (else explore)

    def store(self, ctx: StepContext, closeness: np.ndarray, positions: np.ndarray | None) -> None: ...

    def put_down(self, ctx: StepContext, obj: int) -> None: ...

    def discovered(self, ctx: StepContext, threshold: float) -> tuple[np.ndarray, np.ndarray]: ...

    def forget_view(self, ctx: StepContext, obj: int, node: tuple[int, int] | None) -> None: ...

    def hold(self, choice: SubTask, current: SubTask | None, running: bool) -> SubTask: ...


class LowLevelController(HTPModule, Protocol):
    """Point-goal navigation on the agent's map. ``act`` returns None once within ``tolerance`` of ``goal``;
    ``no_path`` says the last call found no route there, ``subgoal`` is the goal it drove to, ``path`` the
    path it follows, ``stats`` its counters (plans, no_path, escapes, replans_map)."""

    no_path: bool
    subgoal: np.ndarray | None
    path: Path | None
    stats: dict[str, int]

    def set_moves(self, forward_m: float, turn_deg: float) -> None: ...

    def act(self, ctx: StepContext, goal: np.ndarray, tolerance: float) -> int | None: ...
