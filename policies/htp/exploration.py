"""Exploration: scorers F_E for node-directions and the weighted frontier exploration module (section 4.2).

A scorer gives every node-direction with a frontier an exploration score (-inf elsewhere);
`FrontierExplorer` sends the low-level controller to the representative frontier of the best one, re-chosen
every step. Scorers:

``NearestFrontierScorer`` (the paper's HTP-NearestFrontier: vanilla frontier exploration, the closest
    frontier first). The score is minus the path distance from the robot to the node-direction's
    representative frontier, through known free space the robot's body fits in (fast marching, on a field
    refreshed every ``field_every`` steps or when the robot has moved ``field_moved`` m; off the field the
    straight-line distance, times ``detour``). The node-direction chosen last keeps a ``commit`` m bonus, so
    two frontiers at about the same distance do not take turns.
``CNNScorer`` (the paper's HTP-CNN scorer, `policies.learned`, card docs/models/exploration.md): the
    exploration CNN scores the current frame's three sectors (-45..-15, -15..15, 15..45 degrees), written
    to the node-directions theta - 1, theta, theta + 1 of the current node. A node-direction keeps the
    score of the last frame that faced it (its centre sector); a side sector only fills a node-direction no
    frame has faced yet; one never in view scores 0. Without that precedence every TURN rewrote the scores
    of the two frontiers on either side, and the robot turned back and forth between them for the rest of
    the episode. The node-direction chosen last keeps a ``commit`` bonus (as the nearest scorer's), and a
    frontier's score loses ``distance_weight`` per metre of the nearest-frontier path distance to it. The
    paper picks the highest score alone; on val houses that sent the robot to far frontiers, and the weight
    was chosen there (experiments/tune_distance_weight.py).
``OracleScorer`` (an upper bound, privileged): the nearest-frontier distance plus the true geodesic distance
    from the frontier to the nearest object still to be found.
``RegionPriorScorer`` (a probe, off in every preset): the nearest frontier within the region the datasets
    place the objects in, around the discovered goal or else the start.
``TaskPriorScorer`` (``task_prior``): the region prior with the level's radii from the environment, kept to
    hard (the nearest frontier within the goal range of the start, then of the goal once it is found): the
    non-learned reference for learned exploration.
``RandomScorer`` (appendix A.1's random exploration scores): uniform random scores per node-direction,
    drawn afresh every step by default (``redraw_every=0``: once per episode).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np
import skfmm

from mjhot.geodesic import GeodesicCache
from mjhot.geometry import bearing
from mjhot.robot import RADIUS
from policies.htp.frontiers import FrontierTracker
from policies.htp.modules import TURN_LEFT, TURN_RIGHT, Module, StepContext
from policies.learned.infer import FrameModel
from policies.learned.potential import OBJECT_SCALE_M, SIZE, Frame, map_input
from policies.privileged import GroundTruthHouse

if TYPE_CHECKING:
    from mjhot.agents import EnvInfo


class NearestFrontierScorer(Module):
    name = "nearest_frontier"

    def __init__(
        self,
        field_every: int = 5,
        field_moved: float = 0.75,
        coarse: int = 3,
        detour: float = 1.5,
        commit: float = 1.0,
        seed: int = 0,
    ) -> None:
        super().__init__(seed)
        self.field_every = int(field_every)
        self.field_moved = float(field_moved)
        self.coarse = int(coarse)
        self.detour = float(detour)
        self.commit = float(commit)
        self.reset()

    def reset(self) -> None:
        self._field: np.ndarray | None = None
        self._field_box: tuple[int, int, int, int] = (0, 0, 0, 0)
        self._field_xy = np.zeros(2)
        self._field_t = -(10**9)
        self._last_choice: np.ndarray | None = None

    def _refresh_field(self, ctx: StepContext) -> None:
        """Path distances from the robot through known-free cells at least a body radius from obstacles,
        on cells ``coarse`` times the map's (a coarse cell is open if any of its fine cells is)."""
        m = ctx.map
        box = m.box_around(np.array([ctx.pose[:2]]), 0.5)
        view = m.window(box)
        standable = m.layers(RADIUS)[1][box[0] : box[2], box[1] : box[3]]  # standable_cells(view, RADIUS)
        c = self.coarse
        h, w = standable.shape
        hc, wc = -(-h // c), -(-w // c)
        pad = np.zeros((hc * c, wc * c), dtype=bool)
        pad[:h, :w] = standable
        open_ = pad.reshape(hc, c, wc, c).any(axis=(1, 3))
        r, col = (int(v) for v in view.world_to_cell(ctx.pose[:2]) // c)
        self._field_box, self._field_xy, self._field_t = box, ctx.pose[:2].copy(), ctx.t
        self._field = None
        if not (0 <= r < hc and 0 <= col < wc):
            return
        open_[r, col] = True  # the robot may stand inside the inflated margin of a wall
        phi = np.ones(open_.shape)
        phi[r, col] = -1.0
        try:
            dist = skfmm.distance(np.ma.MaskedArray(phi, ~open_), dx=view.resolution * c)
        except ValueError:  # fast marching finds no zero contour (a degenerate window)
            return
        self._field = np.ma.filled(dist, np.inf).astype(np.float64) + 0.5 * view.resolution * c

    def distance(self, ctx: StepContext, xy: np.ndarray) -> float:
        """Path distance from the robot to ``xy`` (see the class docstring)."""
        straight = float(np.hypot(*(xy - ctx.pose[:2])))
        if self._field is None:
            return straight * self.detour
        r0, c0 = self._field_box[0], self._field_box[1]
        rc = ctx.map.require().world_to_cell(xy) - np.array([r0, c0])
        r, c = int(rc[0]) // self.coarse, int(rc[1]) // self.coarse
        if not (0 <= r < self._field.shape[0] and 0 <= c < self._field.shape[1]) or not np.isfinite(self._field[r, c]):
            return straight * self.detour
        return float(self._field[r, c]) + float(np.hypot(*(ctx.pose[:2] - self._field_xy)))

    def scores(self, ctx: StepContext) -> np.ndarray:
        g = ctx.graph
        out = np.full((g.num_nodes, g.d), -np.inf)
        idx = np.argwhere(g.frontier_mask)
        if idx.size == 0:
            return out
        moved = float(np.hypot(*(ctx.pose[:2] - self._field_xy)))
        if ctx.t - self._field_t >= self.field_every or moved > self.field_moved or self._field is None:
            self._refresh_field(ctx)
        for i, j in idx:
            p = g.representative[i, j]
            d = self.distance(ctx, p)
            if self._last_choice is not None and float(np.hypot(*(p - self._last_choice))) < 0.75:
                d -= self.commit
            out[i, j] = -d
        i, j = np.unravel_index(int(np.argmax(out)), out.shape)
        self._last_choice = g.representative[i, j].copy()
        return out


class DistanceWeightedScorer(Module):
    """The base of the learned scorers: a frontier's learned score may lose ``distance_weight`` (score units
    per metre, >= 0) of the nearest-frontier path distance to it. It holds that inner
    `NearestFrontierScorer` and passes it the episode's reset and the seed."""

    def __init__(self, distance_weight: float, seed: int = 0) -> None:
        super().__init__(seed)
        if not distance_weight >= 0:
            raise ValueError(f"distance_weight is a {self.name} score per metre, >= 0; got {distance_weight}")
        self.distance_weight = float(distance_weight)
        self.nearest = NearestFrontierScorer(seed=seed)

    def reset(self) -> None:
        self.nearest.reset()

    def seed(self, seed: int) -> None:
        super().seed(seed)
        self.nearest.seed(seed)


class CNNScorer(DistanceWeightedScorer):
    name = "cnn"

    def __init__(
        self, checkpoint: str | None = None, distance_weight: float = 0.2, commit: float = 0.05, seed: int = 0
    ) -> None:
        super().__init__(distance_weight, seed)
        self.net = FrameModel("exploration", checkpoint)
        self.commit = float(commit)
        self.reset()

    def reset(self) -> None:
        super().reset()
        self._scores: dict[tuple[int, int], float] = {}
        self._faced: set[tuple[int, int]] = set()  # node-directions scored by a frame facing them
        self._last_choice: tuple[int, int] | None = None

    def scores(self, ctx: StepContext) -> np.ndarray:
        g = ctx.graph
        node, theta = ctx.loc.node, ctx.loc.direction
        for offset, value in zip((-1, 0, 1), self.net(ctx.rgb, ctx.depth), strict=True):
            key = (node, (theta + offset) % g.d)
            if offset == 0:
                self._faced.add(key)
            elif key in self._faced:
                continue
            self._scores[key] = float(value)
        near = self.nearest.scores(ctx)  # minus the path distance where a frontier is, -inf elsewhere
        out = np.full((g.num_nodes, g.d), -np.inf)
        for i, j in np.argwhere(g.frontier_mask):
            key = (int(i), int(j))
            out[i, j] = self._scores.get(key, 0.0) + self.distance_weight * near[i, j]
            if key == self._last_choice:
                out[i, j] += self.commit
        if np.isfinite(out).any():
            i, j = np.unravel_index(int(np.argmax(out)), out.shape)
            self._last_choice = (int(i), int(j))
        return out


class GCNScorer(DistanceWeightedScorer):
    """HTP-GCN's scorer: Q-values of every node-direction from the graph as a whole
    (`policies.learned.networks.gcn.GCNQNet`, checkpoint ``gcn``; node features F_A's latents, so the encoder must be
    the auto-encoder), -inf where no frontier is. ``epsilon``: the probability per step of uniform random
    scores instead (the Q-learning trainer's exploration; 0 when evaluating). The node-direction chosen last
    keeps a ``commit`` bonus, as the other scorers' do, and a node-direction's Q-value loses ``distance_weight``
    per metre of the nearest-frontier path distance to its representative frontier, as HTP-CNN's score does
    (chosen on val houses, experiments/tune_distance_weight.py; the Q-learning trainer acts and measures with 0,
    the Q-values alone). ``net`` gives the network itself (the trainer's). ``hold`` > 0 keeps each choice,
    epsilon's random one or the greedy one, for ``hold`` calls while its frontier lasts, and draws epsilon
    only when it chooses afresh (``decided``): the Q-learning trainer's decisions with ``--held-decisions``,
    so the node-direction a transition records is the one HTP followed until the next decision. 0 (the
    default, and how HTP-GCN runs): a fresh choice every call."""

    name = "gcn"
    reads_features = True  # the agent encodes frames (F_A) only for a scorer that reads the node features

    def __init__(
        self,
        checkpoint: str | None = None,
        net=None,
        epsilon: float = 0.0,
        commit: float = 0.05,
        distance_weight: float = 0.0,
        hold: int = 0,
        seed: int = 0,
    ) -> None:
        super().__init__(distance_weight, seed)
        if not (isinstance(hold, int) and hold >= 0):
            raise ValueError(f"hold is a number of scorer calls to keep a choice for, >= 0; got {hold!r}")
        self.hold = hold
        if net is None:
            import torch

            from policies.learned.store import load

            torch.set_num_threads(1)
            net, self.card = load("gcn", checkpoint)
        self.net = net
        if not 0.0 <= epsilon <= 1.0:
            raise ValueError(f"epsilon must be a probability, got {epsilon}")
        self.epsilon = float(epsilon)
        self.commit = float(commit)
        self.reset()

    def reset(self) -> None:
        super().reset()
        self.last_choice: tuple[int, int] | None = None
        self.explored = False  # whether the last choice was epsilon's random one
        self.decided = False  # whether the last call chose afresh (always, unless ``hold``)
        self._held = 0  # calls the last choice has been kept for

    def scores(self, ctx: StepContext) -> np.ndarray:
        g = ctx.graph
        out = np.full((g.num_nodes, g.d), -np.inf)
        self.decided = False
        if not g.frontier_mask.any():
            return out
        c = self.last_choice
        if self.hold and self._held < self.hold and c is not None and c[0] < g.num_nodes and g.frontier_mask[c]:
            self._held += 1  # kept: every other frontier scores 0 (none was scored this call), below it
            out[g.frontier_mask] = 0.0
            out[c] = 1.0
            return out
        self.decided, self._held = True, 1
        if g.feature_dim != self.net.feature_dim or g.d != self.net.directions:
            raise ValueError(
                f"the GCN scorer was trained on {self.net.directions} node-directions of {self.net.feature_dim}-d "
                f"features; this graph has {g.d} of {g.feature_dim}-d: use encoder='autoencoder' and the "
                "directions it was trained with"
            )
        self.explored = bool(self.epsilon) and bool(self.rng.random() < self.epsilon)
        q = self.rng.random(out.shape) if self.explored else self.net.q_values(g, ctx.t, ctx.max_steps, ctx.pose)
        out[g.frontier_mask] = q[g.frontier_mask]
        if self.distance_weight and not self.explored:
            out[g.frontier_mask] += self.distance_weight * self.nearest.scores(ctx)[g.frontier_mask]
        if self.last_choice is not None and self.last_choice[0] < g.num_nodes and np.isfinite(out[self.last_choice]):
            out[self.last_choice] += self.commit
        i, j = np.unravel_index(int(np.argmax(out)), out.shape)
        self.last_choice = (int(i), int(j))
        return out


class PotentialScorer(DistanceWeightedScorer):
    """The potential scorer (``potential``; `policies.learned.potential`, card docs/models/potential.md): the
    potential network reads what the agent knows as egocentric map channels (its map and frontiers, its
    position, the start, where the goal and the objects still to be moved were seen, the share of the sought
    objects never seen, the level's goal range from the environment) and predicts an object and an area
    potential at every cell. A frontier's score is ``object_weight`` times the object potential at its
    representative frontier (the best of the 3 x 3 cells around it) plus ``area_weight`` times the area
    potential, less ``distance_weight`` per metre of the nearest-frontier path distance; the choice last made
    keeps a ``commit`` bonus. The object potential falls by 1 / `OBJECT_SCALE_M` a metre from the nearest object
    still sought, so the default distance weight, the same per metre, makes the score the estimated path to it
    through the frontier (the agent's way there and the frontier's on), as PONI's frontier choice. The network
    runs every ``every`` steps (its maps change slowly), and on a step whose frontiers changed. Trained on
    exploration simulated on maps alone (`mjhot train potential`)."""

    name = "potential"
    reads_knowledge = True

    def __init__(
        self,
        checkpoint: str | None = None,
        object_weight: float = 1.0,
        area_weight: float = 0.25,
        distance_weight: float = 1.0 / OBJECT_SCALE_M,
        commit: float = 0.05,
        every: int = 5,
        seed: int = 0,
    ) -> None:
        super().__init__(distance_weight, seed)
        import torch

        from policies.learned.store import load

        torch.set_num_threads(1)
        self.net, self.card = load("potential", checkpoint)
        self._torch = torch
        if not (object_weight >= 0 and area_weight >= 0 and commit >= 0 and every >= 1):
            raise ValueError(
                "object_weight, area_weight and commit must be >= 0 and every >= 1; "
                f"got {object_weight}, {area_weight}, {commit}, {every}"
            )
        self.object_weight, self.area_weight = float(object_weight), float(area_weight)
        self.commit, self.every = float(commit), int(every)
        self._goal_range: float | None = None
        self.reset()

    def configure(self, info: EnvInfo) -> None:
        if info.goal_range is None:
            raise ValueError(
                "the potential scorer reads the level's goal range (EnvInfo.goal_range), and this environment "
                "gives none: its episodes mix levels, or it is not a Long-HOT task; choose another scorer"
            )
        self._goal_range = float(info.goal_range[1])

    def reset(self) -> None:
        super().reset()
        self._start: Frame | None = None  # the episode's first pose: the crop's frame, as the simulator's
        self._pred: np.ndarray | None = None
        self._sampler = None
        self._at = -(10**9)
        self._frontiers: int = -1
        self._last_choice: np.ndarray | None = None

    def _sought(self, ctx: StepContext) -> tuple[np.ndarray | None, np.ndarray, float]:
        """The objects still to be found or moved, as the agent knows them: where the goal was seen, where the
        seen ones (not the goal) were, and the share of them never seen."""
        k, g = ctx.k, ctx.graph
        held = np.asarray(ctx.hand[: k + 1]) > 0.5
        delivered = np.asarray(ctx.delivered) > 0.5
        sought = np.concatenate([~held[:k] & ~delivered, [not held[k] and not delivered.all()], [True]])
        known = np.asarray(ctx.known if ctx.known is not None else np.zeros(k + 2), dtype=bool)

        def where(obj: int) -> np.ndarray | None:
            xy, score = g.seen_at(obj)
            return xy if score > 0 else None

        goal = where(k + 1) if known[k + 1] else None
        seen = [where(o) for o in np.flatnonzero(sought[: k + 1] & known[: k + 1])]
        seen_xy = np.array([p for p in seen if p is not None], dtype=np.float64).reshape(-1, 2)
        share = float((sought & ~known).sum()) / max(int(sought.sum()), 1)
        return goal, seen_xy, share

    def _predict(self, ctx: StepContext) -> None:
        assert self._start is not None and self._goal_range is not None
        m = ctx.map
        box = m.box_around(np.array([ctx.pose[:2]]), 1.0)
        frontier = m.layers(RADIUS)[0][box[0] : box[2], box[1] : box[3]]
        goal, seen_xy, share = self._sought(ctx)
        start = np.array([self._start.x, self._start.y])
        x, self._sampler = map_input(
            m.window(box), frontier, ctx.pose[:2], start, goal, seen_xy, share, self._goal_range, self._start
        )
        with self._torch.no_grad():
            self._pred = self.net(self._torch.as_tensor(x[None])).numpy()[0]
        self._at = ctx.t

    def scores(self, ctx: StepContext) -> np.ndarray:
        if self._goal_range is None:
            raise ValueError("the potential scorer takes the level's goal range from the environment: configure it")
        g = ctx.graph
        out = np.full((g.num_nodes, g.d), -np.inf)
        idx = np.argwhere(g.frontier_mask)
        if self._start is None:
            self._start = Frame(float(ctx.pose[0]), float(ctx.pose[1]), float(ctx.pose[2]))
        if idx.size == 0:
            return out
        if ctx.t - self._at >= self.every or len(idx) != self._frontiers or self._pred is None:
            self._predict(ctx)
            self._frontiers = len(idx)
        assert self._pred is not None and self._sampler is not None
        near = self.nearest.scores(ctx)
        reps = g.representative[idx[:, 0], idx[:, 1]]
        cells = self._sampler.cell_of(self._start.from_world(reps))
        pad = np.pad(self._pred, ((0, 0), (1, 1), (1, 1)))
        for (i, j), (r, c), rep in zip(idx, cells, reps, strict=True):
            if 0 <= r < SIZE and 0 <= c < SIZE:
                obj, area = pad[:, r : r + 3, c : c + 3].reshape(2, -1).max(axis=1)
            else:
                obj, area = 0.0, 0.0  # beyond the crop: nothing known of it
            score = self.object_weight * float(obj) + self.area_weight * float(area) + self.distance_weight * near[i, j]
            if self._last_choice is not None and float(np.hypot(*(rep - self._last_choice))) < 0.75:
                score += self.commit
            out[i, j] = score
        i, j = np.unravel_index(int(np.argmax(out)), out.shape)
        self._last_choice = g.representative[i, j].copy()
        return out


class _OnNearestFrontier(Module):
    """A scorer that adjusts the nearest frontier's scores: it owns one, resets and seeds it with itself."""

    def __init__(self, seed: int = 0) -> None:
        super().__init__(seed)
        self.nearest = NearestFrontierScorer(seed=seed)

    def reset(self) -> None:
        self.nearest.reset()

    def seed(self, seed: int) -> None:
        super().seed(seed)
        self.nearest.seed(seed)


class OracleScorer(_OnNearestFrontier):
    """An upper bound for the scorer slot, not an agent of the benchmark: it reads the privileged
    observations (``requires_privileged``: the true pose and the objects' states) and the house's
    ground-truth grid, and scores a node-direction by minus the length of the way through its frontier to
    the nearest object HTP still has to find: the nearest-frontier path distance to the representative
    frontier plus the geodesic distance, on the true grid, from there to that object. Sought are the targets
    and the container still on the floor and the goal, each while the memory does not count it as discovered
    (``reads_knowledge``); with none sought it scores as the nearest frontier. What a learned scorer could
    gain over the nearest frontier, at most, with the rest of HTP as it is."""

    name = "oracle"
    requires_privileged = True
    reads_knowledge = True

    def __init__(self, seed: int = 0) -> None:
        super().__init__(seed)
        self._ground_truth = GroundTruthHouse("the oracle scorer", "mjhot evaluate (HTP asks for it)")
        self._geodesics = None
        self._info: EnvInfo | None = None

    def configure(self, info: EnvInfo) -> None:
        self._info = info

    def scores(self, ctx: StepContext) -> np.ndarray:
        near = self.nearest.scores(ctx)  # minus the path distance where a frontier is, -inf elsewhere
        if ctx.privileged is None or ctx.known is None:
            raise ValueError("the oracle scorer needs the privileged observations: run it inside HTPAgent")
        house = self._ground_truth(self._info, ctx.privileged)
        if self._geodesics is None or self._geodesics.grid is not house.grid:
            self._geodesics = GeodesicCache(house.grid, house.reachable)
        objects = np.asarray(ctx.privileged["privileged/objects"], dtype=np.float64)  # (K+2, 3): x, y, where
        on_floor = objects[:, 2] == 0.0  # the goal's row is always 0 ("floor")
        sought = np.flatnonzero(on_floor & ~np.asarray(ctx.known, dtype=bool))
        idx = np.argwhere(np.isfinite(near))
        if sought.size == 0 or idx.size == 0:
            return near
        # The agent's map is in its odometry frame: the true pose maps it onto the house's at this step.
        true = np.asarray(ctx.privileged["privileged/pose"], dtype=np.float64)
        turn = true[2] - ctx.pose[2]
        rot = np.array([[math.cos(turn), -math.sin(turn)], [math.sin(turn), math.cos(turn)]])
        fields = [self._geodesics.field(tuple(objects[o, :2])) for o in sought]
        out = np.full_like(near, -np.inf)
        for i, j in idx:
            xy = rot @ (ctx.graph.representative[i, j] - ctx.pose[:2]) + true[:2]
            beyond = min(f.at_nearest(tuple(xy), search_m=0.5) for f in fields)
            if not np.isfinite(beyond):  # a frontier off the reachable grid: the straight line to the nearest
                beyond = float(np.min(np.hypot(*(objects[sought, :2] - xy).T)))
            out[i, j] = near[i, j] - beyond
        return out


class RegionPriorScorer(_OnNearestFrontier):
    """The nearest frontier inside the region the episode's objects can lie in, as the dataset samples them:
    every object, the container and the start lie within ``reach_m`` (geodesic) of the goal, so with the
    goal discovered (``reads_knowledge``; where its best view was) a frontier loses ``weight`` per metre
    it lies beyond ``reach_m`` of it, and before that per metre beyond ``start_reach_m`` (default 2
    ``reach_m``) of the start. No privileged input: the prior a scorer trained on the benchmark's episodes
    could learn."""

    name = "region_prior"
    reads_knowledge = True

    def __init__(
        self, reach_m: float = 15.0, weight: float = 10.0, start_reach_m: float | None = None, seed: int = 0
    ) -> None:
        super().__init__(seed)
        self.weight = float(weight)
        self.set_reach(reach_m, start_reach_m)
        if not weight >= 0:
            raise ValueError(f"weight must be >= 0 (score per metre beyond the region); got {weight}")
        self._start: np.ndarray | None = None

    def set_reach(self, reach_m: float, start_reach_m: float | None = None) -> None:
        """The region's radii in metres: ``reach_m`` around the goal, ``start_reach_m`` around the start."""
        start_reach_m = 2.0 * reach_m if start_reach_m is None else start_reach_m
        if not (reach_m > 0 and start_reach_m > 0):
            raise ValueError(f"reach_m and start_reach_m must be > 0 (metres); got {reach_m}, {start_reach_m}")
        self.reach_m, self.start_reach_m = float(reach_m), float(start_reach_m)

    def reset(self) -> None:
        super().reset()
        self._start = None

    def region(self, ctx: StepContext) -> tuple[np.ndarray, float]:
        """The centre and radius of the region the sought objects lie in, as far as the agent knows."""
        if self._start is None:
            self._start = ctx.pose[:2].copy()
        g = ctx.graph
        if ctx.known is not None and ctx.known[ctx.goal]:
            seen, _ = g.seen_at(ctx.goal)
            if seen is not None:
                return seen, self.reach_m
        return self._start, self.start_reach_m

    def scores(self, ctx: StepContext) -> np.ndarray:
        anchor, limit = self.region(ctx)
        near = self.nearest.scores(ctx)
        g = ctx.graph
        idx = np.argwhere(np.isfinite(near))
        if idx.size == 0:
            return near
        far = np.hypot(*(g.representative[idx[:, 0], idx[:, 1]] - anchor).T) - limit
        out = near.copy()
        out[idx[:, 0], idx[:, 1]] -= self.weight * np.maximum(far, 0.0)
        return out


class TaskPriorScorer(RegionPriorScorer):
    """The task's own geometry as a rule: the nearest frontier within the level's goal range (its upper
    bound, `EnvInfo.goal_range`: 15 m on default, 20 m hard, 30 m harder) of the start until the goal is
    discovered, then of the goal. A frontier outside loses ``weight`` per metre beyond (default 1,000: the
    region first, the nearest frontier outside it only when none is left inside). Every object and the
    container lie within the goal range of the goal, and so does the start; the straight-line distance the
    rule measures is never longer than that geodesic one, so the region holds them all. No privileged input:
    the reference a learned exploration scorer must beat."""

    name = "task_prior"

    def __init__(self, weight: float = 1000.0, seed: int = 0) -> None:
        super().__init__(reach_m=15.0, weight=weight, start_reach_m=15.0, seed=seed)
        self._configured = False

    def configure(self, info: EnvInfo) -> None:
        if info.goal_range is None:
            raise ValueError(
                "the task_prior scorer needs the level's goal range (EnvInfo.goal_range), and this environment "
                "does not give one: its episodes mix levels, or it is not a Long-HOT task; choose another scorer"
            )
        reach = float(info.goal_range[1])
        self.set_reach(reach, reach)
        self._configured = True

    def scores(self, ctx: StepContext) -> np.ndarray:
        if not self._configured:
            raise ValueError("the task_prior scorer takes its radii from the environment: configure it with EnvInfo")
        return super().scores(ctx)


class RandomScorer(Module):
    """Uniform random scores for the node-directions with a frontier, drawn afresh every ``redraw_every``
    steps (default 1: every step, as the ablation replaces a predictor that is re-run every step, the GCN
    the paper ablates; 0: once per node-direction for the whole episode)."""

    name = "random"

    def __init__(self, redraw_every: int = 1, seed: int = 0) -> None:
        super().__init__(seed)
        if redraw_every < 0:
            raise ValueError(f"redraw_every must be >= 0, got {redraw_every}")
        self.redraw_every = int(redraw_every)
        self.reset()

    def reset(self) -> None:
        self._drawn: dict[tuple[int, int], float] = {}
        self._drawn_t = 0

    def scores(self, ctx: StepContext) -> np.ndarray:
        g = ctx.graph
        if self.redraw_every and ctx.t - self._drawn_t >= self.redraw_every:
            self._drawn.clear()
            self._drawn_t = ctx.t
        out = np.full((g.num_nodes, g.d), -np.inf)
        for i, j in np.argwhere(g.frontier_mask):
            key = (int(i), int(j))
            if key not in self._drawn:
                self._drawn[key] = float(self.rng.random())
            out[i, j] = self._drawn[key]
        return out


class FrontierExplorer:
    """The Explore sub-task: go to the representative frontier of the best-scoring node-direction.

    A goal is banned (never chosen again this episode) when the planner finds no route to it, when the robot
    reaches it and it is still a frontier (it cannot be seen into from there), or when ``patience`` steps pass
    without getting ``progress`` m closer. With no frontier left, the robot revisits the node it saw longest
    ago and looks around there (objects may have been missed), and the bans are lifted.
    """

    def __init__(self, arrive: float = 0.4, patience: int = 40, progress: float = 0.5) -> None:
        self.arrive = float(arrive)
        self.patience = int(patience)
        self.progress = float(progress)
        self.reset()

    def reset(self) -> None:
        self.goal: np.ndarray | None = None
        self._best_d = math.inf
        self._since_progress = 0
        self._scan = 0
        self._revisit: int | None = None

    def act(self, ctx: StepContext, scores: np.ndarray, tracker: FrontierTracker) -> int:
        """One step of exploration; banned goals go to ``tracker``'s blacklist."""
        assert ctx.controller is not None
        g = ctx.graph
        if self._scan > 0:
            self._scan -= 1
            return TURN_LEFT
        if scores.shape == g.frontier_mask.shape:  # a scorer may only rank node-directions with a frontier
            scores = np.where(g.frontier_mask, scores, -np.inf)
        if not (scores.size and np.isfinite(scores).any()):
            return self._revisit_old(ctx, tracker)
        self._revisit = None
        i, j = np.unravel_index(int(np.argmax(scores)), scores.shape)
        goal = g.representative[i, j].copy()
        if self.goal is None or float(np.hypot(*(goal - self.goal))) > 0.75:
            self._best_d, self._since_progress = math.inf, 0
        self.goal = goal
        d = float(np.hypot(*(goal - ctx.pose[:2])))
        if d < self._best_d - self.progress:
            self._best_d, self._since_progress = d, 0
        else:
            self._since_progress += 1
        action = ctx.controller.act(ctx, goal, self.arrive)
        if action is None or ctx.controller.no_path or self._since_progress > self.patience:
            tracker.ban(goal)
            self.goal = None
            if action is None:  # arrived and it is still a frontier: turn to look at what it hides
                return TURN_LEFT if bearing(ctx.pose, goal) >= 0 else TURN_RIGHT
        return action if action is not None else TURN_LEFT

    def _revisit_old(self, ctx: StepContext, tracker: FrontierTracker) -> int:
        """No frontier left: lift the bans, go to the node visited longest ago and look around there."""
        assert ctx.controller is not None and ctx.graph.current is not None
        g = ctx.graph
        here = g.current.node
        self.goal = None
        tracker.blacklist.clear()
        if g.num_nodes <= 1:
            self._scan = ctx.full_turn - 1  # a look around
            return TURN_LEFT
        if self._revisit == here:  # arrived (localised there): look around, then pick the next one
            self._revisit = None
            self._scan = ctx.full_turn - 1  # a look around
            return TURN_LEFT
        if self._revisit is None:
            self._revisit = next(int(n) for n in np.argsort(g.last_visit) if int(n) != here)
        action = ctx.controller.act(ctx, g.node_xy[self._revisit], 0.5)
        if action is None or ctx.controller.no_path:
            self._revisit = None
            self._scan = ctx.full_turn - 1  # a look around
            return TURN_LEFT
        return action
