"""`HTPAgent`: the hierarchical transport policy assembled from modules (paper section 4, appendix B.3).

Per step: read the observations (RGB-D, odometry pose, hand and goal state; a privileged one only for a
module that declares ``requires_privileged``, the oracle scorer, which is an upper bound and no agent);
segment the props by colour; add the depth frame to the agent's map (prop pixels left out); localise on the
topological graph and store the encoder's feature and the closeness source's scores at the current
node-direction; recompute the frontiers and their parents, and the scorer's exploration scores; let the
high-level controller choose the sub-task, interrupting the running one if the choice changed; and run it:
Explore with `FrontierExplorer`, Pickup / Drop with `PickDrop` (which uses the object-navigation policy),
both driving the low-level controller.

Build it from keyword arguments (`HTPConfig` fields, what ``mjhot evaluate --agent-kwargs`` passes), from a
dict / JSON file (`from_config`), or from a preset name (``preset="no_graph"``). The default is
HTP-NearestFrontier with the non-learned modules. What the environment fixes -- the step limit the agent
plans its time with, the camera its map and perception are built for, the size of its moves, the hands'
capacity -- it takes from the environment's `EnvInfo` (``configure``), never from a constant of its own.
"""

from __future__ import annotations

import json
import time
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import dm_env
import numpy as np

from mjhot.agents import AgentBase, EnvInfo
from planners.egomap import EgoMap
from planners.navigation import BumpSensor
from policies.htp.config import (
    CLOSENESS,
    ENCODERS,
    MEMORY,
    OBJECT_NAV,
    PLANNERS,
    SCORERS,
    HTPConfig,
    build,
    spec_name,
)
from policies.htp.exploration import FrontierExplorer
from policies.htp.frontiers import FrontierTracker
from policies.htp.fsm import Kind, Knowledge, SubTask, decide
from policies.htp.graph import TopoGraph
from policies.htp.modules import ACTION_NAMES, DROP, FORWARD, PICKUP, TURN_LEFT, StepContext
from policies.htp.objectnav import RandomizedObjectNav
from policies.htp.perception import ColourSegmenter
from policies.htp.pickdrop import PickDrop
from policies.htp.render import render_frame


