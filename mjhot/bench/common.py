"""What every benchmark and result file records: the machine, the versions, the time; medians in ms."""

from __future__ import annotations

import os
import platform
from datetime import UTC, datetime

import mujoco
import numpy as np


def median_ms(samples: list[float]) -> float:
    return round(float(np.median(samples)) * 1e3, 3)


def machine_info() -> dict:
    return {
        "when": datetime.now(UTC).strftime("%Y-%m-%d %H:%M UTC"),
        "machine": f"{platform.machine()}, {os.cpu_count()} cores, {platform.system()} {platform.release()}",
        "python": platform.python_version(),
        "mujoco": mujoco.__version__,
        "renderer": os.environ.get("MUJOCO_GL", "default"),
        "generator_version": _generator_version(),
    }


def _generator_version() -> str:
    from mjhot.house.spec import GENERATOR_VERSION

    return GENERATOR_VERSION
