"""Find the package's data files (URDFs) by package, never by working directory."""

from __future__ import annotations

from importlib import resources
from pathlib import Path

_URDF_PACKAGE = "resarm_drake.urdf"


def urdf_dir() -> Path:
    """The folder holding the URDFs and their ``package.xml``.

    Installed, it is the package data ``resarm_drake.urdf`` (the top-level
    ``urdf/`` folder mapped into the package); imported from a source
    checkout, it is that ``urdf/`` folder beside the package.
    """
    try:
        path = resources.files(_URDF_PACKAGE)
        return path if isinstance(path, Path) else Path(str(path.joinpath("package.xml"))).parent
    except ModuleNotFoundError:
        return Path(__file__).resolve().parent.parent / "urdf"


def find_resource(name: str) -> Path:
    """Absolute path of a file shipped in the package's ``urdf`` folder.

    Raises ``FileNotFoundError`` naming the folder searched if it is missing.
    """
    if Path(name).is_absolute():  # an arm file's own or generated URDF
        path = Path(name)
    else:
        path = urdf_dir() / name
    if not path.is_file():
        raise FileNotFoundError(f"resource {name!r} not found in {urdf_dir()}")
    return path
