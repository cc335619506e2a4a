"""The tree shows the architecture: prolog/ <-> wire <-> actions <-> sim/, and the
evidence beside it.  Imports are read from the source (every import, also those inside
functions and under TYPE_CHECKING), so that no cycle can hide."""

from __future__ import annotations

import ast
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
PACKAGES = ("server", "sim", "classifier")
# which layer may import which: evaluation -> baselines -> actions <- wire; the server's
# top level (cli, run, bench) over all of them, ros (a body) among them; everything over
# sim; classifier over sim
ALLOWED = {
    "server.actions": {"server.actions", "sim", "classifier"},
    "server.wire": {"server.wire", "server.actions", "sim"},
    "server.baselines": {"server.baselines", "server.actions", "sim", "classifier"},
    "server.evaluation": {"server.evaluation", "server.baselines", "server.actions",
                          "server.wire", "server.foxglove", "sim", "classifier"},
    "server.foxglove": {"server.foxglove", "server.actions", "sim", "classifier"},
    # the robot over ROS: a body for the actions' missions, made from the top level
    "server.ros": {"server.ros", "sim"},
    "classifier": {"classifier", "sim"},
    "sim": {"sim"},
}


def _modules() -> dict[str, Path]:
    found = {}
    for package in PACKAGES:
        for path in (REPO / package).rglob("*.py"):
            parts = path.relative_to(REPO).with_suffix("").parts
            name = ".".join(parts[:-1] if parts[-1] == "__init__" else parts)
            found[name] = path
    return found


def _imports(path: Path, modules: dict[str, Path]) -> set[str]:
    """The project modules `path` imports (a `from package import module` counts)."""
    names = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            names.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module:
            names.add(node.module)
            names.update(f"{node.module}.{alias.name}" for alias in node.names)
    return {name for name in names if name in modules}


def _graph() -> dict[str, set[str]]:
    modules = _modules()
    return {name: _imports(path, modules) - {name} for name, path in modules.items()}


def _layer(module: str) -> str | None:
    for layer in sorted(ALLOWED, key=len, reverse=True):
        if module == layer or module.startswith(layer + "."):
            return layer
    return None


def test_no_import_cycles():
    graph = _graph()
    done: set[str] = set()

    def visit(module: str, path: list[str]) -> None:
        if module in path:
            cycle = [*path[path.index(module):], module]
            raise AssertionError("import cycle: " + " -> ".join(cycle))
        if module in done:
            return
        for imported in sorted(graph[module]):
            visit(imported, [*path, module])
        done.add(module)

    for module in sorted(graph):
        visit(module, [])


def test_imports_run_one_way():
    wrong = []
    for module, imported in sorted(_graph().items()):
        layer = _layer(module)
        if layer is None:
            continue  # the server's top level: cli, run, bench, machine
        for other in sorted(imported):
            if (_layer(other) or other) not in ALLOWED[layer]:
                wrong.append(f"{module} imports {other}")
    assert not wrong, "imports against the direction of the architecture:\n" + "\n".join(wrong)


def test_server_top_level_stays_small():
    top = sorted(p.name for p in (REPO / "server").glob("*.py"))
    assert len(top) <= 6, f"{len(top)} modules directly in server/: {top}"


def test_no_test_module_imports_another():
    """Shared helpers live in modules that are not tests (tests/bodies.py, scripted.py,
    workloads.py ...) or in conftest.py's fixtures: importing a test module runs its
    collection-time code twice and ties one concern's tests to another's."""
    tests = REPO / "tests"
    wrong = []
    for path in sorted(tests.glob("test_*.py")):
        for node in ast.walk(ast.parse(path.read_text())):
            names = [alias.name for alias in node.names] if isinstance(node, ast.Import) \
                else [node.module or ""] if isinstance(node, ast.ImportFrom) else []
            wrong += [f"{path.name} imports {name}" for name in names
                      if name.split(".")[-1].startswith("test_")]
    assert not wrong, "\n".join(wrong)
