"""dm_control composer tasks over a generated house: Roam, Long-HOT transport, PointNav."""

from mjhot.tasks.longhot import LongHOT, LongHOTConfig, RewardWeights
from mjhot.tasks.pointnav import PointNav, PointNavConfig, make_pointnav_env
from mjhot.tasks.roam import Roam

__all__ = ["LongHOT", "LongHOTConfig", "PointNav", "PointNavConfig", "RewardWeights", "Roam", "make_pointnav_env"]
