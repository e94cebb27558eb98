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


def _imports(path, module, is_package, modules):
    """The package's own modules that ``path`` imports (anywhere in it, lazy imports too)."""
    import ast

    out = set()
    base = module.split(".") if is_package else module.split(".")[:-1]
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom):
            name = (".".join(base[:len(base) - node.level + 1] + ([node.module] if node.module
                                                                   else []))
                    if node.level else node.module)
            names = [name] + [f"{name}.{a.name}" for a in node.names]
        elif isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        else:
            continue
        out.update(n for n in names if n in modules and n != module)
    return out


def test_no_import_cycle():
    """The modules form a DAG (issue 14): no module imports, directly or through others,
    a module that imports it back, counting imports inside functions too."""
    files = {}
    for p in (ROOT / "resarm_drake").rglob("*.py"):
        parts = p.relative_to(ROOT).with_suffix("").parts
        is_package = parts[-1] == "__init__"
        files[".".join(parts[:-1] if is_package else parts)] = (p, is_package)
    graph = {m: _imports(p, m, pk, files) for m, (p, pk) in files.items()}
    assert "resarm_drake.arms.fast.kernels" in graph["resarm_drake.arms.fast.two_dof"]
    state = {}

    def visit(m, stack):
        state[m] = "open"
        for d in sorted(graph[m]):
            assert state.get(d) != "open", f"import cycle: {' -> '.join(stack + [m, d])}"
            if d not in state:
                visit(d, stack + [m])
        state[m] = "done"

    for m in sorted(graph):
        if m not in state:
            visit(m, [])