class HTPAgent(AgentBase):
    requires_privileged = False

    def __init__(
        self,
        config: HTPConfig | Mapping[str, Any] | str | Path | None = None,
        seed: int = 0,
        **overrides: Any,
    ) -> None:
        if isinstance(config, HTPConfig):
            cfg = config if not overrides else HTPConfig.from_dict({**config.to_dict(), **overrides})
        elif isinstance(config, str | Path):
            base = HTPConfig.load(config).to_dict() if str(config).endswith(".json") else {"preset": str(config)}
            cfg = HTPConfig.from_dict({**base, **overrides})
        else:
            cfg = HTPConfig.from_dict({**(config or {}), **overrides})
        self.config = cfg
        self.encoder = build(cfg.encoder, ENCODERS, "encoder", seed=seed)
        self.closeness_source = build(cfg.closeness, CLOSENESS, "closeness", seed=seed)
        self.scorer = build(cfg.scorer, SCORERS, "scorer", seed=seed)
        # The harness reads this on the instance: the privileged environment only for a scorer that needs it.
        self.requires_privileged = bool(getattr(self.scorer, "requires_privileged", False))
        self.controller = build(cfg.planner, PLANNERS, "planner", seed=seed)
        self.memory = build(cfg.memory, MEMORY, "memory", seed=seed)
        nav = build(cfg.object_nav, OBJECT_NAV, "object_nav", seed=seed)
        self.object_nav = RandomizedObjectNav(nav, cfg.random_object_nav, seed) if cfg.random_object_nav else nav
        self.explorer = FrontierExplorer()
        self.pickdrop = PickDrop(
            self.object_nav,
            self.memory,
            t_p=cfg.t_p,
            approach=cfg.approach,
        )
        self.tracker = FrontierTracker(cfg.directions, cfg.frontier_min_size)
        self.map: EgoMap | None = None  # built for the environment's camera by configure
        self.graph: TopoGraph | None = None
        self.segmenter: ColourSegmenter | None = None
        self._bumps = BumpSensor()
        self._seed = int(seed)
        self.rng = np.random.default_rng(seed)
        self.profile: dict[str, list[float]] | None = None  # set to {} to collect per-stage seconds
        self.reset()

    @classmethod
    def from_config(cls, config: Mapping[str, Any] | str | Path, **kwargs: Any) -> HTPAgent:
        """From a dict (`HTPConfig` fields, optionally ``"preset"``) or a JSON file of one."""
        return cls(config, **kwargs)

    @property
    def modules(self) -> dict[str, Any]:
        return {
            "encoder": self.encoder,
            "closeness": self.closeness_source,
            "scorer": self.scorer,
            "object_nav": self.object_nav,
            "planner": self.controller,
            "memory": self.memory,
        }

    def configure(self, info: EnvInfo) -> None:
        """Take the environment's step limit, camera, move sizes and capacity (see `mjhot.agents.EnvInfo`)."""
        if info.capacity is None:
            raise ValueError(
                "HTPAgent plays Long-HOT: the environment's EnvInfo has no capacity (not a transport task)"
            )
        for name, index in (("FORWARD", FORWARD), ("TURN_LEFT", TURN_LEFT), ("PICKUP", PICKUP), ("DROP", DROP)):
            if info.action(name) != index:
                raise ValueError(
                    f"HTPAgent plays Long-HOT's actions {ACTION_NAMES}; this environment's are {info.actions}"
                )
        assert info.pick_radius is not None
        self.pickdrop.set_thresholds(*self.config.act_thresholds(info.pick_radius))
        camera_changed = self.info is None or self.info.camera != info.camera
        super().configure(info)
        self.controller.set_moves(info.forward_m, info.turn_deg)
        configure = getattr(self.scorer, "configure", None)
        if configure is not None:  # a scorer that takes what the environment fixes (the oracle, the task prior)
            configure(info)
        self.full_turn = max(1, round(360.0 / info.turn_deg))  # turns in a full circle
        if camera_changed or self.map is None:
            self.map = EgoMap(info.camera, size_m=self.config.map_size_m, max_depth=self.config.max_depth)
            self.segmenter = None

    @property
    def max_steps(self) -> int:
        """The environment's step limit T (the agent sees no step counter, so it counts its own)."""
        return self.require_info().max_steps

    def seed(self, seed: int) -> None:
        self._seed = int(seed)
        self.rng = np.random.default_rng(seed)
        for i, m in enumerate(self.modules.values()):
            m.seed(int(seed) * 7 + i)

    def reset(self) -> None:
        for m in self.modules.values():
            m.reset()
        self.explorer.reset()
        self.pickdrop.stop()
        self._bumps.reset()
        self.t = 0
        self.k: int | None = None
        self.graph = None  # built on the episode's first step, when K is known
        self.subtask: SubTask | None = None
        self.ctx: StepContext | None = None
        self._last_hand: np.ndarray | None = None
        self.history: list[str] = []  # sub-task switches, "t:subtask"

    # -- per-episode setup ------------------------------------------------------------------------
    def _begin(self, obs: Mapping[str, np.ndarray]) -> None:
        info = self.require_info()
        assert self.map is not None
        self.reset()
        k = int(np.asarray(obs["goal_state"]).shape[0])
        self.k = k
        if self.segmenter is None or self.segmenter.k != k:
            cfg = self.config
            self.segmenter = ColourSegmenter(
                k, info.camera, cfg.hue_tol, cfg.sat_tol, cfg.value_frac, cfg.min_pixels, cfg.max_depth
            )
        shape = np.asarray(obs["robot/depth"]).shape
        if shape != (info.camera.height, info.camera.width):
            raise ValueError(
                f"robot/depth is {shape[0]}x{shape[1]} but the agent was configured for a "
                f"{info.camera.height}x{info.camera.width} camera: configure it with this environment's EnvInfo"
            )
        pose = np.asarray(obs["robot/pose"], dtype=np.float64)
        self.map.reset((float(pose[0]), float(pose[1])))
        self.tracker.reset(self.map.require().shape)
        cfg = self.config
        self.graph = TopoGraph(k + 2, self.encoder.dim, cfg.l_th, cfg.directions, cfg.closeness_update)

    # -- the step ---------------------------------------------------------------------------------
    def __call__(self, time_step: dm_env.TimeStep) -> int:
        obs = time_step.observation
        if time_step.first() or self.graph is None:
            self._begin(obs)
        action = self.step(obs)
        self.t += 1
        return action

    def step(self, obs: Mapping[str, np.ndarray]) -> int:
        assert self.graph is not None and self.segmenter is not None and self.k is not None and self.map is not None
        k, graph = self.k, self.graph
        rgb, depth = np.asarray(obs["robot/rgb"]), np.asarray(obs["robot/depth"])
        pose = np.asarray(obs["robot/pose"], dtype=np.float64)
        hand = np.asarray(obs["hand_state"], dtype=np.float32)
        delivered = np.asarray(obs["goal_state"], dtype=np.float32)
        bumped = self._bumps.check(pose)
        if bumped and self._bumps.last_pose is not None:
            self.map.mark_bump(self._bumps.last_pose)
        clock = _Clock(self.profile)
        labels = self.segmenter.labels(rgb)
        detections = self.segmenter.detect(rgb, depth, pose, labels)
        clock.lap("perception")
        self.map.integrate(depth, pose, ignore=labels >= 0)
        clock.lap("mapping")

        ctx = StepContext(
            t=self.t,
            max_steps=self.max_steps,
            k=k,
            rgb=rgb,
            depth=depth,
            pose=pose,
            hand=hand,
            delivered=delivered,
            labels=labels,
            detections=detections,
            segmenter=self.segmenter,
            map=self.map,
            graph=graph,
            loc=graph.localise(pose, self.t),
            bumped=bumped,
            rng=self.rng,
            turn_deg=self.require_info().turn_deg,
            controller=self.controller,
        )
        closeness = np.asarray(self.closeness_source.closeness(ctx), dtype=np.float32).copy()
        gone = np.concatenate([(hand[:k] > 0.5) | (delivered > 0.5), [hand[k] > 0.5], [False]])
        closeness[gone] = 0.0  # held objects are out of sight; delivered ones stand at the goal
        ctx.closeness = closeness
        positions = self.closeness_source.positions(ctx)
        if positions is not None:
            positions = np.array(positions, dtype=np.float64)
            positions[gone] = np.nan
        if getattr(self.scorer, "reads_features", False):  # only the GCN reads F_A's node features
            graph.store(ctx.loc, self.encoder.encode(rgb, depth))  # ctx.loc localised this step already
        self.memory.store(ctx, closeness, positions)
        self._track_hand(ctx)
        clock.lap("graph")

        box = self.map.box_around(np.array([pose[:2]]), 0.5)
        r0, c0, r1, c1 = box
        frontier, standable = self.map.layers(self.tracker.robot_radius)
        layers = (frontier[r0:r1, c0:c1], standable[r0:r1, c0:c1])
        ctx.frontiers = self.tracker.update(self.map.window(box), box[:2], ctx.loc, pose, graph, layers)
        clock.lap("frontiers")
        if self.requires_privileged:
            ctx.privileged = {key: np.asarray(v) for key, v in obs.items() if key.startswith("privileged/")}
        if getattr(self.scorer, "reads_knowledge", False):
            ctx.known = self.memory.discovered(ctx, self.config.discover_threshold)[0]
        graph.exploration = self.scorer.scores(ctx)
        clock.lap("scoring")
        self.ctx = ctx

        action = self._act(ctx)
        clock.lap("acting")
        self._bumps.record(action, pose)
        return int(action)

    def _track_hand(self, ctx: StepContext) -> None:
        """Picked objects leave the map's memory; objects that left the hand without being delivered lie
        next to the robot now (a drop away from the goal), so the current node remembers them."""
        assert self.graph is not None
        k = ctx.k
        now = ctx.hand[: k + 1] > 0.5
        before = self._last_hand if self._last_hand is not None else np.zeros_like(now)
        for obj in np.flatnonzero(now & ~before):
            self.graph.forget(int(obj))
        for obj in np.flatnonzero(before & ~now):
            if obj < k and ctx.delivered[obj] > 0.5:
                continue
            self.memory.put_down(ctx, int(obj))
        self._last_hand = now

    def knowledge(self, ctx: StepContext) -> Knowledge:
        info = self.require_info()
        assert info.capacity is not None
        known, distance = self.memory.discovered(ctx, self.config.discover_threshold)
        return Knowledge(
            k=ctx.k,
            hand=ctx.hand,
            delivered=ctx.delivered,
            known=known,
            distance=distance,
            steps_left=info.max_steps - ctx.t,
            exploration_done=not ctx.frontiers and ctx.t > self.full_turn,
            current=self.subtask,
            capacity=info.capacity,
            step_m=info.forward_m,
            drop_before_search=self.config.drop_before_search,
        )

    def _act(self, ctx: StepContext) -> int:
        if self.config.initial_scan and ctx.t < self.full_turn - 1:
            return TURN_LEFT
        for _ in range(3):  # a sub-task that hands control back is re-decided at once
            choice = decide(self.knowledge(ctx))
            choice = self.memory.hold(choice, self.subtask, self.pickdrop.phase != "idle")
            if choice != self.subtask or (choice.kind is not Kind.EXPLORE and self.pickdrop.phase == "idle"):
                self._switch(choice)
            if choice.kind is Kind.EXPLORE:
                return self.explorer.act(ctx, ctx.graph.exploration, self.tracker)
            action = self.pickdrop.act(ctx)
            if action is not None:
                return action
            self.subtask = None  # the module gave up: decide afresh (its failure changed the memory)
            if not self.memory.redecides_after_give_up:
                return self.explorer.act(ctx, ctx.graph.exploration, self.tracker)
        return self.explorer.act(ctx, ctx.graph.exploration, self.tracker)

    def _switch(self, choice: SubTask) -> None:
        self.history.append(f"{self.t}:{choice}")
        self.subtask = choice
        self.controller.reset()
        if choice.kind is Kind.EXPLORE:
            self.pickdrop.stop()
            self.explorer.reset()
        else:
            assert choice.target is not None
            self.pickdrop.start(choice.target, drop=choice.kind is Kind.DROP)

    # -- introspection ----------------------------------------------------------------------------
    def render(self, size_px: int = 384) -> np.ndarray:
        """The Fig. 4 style top-down panel of the agent's own map and graph (`policies.htp.render`)."""
        return render_frame(self, None, size_px)

    def state(self) -> dict[str, Any]:
        """A summary for logs and videos."""
        return {
            "t": self.t,
            "subtask": str(self.subtask) if self.subtask else None,
            "phase": self.pickdrop.phase,
            "nodes": self.graph.num_nodes if self.graph else 0,
            "frontiers": len(self.tracker.frontiers),
            "planner": dict(self.controller.stats),
        }


