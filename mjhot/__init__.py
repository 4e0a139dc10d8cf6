"""mjhot: the Long-HOT object-transport benchmark on MuJoCo and dm_control.

The top-level names load lazily, so `import mjhot.grid` (the planners' map type) does not pull in the
house generator.
"""

import os as _os
from importlib import import_module as _import

# Headless by default: without a display, dm_control's default (GLFW) cannot open a context.
if "MUJOCO_GL" not in _os.environ and not _os.environ.get("DISPLAY"):
    _os.environ["MUJOCO_GL"] = "egl"

__version__ = "0.1.0"

_LAZY = {
    "FREE": "mjhot.grid",
    "OCCUPIED": "mjhot.grid",
    "UNKNOWN": "mjhot.grid",
    "OccupancyGrid": "mjhot.grid",
    "GENERATOR_VERSION": "mjhot.house",
    "SIZE_CLASSES": "mjhot.house",
    "House": "mjhot.house",
    "generate_house": "mjhot.house",
}

__all__ = [*sorted(_LAZY), "__version__"]


# The Gymnasium ids and their factories (`mjhot.gym`), registered on `import mjhot`.
GYM_ENV_IDS = {"mjhot/LongHOT-v0": "mjhot.gym:make_longhot_gym", "mjhot/ObjectNav-v0": "mjhot.gym:make_objectnav_gym"}


def _register_gymnasium_ids() -> None:
    """``gymnasium.make("mjhot/LongHOT-v0")`` (and ``mjhot/ObjectNav-v0``) after ``import mjhot``; the env
    itself loads on make."""
    try:
        import gymnasium
    except ImportError:  # gymnasium is a dependency, but keep mjhot importable without it
        return
    for env_id, entry_point in GYM_ENV_IDS.items():
        if env_id not in gymnasium.registry:
            gymnasium.register(id=env_id, entry_point=entry_point, disable_env_checker=True)


_register_gymnasium_ids()


def __getattr__(name: str) -> object:
    if name in _LAZY:
        return getattr(_import(_LAZY[name]), name)
    raise AttributeError(f"module 'mjhot' has no attribute {name!r}")
