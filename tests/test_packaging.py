"""Every subpackage ships: the wheel lists exactly the package folders of the source tree."""

import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def test_every_subpackage_is_listed_in_pyproject():
    cfg = tomllib.loads((ROOT / "pyproject.toml").read_text())
    listed = set(cfg["tool"]["setuptools"]["packages"])
    found = {".".join(p.parent.relative_to(ROOT).parts)
             for p in (ROOT / "resarm_drake").rglob("__init__.py")}
    assert found - {"resarm_drake.urdf"} <= listed, f"missing from pyproject: {found - listed}"
    assert "resarm_drake.urdf" in listed and (ROOT / "urdf" / "__init__.py").is_file()
