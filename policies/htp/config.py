"""HTP's configuration: which module fills each slot, their options, the thresholds, and named presets.

A module slot takes a registered name (``"nearest_frontier"``) or ``{"name": ..., **options}``. The
registries map names to factories, so a new module is one entry here and nothing else changes. Presets are
the variants: HTP-NearestFrontier (the default), HTP-CNN (``"cnn"``: the shipped learned perception) and the
appendix A.1 ablations.
"""

from __future__ import annotations

import json
from collections.abc import Callable, Mapping
from dataclasses import asdict, dataclass, field, fields
from numbers import Integral, Real
from pathlib import Path
from typing import Any

from policies.htp.closeness import CNNCloseness, ColourCloseness, RandomCloseness
from policies.htp.controller import PlannerController
from policies.htp.encoders import AutoEncoderEncoder, ColourHistogramEncoder, ThumbnailEncoder
from policies.htp.exploration import (
    CNNScorer,
    GCNScorer,
    NearestFrontierScorer,
    OracleScorer,
    PotentialScorer,
    RandomScorer,
    RegionPriorScorer,
    TaskPriorScorer,
)
from policies.htp.memory import GraphMemory, ViewMemory
from policies.htp.objectnav import PPOObjectNav, ServoObjectNav
from policies.htp.perception import closeness_of, distance_of

ModuleSpec = str | Mapping[str, Any]

# The learned modules ("autoencoder", "cnn") load their shipped checkpoints (policies.learned) when built.
ENCODERS: dict[str, Callable[..., Any]] = {
    "colour_histogram": ColourHistogramEncoder,
    "thumbnail": ThumbnailEncoder,
    "autoencoder": AutoEncoderEncoder,
}
CLOSENESS: dict[str, Callable[..., Any]] = {"colour": ColourCloseness, "cnn": CNNCloseness, "random": RandomCloseness}
SCORERS: dict[str, Callable[..., Any]] = {
    "nearest_frontier": NearestFrontierScorer,
    "cnn": CNNScorer,
    "gcn": GCNScorer,
    "random": RandomScorer,
    "oracle": OracleScorer,  # privileged: an upper bound for the slot, not an agent of the benchmark
    "region_prior": RegionPriorScorer,  # the datasets' sampling rule as a prior (no privileged input)
    "task_prior": TaskPriorScorer,  # the same with the level's radii, kept to hard: the non-learned reference
    "potential": PotentialScorer,  # learned from exploration simulated on maps (mjhot train potential)
}
OBJECT_NAV: dict[str, Callable[..., Any]] = {"servo": ServoObjectNav, "ppo": PPOObjectNav}
MEMORY: dict[str, Callable[..., Any]] = {"graph": GraphMemory, "view": ViewMemory}
PLANNERS: dict[str, Callable[..., Any]] = {
    "astar": lambda **kw: PlannerController("astar", **kw),
    "ompl": lambda **kw: PlannerController("ompl", **kw),
}


