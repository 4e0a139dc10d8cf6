"""dm_control composer tasks over a generated house: Roam, Long-HOT transport, ObjectNav, PointNav.

The names load lazily, so the rules (`mjhot.tasks.rules`) come without the simulator.
"""

from importlib import import_module as _import

_LAZY = {
    "LongHOT": "mjhot.tasks.longhot",
    "LongHOTConfig": "mjhot.tasks.longhot",
    "RewardWeights": "mjhot.tasks.longhot",
    "ObjectNav": "mjhot.tasks.objectnav",
    "ObjectNavConfig": "mjhot.tasks.objectnav",
    "make_objectnav_env": "mjhot.tasks.objectnav",
    "PointNav": "mjhot.tasks.pointnav",
    "PointNavConfig": "mjhot.tasks.pointnav",
    "make_pointnav_env": "mjhot.tasks.pointnav",
    "Roam": "mjhot.tasks.roam",
}

__all__ = sorted(_LAZY)


def __getattr__(name: str):
    if name in _LAZY:
        return getattr(_import(_LAZY[name]), name)
    raise AttributeError(f"module 'mjhot.tasks' has no attribute {name!r}")
