"""mjhot: the Long-HOT object-transport benchmark on MuJoCo and dm_control."""

import os as _os

# Headless by default: without a display, dm_control's default (GLFW) cannot open a context.
if "MUJOCO_GL" not in _os.environ and not _os.environ.get("DISPLAY"):
    _os.environ["MUJOCO_GL"] = "egl"

from mjhot.grid import FREE, OCCUPIED, UNKNOWN, OccupancyGrid
from mjhot.house import GENERATOR_VERSION, SIZE_CLASSES, House, generate_house

__version__ = "0.1.0"

__all__ = [
    "FREE",
    "GENERATOR_VERSION",
    "OCCUPIED",
    "SIZE_CLASSES",
    "UNKNOWN",
    "House",
    "OccupancyGrid",
    "__version__",
    "generate_house",
]