@dataclass(frozen=True)
class HTPConfig:
    encoder: ModuleSpec = "colour_histogram"
    closeness: ModuleSpec = "colour"
    scorer: ModuleSpec = "nearest_frontier"
    object_nav: ModuleSpec = "servo"
    planner: ModuleSpec = "astar"
    memory: ModuleSpec = "graph"  # "view": the "w/o graph" ablation (no closeness memory, object-nav straight away)
    random_object_nav: float = 0.0  # probability of a random object-nav action (the ablation uses 0.5)
    l_th: float = 2.0  # m between nodes
    directions: int = 12  # D
    closeness_update: str = "max"  # "max" or "overwrite" (the paper's), see policies.htp.graph
    discover_threshold: float = 0.1  # closeness above which an object counts as discovered (d < 4.5 m)
    # F_O^th, the closeness the pick-drop module acts above. None: from the environment's pick radius R,
    # ``pick_margin`` / ``drop_margin`` inside it (R = 1.5 m: 0.71, d < 1.45 m, and 0.73, d < 1.35 m). The pick
    # margin is the 95th percentile of the distance estimate's shortfall on train houses (it reads long, so
    # the floor of 0.05 m); a drop that misses the goal costs a re-pick, so it waits 0.1 m more
    # (mjhot calibrate).
    pick_threshold: float | None = None
    drop_threshold: float | None = None
    pick_margin: float = 0.05  # m inside R
    drop_margin: float = 0.15  # m inside R
    t_p: int = 30  # object-nav steps before the pick-drop module gives control back (chosen on val)
    approach: str = "sighting"  # pick-drop: drive to the stored sighting ("sighting") or the node ("node")
    initial_scan: bool = True  # turn a full circle at the start
    # The controller delivers what it holds before searching on once it holds at least this many targets, the
    # goal is known and no remaining target is (policies.htp.fsm; 0: only when nothing more can be gained first).
    drop_before_search: int = 0
    # The colour segmenter's ranges (policies.htp.perception.ColourSegmenter): hue within hue_tol of the
    # paint's (OpenCV units, 2 degrees), saturation at least the paint's minus sat_tol, value at least
    # value_frac of the paint's, and at least min_pixels pixels. Fitted on train houses, realistic visuals
    # with distractors, by mjhot calibrate (docs/results/calibration_htp.json; a test keeps them equal).
    hue_tol: int = 4
    sat_tol: int = 15
    value_frac: float = 0.55
    min_pixels: int = 20
    frontier_min_size: int = 5  # cells (chosen on val)
    map_size_m: float = 100.0
    max_depth: float = 8.0
    options: dict[str, Any] = field(default_factory=dict)  # free-form notes kept with the run

    def __post_init__(self) -> None:
        _check_types(self)
        for name, registry in (
            ("encoder", ENCODERS),
            ("closeness", CLOSENESS),
            ("scorer", SCORERS),
            ("object_nav", OBJECT_NAV),
            ("planner", PLANNERS),
            ("memory", MEMORY),
        ):
            spec_name(getattr(self, name), registry, name)
        if not 0.0 <= self.random_object_nav <= 1.0:
            raise ValueError(f"random_object_nav must be a probability, got {self.random_object_nav}")
        for t in ("discover_threshold", "pick_threshold", "drop_threshold"):
            value = getattr(self, t)
            if value is not None and not 0.0 <= value < 1.0:
                raise ValueError(f"{t} must be in [0, 1), got {value}")
        for m in ("pick_margin", "drop_margin"):
            if not getattr(self, m) >= 0.0:
                raise ValueError(f"{m} must be >= 0 m, got {getattr(self, m)}")
        n = self.drop_before_search
        if isinstance(n, bool) or not isinstance(n, int) or n < 0:
            raise ValueError(f"drop_before_search is a count of held targets, >= 0 (0: off); got {n!r}")
        if self.t_p < 1:
            raise ValueError(f"t_p must be >= 1, got {self.t_p}")

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> HTPConfig:
        data = dict(data)
        preset = data.pop("preset", None)
        base = dict(PRESETS[preset_name(preset)]) if preset is not None else {}
        known = {f.name for f in fields(cls)}
        unknown = sorted(set(data) - known)
        if unknown:
            raise ValueError(f"unknown HTP config keys {unknown}; known: {sorted(known)} and 'preset'")
        return cls(**{**base, **data})

    @classmethod
    def load(cls, path: str | Path) -> HTPConfig:
        return cls.from_dict(json.loads(Path(path).read_text()))

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)

    def act_thresholds(self, pick_radius: float) -> tuple[float, float]:
        """(pick, drop) F_O^th for an environment whose pick radius is ``pick_radius``; an explicit threshold
        that would act beyond R is an error naming it."""
        out = []
        for kind, given, margin in (
            ("pick", self.pick_threshold, self.pick_margin),
            ("drop", self.drop_threshold, self.drop_margin),
        ):
            thr = closeness_of(pick_radius - margin) if given is None else float(given)
            if distance_of(thr) >= pick_radius:
                raise ValueError(
                    f"{kind}_threshold {thr:.3f} acts at d < {distance_of(thr):.2f} m, beyond this environment's "
                    f"pick radius R = {pick_radius} m: raise it, or leave it None to follow R"
                )
            out.append(thr)
        return out[0], out[1]


