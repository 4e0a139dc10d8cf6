"""The names scripts/objectnav_breakdown.py reads from the object-nav trainer's old home; their home is
`policies.learned.training.objectnav` (remove this module once the script imports from there)."""

from policies.learned.training.objectnav import (
    ObjectNavTrainer,
    ObjectNavTrainSettings,
    _episodes,
    algorithm,
    make_env,
    make_ppo,
    rollouts,
    val_episodes,
)

CHECKPOINT = ObjectNavTrainer.CHECKPOINT
__all__ = [
    "CHECKPOINT",
    "ObjectNavTrainSettings",
    "_episodes",
    "algorithm",
    "make_env",
    "make_ppo",
    "rollouts",
    "val_episodes",
]
