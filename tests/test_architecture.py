"""The tree shows the architecture: prolog/ <-> wire <-> actions <-> sim/, and the
evidence beside it.  Imports are read from the source (every import, also those inside
functions and under TYPE_CHECKING), so that no cycle can hide."""

from __future__ import annotations

import ast
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
PACKAGES = ("server", "sim", "classifier", "tools")  # tools: the project's, not the product
# which layer may import which: evaluation -> baselines -> actions <- wire; the server's
# top level (cli, run, bench) over all of them, ros (a body) among them; everything over
# sim; classifier over sim
ALLOWED = {
    "server.actions": {"server.actions", "sim", "classifier"},
    "server.wire": {"server.wire", "server.actions", "sim"},
    "server.baselines": {"server.baselines", "server.actions", "sim", "classifier"},
    "server.evaluation": {"server.evaluation", "server.baselines", "server.actions",
                          "server.wire", "server.foxglove", "server.gym", "sim",
                          "classifier"},
    "server.foxglove": {"server.foxglove", "server.actions", "sim", "classifier"},
    # the robot over ROS: a body for the actions' missions, made from the top level
    "server.ros": {"server.ros", "sim"},
    "server.gym": {"server.gym", "server.actions", "server.wire", "sim", "classifier"},
    "classifier": {"classifier", "sim"},
    "sim": {"sim"},
    # the machine's helpers (atomic files, process lifetime, stops, quiet, cores, machine)
    "sim.host": set(),
    "sim.errors": set(),  # the one error root, below everything
}
for _layer_name, _allowed in ALLOWED.items():  # every layer may use the machine's
    _allowed.update({"sim.host", "sim.errors"} - {_layer_name})  # helpers and the errors
# ROS 1's Python packages (Debian's): only server/ros may import them
ROS_MODULES = ("rospy", "rosgraph", "rosbag", "rosmaster", "roslaunch", "rosservice",
               "rostopic", "rosnode", "tf2_ros", "tf2_msgs", "std_msgs", "std_srvs",
               "geometry_msgs", "nav_msgs", "sensor_msgs", "rosgraph_msgs")
MAX_LINES = 400  # a Python file a newcomer reads in one sitting


def _modules() -> dict[str, Path]:
    found = {}
    for package in PACKAGES:
        for path in (REPO / package).rglob("*.py"):
            parts = path.relative_to(REPO).with_suffix("").parts
            name = ".".join(parts[:-1] if parts[-1] == "__init__" else parts)
            found[name] = path
    return found


def _imported_names(path: Path) -> set[str]:
    """Every module name `path` imports (a `from package import module` counts)."""
    names = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            names.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module:
            names.add(node.module)
            names.update(f"{node.module}.{alias.name}" for alias in node.names)
    return names


def _imports(path: Path, modules: dict[str, Path]) -> set[str]:
    """The project modules `path` imports."""
    return {name for name in _imported_names(path) if name in modules}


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
            continue  # the server's top level: cli, cli_robot, run
        for other in sorted(imported):
            if (_layer(other) or other) not in ALLOWED[layer]:
                wrong.append(f"{module} imports {other}")
    assert not wrong, "imports against the direction of the architecture:\n" + "\n".join(wrong)


def test_server_top_level_stays_small():
    top = sorted(p.name for p in (REPO / "server").glob("*.py"))
    assert len(top) <= 6, f"{len(top)} modules directly in server/: {top}"


def test_no_test_module_imports_another():
    """Shared helpers live in modules that are not tests (tests/support/: bodies.py,
    scripted.py, workloads.py ...) or in conftest.py's fixtures: importing a test module runs its
    collection-time code twice and ties one concern's tests to another's."""
    tests = REPO / "tests"
    wrong = []
    for path in sorted(tests.rglob("test_*.py")):
        for node in ast.walk(ast.parse(path.read_text())):
            names = [alias.name for alias in node.names] if isinstance(node, ast.Import) \
                else [node.module or ""] if isinstance(node, ast.ImportFrom) else []
            wrong += [f"{path.relative_to(tests)} imports {name}" for name in names
                      if name.split(".")[-1].startswith("test_")]
    assert not wrong, "\n".join(wrong)


def test_only_server_ros_imports_ros():
    """The PyBullet body (sim/) and everything else run without ROS installed."""
    wrong = [f"{module} imports {name}" for module, path in sorted(_modules().items())
             if not module.startswith("server.ros")
             for name in sorted(_imported_names(path)) if name.split(".")[0] in ROS_MODULES]
    assert not wrong, "\n".join(wrong)


