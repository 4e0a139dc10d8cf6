"""The package surface: public names, OMPL loaded lazily, no import of ``policies``."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path as FsPath

import planners

REPO = FsPath(__file__).resolve().parents[2]


def test_public_names_resolve() -> None:
    for name in planners.__all__:
        assert getattr(planners, name) is not None, name
    assert planners.OccupancyGrid is __import__("mjhot.grid", fromlist=["OccupancyGrid"]).OccupancyGrid


def test_importing_planners_does_not_load_ompl() -> None:
    code = "import sys, planners; planners.GridAStar(); print('ompl' in sys.modules)"
    out = subprocess.run(
        [sys.executable, "-c", code],
        capture_output=True,
        text=True,
        timeout=120,
        cwd=REPO,
        env={"PYTHONPATH": str(REPO), "PATH": "/usr/bin:/bin"},
    )
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "False"


def test_planners_never_imports_policies() -> None:
    pattern = re.compile(r"^\s*(from|import)\s+policies\b", re.MULTILINE)
    for path in (REPO / "planners").glob("*.py"):
        assert not pattern.search(path.read_text()), path.name
