"""The result type shared by every planner, and the one way planners say why they found no path.

A planner answers ``plan(grid, start, goal) -> Path | None``; when the answer is ``None`` the reason is
kept on ``planner.last_failure`` (a :class:`NoPath`), and ``plan_or_raise`` raises :class:`NoPathError`
with the same reason instead. Both front ends run the same code: a planner implements ``_plan`` and raises
``NoPathError``, :class:`PathPlanner` turns that into ``None`` + ``last_failure`` for callers (an agent's
control loop) that branch on the result rather than catch.
"""

from __future__ import annotations

import abc
import enum
from dataclasses import dataclass, field

import numpy as np

from mjhot.grid import OccupancyGrid


class PlanFailure(enum.StrEnum):
    """Why no path came back. String-valued so it logs and serialises as itself."""

    START_OUT_OF_BOUNDS = "start_out_of_bounds"
    GOAL_OUT_OF_BOUNDS = "goal_out_of_bounds"
    START_IN_OBSTACLE = "start_in_obstacle"
    START_IN_UNKNOWN = "start_in_unknown"
    GOAL_IN_OBSTACLE = "goal_in_obstacle"
    GOAL_IN_UNKNOWN = "goal_in_unknown"
    GOAL_IN_OTHER_COMPONENT = "goal_in_other_component"
    NO_SOLUTION = "no_solution"  # search finished or its time budget ran out without a path


@dataclass(frozen=True)
class NoPath:
    """A failed query: the machine-readable ``reason`` and a message naming the offending point."""

    reason: PlanFailure
    message: str

    def __str__(self) -> str:
        return f"{self.reason.value}: {self.message}"


class NoPathError(RuntimeError):
    """Raised by ``plan_or_raise`` (and internally by planners) when there is no path."""

    def __init__(self, reason: PlanFailure, message: str) -> None:
        super().__init__(f"{reason.value}: {message}")
        self.reason = reason
        self.message = message

    @property
    def no_path(self) -> NoPath:
        return NoPath(self.reason, self.message)


@dataclass
class Path:
    """A collision-free polyline in world coordinates, start first.

    ``points`` is ``(N, 2)`` world ``(x, y)``, N >= 1 (a start already at the goal gives one point).
    ``planner`` names what produced it (e.g. ``"astar"``, ``"ompl:rrt_connect"``,
    ``"astar(fallback from ompl:rrt_connect)"``). ``start_snapped`` / ``goal_snapped`` say whether the
    endpoint was moved off an inflated (robot-radius) cell to the nearest traversable one, in which case
    ``points[0]`` / ``points[-1]`` differ from the requested point by up to the planner's snap radius.
    """

    points: np.ndarray
    planner: str
    start_snapped: bool = False
    goal_snapped: bool = False
    info: dict[str, float] = field(default_factory=dict)

    def __post_init__(self) -> None:
        pts = np.asarray(self.points, dtype=np.float64)
        if pts.ndim != 2 or pts.shape[1] != 2 or pts.shape[0] == 0:
            raise ValueError(f"Path points must be an (N, 2) array with N >= 1, got shape {pts.shape}")
        self.points = pts

    def __len__(self) -> int:
        return int(self.points.shape[0])

    @property
    def start(self) -> np.ndarray:
        return self.points[0]

    @property
    def goal(self) -> np.ndarray:
        return self.points[-1]

    @property
    def segment_lengths(self) -> np.ndarray:
        return np.linalg.norm(np.diff(self.points, axis=0), axis=1)

    @property
    def length(self) -> float:
        """Euclidean length in metres."""
        return float(self.segment_lengths.sum())

    def cumulative(self) -> np.ndarray:
        """Arc length at each vertex, starting at 0."""
        return np.concatenate([[0.0], np.cumsum(self.segment_lengths)])

    def point_at(self, s: float | np.ndarray) -> np.ndarray:
        """World point(s) at arc length ``s`` (clamped to the path), for a follower's look-ahead."""
        cum = self.cumulative()
        s_arr = np.clip(np.asarray(s, dtype=np.float64), 0.0, cum[-1])
        x = np.interp(s_arr, cum, self.points[:, 0])
        y = np.interp(s_arr, cum, self.points[:, 1])
        return np.stack([x, y], axis=-1)

    def resampled(self, step: float) -> np.ndarray:
        """Points every ``step`` metres along the path, both endpoints included."""
        if step <= 0:
            raise ValueError(f"step must be > 0, got {step}")
        total = self.length
        n = max(int(np.ceil(total / step)), 1)
        return self.point_at(np.linspace(0.0, total, n + 1))


class PathPlanner(abc.ABC):
    """Shared front end: ``plan`` returns ``None`` and records ``last_failure``; ``plan_or_raise`` raises.

    Subclasses implement ``_plan`` and raise :class:`NoPathError`. A planner keeps no state that could
    leak from one grid into a plan on another: anything cached is keyed on the grid's content.
    """

    name: str = "planner"

    def __init__(self) -> None:
        self.last_failure: NoPath | None = None

    def plan(
        self,
        grid: OccupancyGrid,
        start: tuple[float, float] | np.ndarray,
        goal: tuple[float, float] | np.ndarray,
    ) -> Path | None:
        """A path from world ``start`` to world ``goal`` on ``grid``, or ``None`` (see ``last_failure``)."""
        try:
            path = self.plan_or_raise(grid, start, goal)
        except NoPathError as err:
            self.last_failure = err.no_path
            return None
        return path

    def plan_or_raise(
        self,
        grid: OccupancyGrid,
        start: tuple[float, float] | np.ndarray,
        goal: tuple[float, float] | np.ndarray,
    ) -> Path:
        """Like :meth:`plan` but raises :class:`NoPathError` instead of returning ``None``."""
        self.last_failure = None
        try:
            return self._plan(grid, _as_xy(start, "start"), _as_xy(goal, "goal"))
        except NoPathError as err:
            self.last_failure = err.no_path
            raise

    @abc.abstractmethod
    def _plan(self, grid: OccupancyGrid, start: np.ndarray, goal: np.ndarray) -> Path: ...


def _as_xy(p: tuple[float, float] | np.ndarray, what: str) -> np.ndarray:
    xy = np.asarray(p, dtype=np.float64).reshape(-1)
    if xy.shape != (2,) or not np.all(np.isfinite(xy)):
        raise ValueError(f"{what} must be a finite world (x, y), got {p!r}")
    return xy
