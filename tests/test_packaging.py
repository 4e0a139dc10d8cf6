"""Every package in the tree is listed in pyproject.toml, so a non-editable `pip install .` ships it."""

import tomllib
from pathlib import Path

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
