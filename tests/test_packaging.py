"""Packaging: every package in the tree is listed in pyproject.toml, and the built wheel alone (no source tree)
installs and runs `mjhot evaluate` with its core dependencies."""

import json
import os
import shutil
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def test_every_package_is_listed_for_a_plain_install() -> None:
    cfg = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]
    listed = set(cfg["packages"])
    found = {
        ".".join(init.parent.relative_to(ROOT).parts)
        for top in ("mjhot", "planners", "policies")
        for init in (ROOT / top).rglob("__init__.py")
        if "__pycache__" not in init.parts
    }
    assert found <= listed, f"add {sorted(found - listed)} to [tool.setuptools] packages in pyproject.toml"
    assert "mjhot.xml" in listed and cfg["package-dir"]["mjhot.xml"] == "xml"


def _copy_ignore(folder: str, names: list[str]) -> set[str]:
    """What the wheel build must not see: VCS data, virtual environments, caches, build outputs, run outputs."""
    here = Path(folder)
    skip = {n for n in names if n in {".git", "__pycache__", ".pytest_cache", ".ruff_cache"} or n.endswith(".egg-info")}
    skip |= {n for n in names if (here / n / "pyvenv.cfg").is_file()}
    if here == ROOT:
        skip |= {n for n in names if n in {"build", "dist", "runs", "out", "data"}}
    return skip


def _run(cmd: list, *, env: dict[str, str], cwd: Path, timeout: float) -> str:
    proc = subprocess.run(
        [str(c) for c in cmd], cwd=cwd, env=env, capture_output=True, text=True, timeout=timeout, check=False
    )
    shown = " ".join(a if len(a) < 200 else a[:60] + "..." for a in map(str, cmd))
    assert proc.returncode == 0, (
        f"{shown} exited {proc.returncode}\n--- stdout\n{proc.stdout[-4000:]}\n--- stderr\n{proc.stderr[-4000:]}"
    )
    return proc.stdout


# Runs in the fresh venv: where the packages, the MJCF assets and the datasets resolve, and what got installed.
_PROBE = """
import importlib.util, json, sys, sysconfig
import mjhot, planners, policies, policies.oracle, policies.htp.agent, policies.pointnav, mjhot.evaluate
from mjhot.assets import xml_path
from mjhot.episodes.dataset import DATA_DIR, resolve_dataset_path
assets, datasets = json.loads(sys.argv[1])
print(json.dumps({
    "site": sysconfig.get_paths()["purelib"],
    "modules": {m.__name__: m.__file__ for m in (mjhot, planners, policies, policies.htp.agent)},
    "assets": {a: str(xml_path(a)) for a in assets},
    "data_dir": str(DATA_DIR),
    "datasets": {d: str(resolve_dataset_path(d)) for d in datasets},
    "installed": {m: importlib.util.find_spec(m) is not None for m in ("torch", "ompl", "skfmm")},
}))
"""


@pytest.mark.slow
@pytest.mark.timeout(1800)
def test_wheel_alone_installs_and_evaluates(tmp_path: Path) -> None:
    """Build the wheel of this checkout, install it with the core dependencies only (no torch, no ompl) in a
    fresh venv, and run `mjhot evaluate` outside the source tree: code, assets and datasets come from the wheel."""
    env = {k: v for k, v in os.environ.items() if k not in {"PYTHONPATH", "PYTHONHOME", "VIRTUAL_ENV"}}
    env |= {"MUJOCO_GL": "egl", "MESA_SHADER_CACHE_DISABLE": "true", "PIP_DISABLE_PIP_VERSION_CHECK": "1"}
    env.pop("PYOPENGL_PLATFORM", None)
    work = tmp_path / "work"
    work.mkdir()

    # Build from a copy: setuptools writes build/ and *.egg-info into the tree it builds, and a stale build/
    # could ship modules that no longer exist.
    src = tmp_path / "src"
    shutil.copytree(ROOT, src, ignore=_copy_ignore)
    dist = tmp_path / "dist"
    _run([sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", "-w", dist, src], env=env, cwd=work, timeout=600)
    (wheel,) = dist.glob("mjhot-*.whl")

    venv = tmp_path / "venv"
    _run([sys.executable, "-m", "venv", venv], env=env, cwd=work, timeout=300)
    py = venv / "bin" / "python"
    _run([py, "-m", "pip", "install", "-q", "-c", ROOT / "constraints.txt", wheel], env=env, cwd=work, timeout=1200)

    assets = sorted(str(p.relative_to(ROOT / "xml")) for p in (ROOT / "xml").rglob("*") if p.is_file())
    datasets = sorted(p.name.removesuffix(".json.gz") for p in (ROOT / "mjhot" / "data").glob("*.json.gz"))
    assert "robot/diffdrive.xml" in assets and "standard" in datasets
    probe = json.loads(_run([py, "-c", _PROBE, json.dumps([assets, datasets])], env=env, cwd=work, timeout=300))
    site = Path(probe["site"]).resolve()
    assert site.is_relative_to(venv.resolve())
    paths = {**probe["modules"], **probe["assets"], "DATA_DIR": probe["data_dir"], **probe["datasets"]}
    outside = {name: p for name, p in paths.items() if not Path(p).resolve().is_relative_to(site)}
    assert not outside, f"not from the installed wheel ({site}): {outside}"
    assert probe["installed"] == {"torch": False, "ompl": False, "skfmm": True}, probe["installed"]

    mjhot = venv / "bin" / "mjhot"
    for agent, episodes in (("oracle", 2), ("htp", 1)):
        out = work / f"run-{agent}"
        cmd = [mjhot, "evaluate", "--agent", agent, "--dataset", "standard", "--episodes", episodes]
        _run([*cmd, "--workers", 1, "--out", out], env=env, cwd=work, timeout=600)
        rows = [json.loads(line) for line in (out / "results.jsonl").read_text().splitlines() if line.strip()]
        assert len(rows) == episodes, rows
        if agent == "oracle":
            assert all(r["success"] for r in rows), rows