# Each field's accepted JSON types, by its annotation (the module slots: a name or {"name": ..., **options}).
_KINDS: dict[str, tuple[tuple[type, ...], str]] = {
    "int": ((Integral,), "an integer"),
    "float": ((Real,), "a number"),
    "float | None": ((Real, type(None)), "a number or null"),
    "str": ((str,), "a string"),
    "bool": ((bool,), "true or false"),
    "ModuleSpec": ((str, Mapping), 'a module name or {"name": ..., **options}'),
    "dict[str, Any]": ((dict,), "an object"),
}


def _check_types(cfg: HTPConfig) -> None:
    """Refuse a field of the wrong type (``"t_p": "30"``) by name, before a comparison fails on it."""
    for f in fields(cfg):
        value = getattr(cfg, f.name)
        types, kind = _KINDS[str(f.type)]
        wrong = not isinstance(value, types) or (isinstance(value, bool) and bool not in types)
        if wrong:
            raise ValueError(
                f"HTP config {f.name!r} must be {kind}, got {value!r} ({type(value).__name__}): fix it in the "
                "configuration (a JSON file, --config, or --agent-kwargs)"
            )


def spec_name(spec: ModuleSpec, registry: Mapping[str, Callable[..., Any]], slot: str) -> str:
    name = spec if isinstance(spec, str) else spec.get("name")
    if name not in registry:
        raise ValueError(f"unknown {slot} {name!r}: choose from {sorted(registry)}")
    return str(name)


def build(spec: ModuleSpec, registry: Mapping[str, Callable[..., Any]], slot: str, **defaults: Any) -> Any:
    """Instantiate a module from its spec (name or {"name": ..., **options})."""
    name = spec_name(spec, registry, slot)
    options = {} if isinstance(spec, str) else {k: v for k, v in spec.items() if k != "name"}
    try:
        return registry[name](**{**defaults, **options})
    except TypeError as e:
        raise ValueError(f"bad options for {slot} {name!r}: {e}") from None


PRESETS: dict[str, dict[str, Any]] = {
    "nearest_frontier": {},
    # HTP-CNN: the exploration CNN's scores with the paper composition's learned closeness F_O and PPO object
    # navigation (the three paper variants differ in their scorer only). A failed pick/drop ignores that
    # object's views from that node for 300 steps (GraphMemory: F_O's phantoms).
    "cnn": {
        "encoder": "autoencoder",
        "closeness": "cnn",
        "scorer": "cnn",
        "object_nav": "ppo",
        "memory": {"name": "graph", "retry_after": 300},
    },
    # The paper's HTP-NearestFrontier (issue 12): nearest-frontier exploration with the learned closeness F_O
    # and the PPO object navigation (checkpoint objectnav); the memory as HTP-CNN's (F_O's phantoms).
    "nearest_paper": {
        "closeness": "cnn",
        "object_nav": "ppo",
        "memory": {"name": "graph", "retry_after": 300},
    },
    # HTP-GCN (issue 12): the GCN scorer over F_A's node features (checkpoint gcn), with the paper
    # composition's learned closeness F_O and PPO object navigation.
    "gcn": {
        "encoder": "autoencoder",
        "closeness": "cnn",
        "scorer": "gcn",
        "object_nav": "ppo",
        "memory": {"name": "graph", "retry_after": 300},
    },
    # HTP-Potential (issue 39): the potential scorer (checkpoint potential, learned from exploration simulated
    # on maps) with the paper composition's learned closeness F_O and PPO object navigation.
    "potential": {
        "closeness": "cnn",
        "scorer": "potential",
        "object_nav": "ppo",
        "memory": {"name": "graph", "retry_after": 300},
    },
    "no_graph": {"memory": "view"},
    "random_closeness": {"closeness": "random"},
    "random_exploration": {"scorer": "random"},
    "random_object_nav": {"random_object_nav": 0.5},
}


def preset_name(name: str) -> str:
    if name not in PRESETS:
        raise ValueError(f"unknown HTP preset {name!r}: choose from {sorted(PRESETS)}")
    return name
