"""HTP, the hierarchical transport policy of the Long-HOT paper, as composable dm_control-style agents.

`HTPAgent` assembles the modules named by an `HTPConfig` (or a preset): the topological graph builder
(`graph`), a node encoder (`encoders`), an object-closeness source (`closeness`), an exploration scorer and
the weighted frontier exploration (`exploration`, `frontiers`), an object-navigation policy (`objectnav`),
the low-level controller (`controller`, on the agent's own map, `planners.EgoMap`), the high-level
finite-state controller (`fsm`) and the pick-drop module (`pickdrop`). `render` draws the agent's view of the world.
No module reads a privileged observation.
"""

from policies.htp.agent import HTPCNN, HTPGCN, HTPAgent, HTPNearestFrontier, HTPNearestPaper, HTPPotential
from policies.htp.config import PRESETS, HTPConfig
from policies.htp.fsm import Kind, Knowledge, SubTask, decide
from policies.htp.graph import TopoGraph, direction_bin
from policies.htp.modules import HTPModule, StepContext

__all__ = [
    "HTPCNN",
    "HTPGCN",
    "PRESETS",
    "HTPAgent",
    "HTPConfig",
    "HTPModule",
    "HTPNearestFrontier",
    "HTPNearestPaper",
    "HTPPotential",
    "Kind",
    "Knowledge",
    "StepContext",
    "SubTask",
    "TopoGraph",
    "decide",
    "direction_bin",
]
