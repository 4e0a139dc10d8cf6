"""`TopoGraph`: HTP's topological map (paper section 4.1, "Topological Graph Builder").

Nodes are robot positions at least ``l_th`` (2 m) apart: the robot is localised to its nearest node, and a
new node is added where it stands once it is farther than ``l_th`` from every node. Each node has ``D`` (12)
node-directions; the heading is binned to the nearest of them (bin ``j`` is centred on ``j * 360 / D``
degrees). Per node-direction the graph stores the encoder's feature of the last frame seen from there, a
closeness score for every object (K targets, container, goal) with the object position that view gave (when
the closeness source gives one), an exploration score, and whether frontiers have it as their parent (with
its representative frontier, set by `policies.htp.frontiers`). Edges join
consecutive nodes the robot moved between; every node keeps the step it was last visited.

Closeness updates write the current view's scores into the current node-direction: ``"overwrite"`` (the
paper: the latest view wins, which the paper's appendix A.4 names as a failure mode, a view without the
object erasing one with it) or ``"max"`` (the default: the best view is kept; a node-direction from which an
object was later picked, or from which the pick-drop module failed to reach it, is cleared explicitly).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from mjhot.geometry import wrap_angle

UPDATE_RULES = ("max", "overwrite")


def direction_bin(yaw: float, d: int = 12) -> int:
    """The node-direction nearest ``yaw`` (radians): bin ``j`` is centred on ``2 pi j / d``."""
    return int(round((yaw % (2 * math.pi)) / (2 * math.pi / d))) % d


def direction_angle(j: int, d: int = 12) -> float:
    """The centre angle (radians, in [-pi, pi)) of node-direction ``j``."""
    return wrap_angle(2 * math.pi * (j % d) / d)


@dataclass
class Localisation:
    """Where the robot is on the graph after an update."""

    node: int
    direction: int
    new_node: bool
    previous_node: int | None  # the node it was localised to before this update (None on the first)


@dataclass
class TopoGraph:
    num_objects: int  # K + 2: targets, container, goal
    feature_dim: int
    l_th: float = 2.0
    d: int = 12
    update_rule: str = "max"
    _xy: list[tuple[float, float]] = field(default_factory=list)
    _last_visit: list[int] = field(default_factory=list)
    edges: set[tuple[int, int]] = field(default_factory=set)
    features: np.ndarray = field(init=False)
    closeness: np.ndarray = field(init=False)
    sightings: np.ndarray = field(init=False)
    exploration: np.ndarray = field(init=False)
    frontier_mask: np.ndarray = field(init=False)
    representative: np.ndarray = field(init=False)
    current: Localisation | None = None

    def __post_init__(self) -> None:
        if self.update_rule not in UPDATE_RULES:
            raise ValueError(f"update_rule must be one of {UPDATE_RULES}, got {self.update_rule!r}")
        if self.d < 3:
            raise ValueError(f"need at least 3 node-directions, got {self.d}")
        if not self.l_th > 0:
            raise ValueError(f"l_th must be > 0 m, got {self.l_th}")
        self._allocate(0)

    def _allocate(self, n: int) -> None:
        self.features = np.zeros((n, self.d, self.feature_dim), dtype=np.float32)
        self.closeness = np.zeros((n, self.d, self.num_objects), dtype=np.float32)
        self.sightings = np.full((n, self.d, self.num_objects, 2), np.nan)
        self.exploration = np.full((n, self.d), -np.inf)
        self.frontier_mask = np.zeros((n, self.d), dtype=bool)
        self.representative = np.full((n, self.d, 2), np.nan)

    # -- views --------------------------------------------------------------------------------------
    @property
    def num_nodes(self) -> int:
        return len(self._xy)

    @property
    def node_xy(self) -> np.ndarray:
        """(N, 2) node positions."""
        return np.asarray(self._xy, dtype=np.float64).reshape(-1, 2)

    @property
    def last_visit(self) -> np.ndarray:
        return np.asarray(self._last_visit, dtype=np.int64)

    def nearest_node(self, xy: tuple[float, float] | np.ndarray) -> tuple[int, float]:
        """(index, distance) of the node nearest ``xy``; (-1, inf) on an empty graph."""
        if not self._xy:
            return -1, math.inf
        d = np.hypot(*(self.node_xy - np.asarray(xy, dtype=np.float64)[:2]).T)
        i = int(np.argmin(d))
        return i, float(d[i])

    def neighbours(self, i: int) -> list[int]:
        return sorted({b for a, b in self.edges if a == i} | {a for a, b in self.edges if b == i})

    # -- updates ------------------------------------------------------------------------------------
    def reset(self) -> None:
        self._xy.clear()
        self._last_visit.clear()
        self.edges.clear()
        self.current = None
        self._allocate(0)

    def _add_node(self, xy: tuple[float, float], t: int) -> int:
        self._xy.append((float(xy[0]), float(xy[1])))
        self._last_visit.append(t)
        grow = lambda a, fill: np.concatenate([a, np.full((1, *a.shape[1:]), fill, dtype=a.dtype)])  # noqa: E731
        self.features = grow(self.features, 0)
        self.closeness = grow(self.closeness, 0)
        self.sightings = grow(self.sightings, np.nan)
        self.exploration = grow(self.exploration, -np.inf)
        self.frontier_mask = grow(self.frontier_mask, False)
        self.representative = grow(self.representative, np.nan)
        return len(self._xy) - 1

    def localise(self, pose: np.ndarray | tuple[float, float, float], t: int) -> Localisation:
        """Map the robot to its node-direction, adding a node and an edge as the rules say."""
        x, y, yaw = (float(v) for v in pose[:3])
        previous = self.current.node if self.current is not None else None
        i, dist = self.nearest_node((x, y))
        new = i < 0 or dist > self.l_th
        if new:
            i = self._add_node((x, y), t)
        if previous is not None and previous != i:
            self.edges.add((min(previous, i), max(previous, i)))
        self._last_visit[i] = t
        self.current = Localisation(i, direction_bin(yaw, self.d), new, previous)
        return self.current

    def update(
        self,
        pose: np.ndarray | tuple[float, float, float],
        t: int,
        feature: np.ndarray | None = None,
        closeness: np.ndarray | None = None,
        positions: np.ndarray | None = None,
    ) -> Localisation:
        """Localise, then `store` this frame's feature and closeness scores at the current node-direction."""
        loc = self.localise(pose, t)
        self.store(loc, feature, closeness, positions)
        return loc

    def store(
        self,
        loc: Localisation,
        feature: np.ndarray | None = None,
        closeness: np.ndarray | None = None,
        positions: np.ndarray | None = None,
    ) -> None:
        """Write a frame's feature and closeness scores at ``loc``'s node-direction; ``positions``
        ((num_objects, 2), NaN where unknown) are where the view put each object, kept with the closeness
        score they came with."""
        i, j = loc.node, loc.direction
        if feature is not None:
            self.features[i, j] = feature
        if closeness is not None:
            c = np.asarray(closeness, dtype=np.float32)
            old = self.closeness[i, j]
            take = (c >= old) & (c > 0) if self.update_rule == "max" else np.ones_like(c, dtype=bool)
            self.closeness[i, j] = np.where(take, c, old)
            if positions is not None:
                self.sightings[i, j][take] = np.asarray(positions, dtype=np.float64)[take]
            if self.update_rule == "overwrite":
                self.sightings[i, j][c <= 0] = np.nan

    def sighting(self, obj: int, node: int, direction: int) -> np.ndarray | None:
        """Where the view stored at (node, direction) put object ``obj``, if it gave a position."""
        p = self.sightings[node, direction, obj]
        return None if np.isnan(p).any() else p.copy()

    def best_closeness(self, obj: int) -> tuple[int, int, float]:
        """(node, direction, score) of the highest closeness for object ``obj``; (-1, -1, 0) if none."""
        if self.num_nodes == 0:
            return -1, -1, 0.0
        flat = self.closeness[:, :, obj]
        k = int(np.argmax(flat))
        i, j = divmod(k, self.d)
        return i, j, float(flat[i, j])

    def seen_at(self, obj: int) -> tuple[np.ndarray | None, float]:
        """Where the graph places object ``obj`` and its best closeness: the sighting of its best view, else that
        view's node (None with no nodes)."""
        i, j, score = self.best_closeness(obj)
        if i < 0:
            return None, score
        seen = self.sightings[i, j, obj]
        return (seen if np.isfinite(seen).all() else self.node_xy[i]), score

    def forget(self, obj: int, node: int | None = None, direction: int | None = None) -> None:
        """Clear closeness for ``obj`` everywhere, at one node, or at one node-direction."""
        if node is None:
            self.closeness[:, :, obj] = 0.0
            self.sightings[:, :, obj] = np.nan
        elif direction is None:
            self.closeness[node, :, obj] = 0.0
            self.sightings[node, :, obj] = np.nan
        else:
            self.closeness[node, direction, obj] = 0.0
            self.sightings[node, direction, obj] = np.nan