def test_the_ros_node_imports_nothing_of_the_client():
    """server/ros/ is split by process: the simulated node (node/) and the server's side
    (client/) share only the modules beside them (the interface, model, lockstep messages
    and errors); at most four of them."""
    graph = _graph()
    wrong = [f"{module} imports {other}" for module, imported in sorted(graph.items())
             if module.startswith("server.ros.node") for other in sorted(imported)
             if other.startswith("server.ros.client")]
    shared = sorted(p.name for p in (REPO / "server" / "ros").glob("*.py")
                    if p.name != "__init__.py")
    assert not wrong and len(shared) <= 4, "\n".join(wrong) + f"\nshared: {shared}"


def test_no_python_file_is_longer_than_a_sitting():
    files = [p for package in (*PACKAGES, "tests") for p in (REPO / package).rglob("*.py")]
    long = [f"{p.relative_to(REPO)}: {n} lines" for p in sorted(files)
            if (n := len(p.read_text().splitlines())) > MAX_LINES]
    assert not long, f"over {MAX_LINES} lines:\n" + "\n".join(long)


def test_the_tests_mirror_the_packages():
    """A module's tests are found where the module is: tests/server/ros/ for server/ros/,
    tests/prolog/ for prolog/; the suite's own helpers and their tests in tests/support/;
    at the top only the architecture's own test and conftest.py."""
    tests = REPO / "tests"
    packages = {"prolog", "sim", "classifier", "server", "tools", "support",
                *(f"{top}/{p.name}" for top in ("server", "tools") for p in (REPO / top).iterdir()
                  if (p / "__init__.py").is_file() or (p.is_dir() and any(p.glob("*.py"))))}
    wrong = [str(path.relative_to(tests)) for path in sorted(tests.rglob("test_*.py"))
             if path.parent != tests and str(path.parent.relative_to(tests)) not in packages]
    top = sorted(p.name for p in tests.glob("*.py")
                 if p.name not in ("test_architecture.py", "conftest.py", "__init__.py"))
    assert not wrong and not top, f"tests or helpers out of place: {wrong + top}"


MAX_DOCSTRING_LINES = 15  # what a module is for and the one reason a reader needs


def _docstring_lines(path: Path) -> int:
    """The module docstring's lines in the file, its quotes' lines included."""
    body = ast.parse(path.read_text()).body
    first = body[0] if body else None
    if isinstance(first, ast.Expr) and isinstance(first.value, ast.Constant) \
            and isinstance(first.value.value, str):
        return first.end_lineno - first.lineno + 1
    return 0


def test_no_module_docstring_is_longer_than_a_paragraph_or_two():
    files = [p for package in (*PACKAGES, "tests") for p in (REPO / package).rglob("*.py")]
    long = [f"{p.relative_to(REPO)}: {n} lines" for p in sorted(files)
            if (n := _docstring_lines(p)) > MAX_DOCSTRING_LINES]
    assert not long, f"module docstrings over {MAX_DOCSTRING_LINES} lines:\n" + "\n".join(long)


def test_no_prolog_file_is_longer_than_a_sitting():
    long = [f"{p.relative_to(REPO)}: {n} lines" for p in sorted((REPO / "prolog").rglob("*.pl"))
            if (n := len(p.read_text().splitlines())) > MAX_LINES]
    assert not long, f"over {MAX_LINES} lines:\n" + "\n".join(long)


def test_every_error_class_derives_from_the_one_root():
    """sim/errors.py's QboError is the root of every exception the packages define."""
    import importlib
    import inspect

    from sim.errors import QboError

    wrong = []
    for name, path in sorted(_modules().items()):
        tree = ast.parse(path.read_text())
        classes = [node.name for node in tree.body if isinstance(node, ast.ClassDef)]
        if not classes or not any(word in path.read_text() for word in ("Error", "Exception")):
            continue
        try:
            module = importlib.import_module(name)
        except ImportError:  # a module that needs ROS where there is none
            continue
        wrong += [f"{name}.{cls}" for cls in classes
                  if inspect.isclass(getattr(module, cls, None))
                  and issubclass(getattr(module, cls), BaseException)
                  and not issubclass(getattr(module, cls), QboError)]
    assert not wrong, "exceptions outside QboError's tree: " + ", ".join(wrong)


def test_the_repository_stands_on_its_own():
    """No tracked file points outside the repository (the folder beside a checkout), and
    the Prolog throws SWI-Prolog's error(Formal, Context) terms, not bare ones."""
    import subprocess

    tracked = subprocess.run(["git", "ls-files"], cwd=REPO, capture_output=True, text=True,
                             check=True).stdout.split()
    outside, bare = [], []
    for name in tracked:
        path = REPO / name
        try:
            text = path.read_text()
        except (UnicodeDecodeError, OSError):
            continue
        outside += [name] if "../" + "shared" in text else []
        bare += [name] if path.suffix in (".pl", ".plt") and "throw(qbo_" + "error(" in text \
            else []
    assert not outside and not bare, f"a path outside in {outside}; bare throws in {bare}"
