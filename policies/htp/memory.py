"""Object memory: what HTP keeps of the objects it has seen, and what the rest of the agent asks of it.

``GraphMemory`` (the default, HTP as the paper builds it) stores each view's closeness scores, and where
the view put each object, at the current node-direction of the topological graph; an object counts as
discovered once some node-direction scores it above the discovery threshold, at the distance of that
node; the pick-drop module drives back to the best stored view before object navigation takes over.
When a pick/drop fails from a stored view, that view is cleared; with ``retry_after`` > 0 the failed
object's views from that node are also ignored for the next ``retry_after`` steps. A learned closeness
(HTP-CNN) scores objects that the object navigation then cannot find; from the same place it scored them
again at once, and the agent alternated between two such phantoms at one node for the rest of the episode.
The colour module's sightings are real objects, so HTP-NearestFrontier keeps the default 0 (off).

``ViewMemory`` is the appendix A.1 ablation "HTP w/o graph": nothing is stored, only what is in view now
counts, and the pick-drop module hands control straight to object navigation. Since an object out of view
is forgotten at once, a running pick/drop sub-task is kept until the module itself gives up (unless the
hands changed what is possible), and after it gives up the agent explores rather than decide again on
the same view.

The graph itself (nodes, edges, node-direction features, frontiers) is built either way: exploration uses
it. The memory decides only what the closeness scores do.
"""

from __future__ import annotations

import numpy as np

from policies.htp.fsm import Kind, SubTask
from policies.htp.modules import Module, StepContext
from policies.htp.perception import distance_of

# A target dropped away from the goal lies next to the robot: remembered at the node as if seen from 1 m.
DROPPED_CLOSENESS = 0.8


class GraphMemory(Module):
    name = "graph"
    drives_to_views = True  # the pick-drop module first drives to the best stored view
    redecides_after_give_up = True  # a failed pick-drop cleared its view: decide again at once

    def __init__(self, retry_after: int = 0, seed: int = 0) -> None:
        super().__init__(seed)
        if retry_after < 0:
            raise ValueError(f"retry_after must be >= 0 steps, got {retry_after}")
        self.retry_after = int(retry_after)
        self.reset()

    def reset(self) -> None:
        self._ignored_until: dict[tuple[int, int], int] = {}  # (object, node) -> first step views count again

    def store(self, ctx: StepContext, closeness: np.ndarray, positions: np.ndarray | None) -> None:
        node = ctx.loc.node
        ignored = [obj for (obj, i), until in self._ignored_until.items() if i == node and ctx.t < until]
        if ignored:
            closeness = closeness.copy()  # the current view itself still counts for PICKUP / DROP
            closeness[ignored] = 0.0
        ctx.graph.store(ctx.loc, closeness=closeness, positions=positions)

    def put_down(self, ctx: StepContext, obj: int) -> None:
        """``obj`` left the hand here without being delivered (a drop away from the goal)."""
        cell = ctx.graph.closeness[ctx.loc.node, :, obj]
        ctx.graph.closeness[ctx.loc.node, :, obj] = np.maximum(cell, DROPPED_CLOSENESS)

    def discovered(self, ctx: StepContext, threshold: float) -> tuple[np.ndarray, np.ndarray]:
        """(K+2 bools: discovered; K+2 metres from the robot to the node of each one's best view, inf if not)."""
        g, n = ctx.graph, ctx.k + 2
        if not g.num_nodes:
            return np.zeros(n, dtype=bool), np.full(n, np.inf)
        known = g.closeness.reshape(-1, n).max(axis=0) > threshold
        distance = np.full(n, np.inf)
        for obj in np.flatnonzero(known):
            i, _, _ = g.best_closeness(int(obj))
            distance[obj] = float(np.hypot(*(g.node_xy[i] - ctx.pose[:2])))
        return known, distance

    def forget_view(self, ctx: StepContext, obj: int, node: tuple[int, int] | None) -> None:
        """The pick-drop module could not reach ``obj`` from the view stored at ``node``: clear it."""
        if node is not None:
            ctx.graph.forget(obj, *node)
            if self.retry_after:
                ctx.graph.forget(obj, node[0])
                self._ignored_until[(obj, node[0])] = ctx.t + self.retry_after

    def hold(self, choice: SubTask, current: SubTask | None, running: bool) -> SubTask:
        """The sub-task to run when the controller decides ``choice`` while ``current`` is ``running``."""
        return choice


class ViewMemory(Module):
    name = "view"
    drives_to_views = False
    redecides_after_give_up = False

    def store(self, ctx: StepContext, closeness: np.ndarray, positions: np.ndarray | None) -> None:
        return None

    def put_down(self, ctx: StepContext, obj: int) -> None:
        return None

    def discovered(self, ctx: StepContext, threshold: float) -> tuple[np.ndarray, np.ndarray]:
        known = ctx.closeness > threshold
        return known, np.where(known, distance_of(ctx.closeness), np.inf)

    def forget_view(self, ctx: StepContext, obj: int, node: tuple[int, int] | None) -> None:
        return None

    def hold(self, choice: SubTask, current: SubTask | None, running: bool) -> SubTask:
        if running and current is not None and choice.kind is Kind.EXPLORE and current.kind is not Kind.EXPLORE:
            return current
        return choice
