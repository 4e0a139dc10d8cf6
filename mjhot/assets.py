"""Where the MJCF assets of `xml/` live: installed as the package data `mjhot.xml`, or in a source tree."""

from __future__ import annotations

from importlib import resources
from pathlib import Path

_SOURCE_TREE = Path(__file__).resolve().parent.parent / "xml"


def xml_path(relative: str) -> Path:
    """Absolute path of an asset, e.g. ``xml_path("robot/diffdrive.xml")``."""
    try:
        candidate = Path(str(resources.files("mjhot.xml") / relative))
        if candidate.is_file():
            return candidate
    except (ModuleNotFoundError, TypeError):
        pass
    candidate = _SOURCE_TREE / relative
    if candidate.is_file():
        return candidate
    raise FileNotFoundError(
        f"MJCF asset {relative!r} not found in the installed package (mjhot.xml) or in {_SOURCE_TREE}; "
        "reinstall mjhot (pip install .) so its xml/ assets are included"
    )