class _Clock:
    """Per-stage wall time into ``profile`` (a no-op when it is None)."""

    def __init__(self, profile: dict[str, list[float]] | None) -> None:
        self.profile = profile
        self.t = time.perf_counter() if profile is not None else 0.0

    def lap(self, stage: str) -> None:
        if self.profile is None:
            return
        now = time.perf_counter()
        self.profile.setdefault(stage, []).append(now - self.t)
        self.t = now


def _require_scorer(agent: HTPAgent, registered: str, scorer: str) -> None:
    """A named HTP variant is defined by its frontier scorer: refuse a configuration that swaps it."""
    named = spec_name(agent.config.scorer, SCORERS, "scorer")
    if named != scorer:
        raise ValueError(
            f"{registered} is HTP with the {scorer} scorer, but the configuration names {named!r}: "
            "use --agent htp for other scorers"
        )


class HTPNearestFrontier(HTPAgent):
    """HTP-NearestFrontier (the paper's Table 2 row), the registered ``htp-nearest``."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        _require_scorer(self, "htp-nearest", "nearest_frontier")


class _PresetVariant(HTPAgent):
    """A registered HTP variant: its ``PRESET`` unless a configuration says otherwise (a partial configuration
    changes the preset's slots), and refused when the configuration swaps its ``SCORER``."""

    NAME: str
    PRESET: str
    SCORER: str

    def __init__(
        self, config: HTPConfig | Mapping[str, Any] | str | Path | None = None, seed: int = 0, **overrides: Any
    ) -> None:
        if isinstance(config, str | Path) and str(config).endswith(".json"):
            config = json.loads(Path(config).read_text())  # a file is its content, as `mjhot evaluate` passes it
        if config is None:
            config = self.PRESET
        elif isinstance(config, Mapping) and "preset" not in config:
            config = {"preset": self.PRESET, **config}
        super().__init__(config, seed, **overrides)
        _require_scorer(self, self.NAME, self.SCORER)


class HTPNearestPaper(_PresetVariant):
    """The paper's HTP-NearestFrontier, the registered ``htp-nearest-paper``: the ``nearest_paper`` preset
    (nearest-frontier exploration, the learned closeness F_O and the PPO object navigation from the shipped
    checkpoints) unless a configuration says otherwise."""

    NAME, PRESET, SCORER = "htp-nearest-paper", "nearest_paper", "nearest_frontier"


class HTPCNN(_PresetVariant):
    """HTP-CNN, the registered ``htp-cnn``: the ``cnn`` preset (the exploration CNN's scores, the learned
    closeness F_O and the PPO object navigation, from the shipped checkpoints) unless a configuration says
    otherwise."""

    NAME, PRESET, SCORER = "htp-cnn", "cnn", "cnn"


class HTPGCN(_PresetVariant):
    """HTP-GCN, the registered ``htp-gcn``: the ``gcn`` preset (the GCN scorer over F_A's node features, the
    learned closeness F_O and the PPO object navigation, from the shipped checkpoints) unless a configuration
    says otherwise."""

    NAME, PRESET, SCORER = "htp-gcn", "gcn", "gcn"


class HTPPotential(_PresetVariant):
    """HTP-Potential, the registered ``htp-potential``: the ``potential`` preset (the potential scorer, learned
    from exploration simulated on maps, with the learned closeness F_O and the PPO object navigation, from the
    shipped checkpoints) unless a configuration says otherwise."""

    NAME, PRESET, SCORER = "htp-potential", "potential", "potential"
