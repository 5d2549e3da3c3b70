"""The house rules on imports: domain code imports no middleware, and imports point one way
(app -> trees -> skills -> modalities)."""

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
MIDDLEWARE = {"rospy", "actionlib", "tf2_ros", "roslaunch", "rosgraph", "genpy"}
# package -> packages it must not import
FORBIDDEN = {
    "modalities": {"app", "trees", "skills"},
    "skills": {"app", "trees"},
    "trees": {"app"},
}


def modules_imported(path: Path) -> set[str]:
    """The modules ``path`` imports absolutely, dotted as written."""
    tree = ast.parse(path.read_text(), str(path))
    names = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names |= {a.name for a in node.names}
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names.add(node.module)
    return names


def imports(path: Path) -> set[str]:
    """The top-level packages ``path`` imports."""
    return {m.split(".")[0] for m in modules_imported(path)}


@pytest.mark.parametrize("package", sorted(FORBIDDEN))
def test_domain_packages_import_no_middleware_and_point_one_way(package):
    files = list((ROOT / package).rglob("*.py"))
    assert files, f"{package}/ has no modules"
    for path in files:
        found = imports(path)
        assert not found & MIDDLEWARE, f"{path} imports {found & MIDDLEWARE}"
        assert not found & FORBIDDEN[package], f"{path} imports {found & FORBIDDEN[package]}"


def test_ros_code_lives_only_in_app_ros():
    messages = {
        "std_msgs",
        "geometry_msgs",
        "sensor_msgs",
        "visualization_msgs",
        "actionlib_msgs",
        "pointing_cell_msgs",
    }
    for path in ROOT.rglob("*.py"):
        ros_tests = path.parent == ROOT / "tests" and (
            path.name.startswith("test_ros") or path.name == "ros_support.py"
        )
        if ".venv" in path.parts or path.is_relative_to(ROOT / "app" / "ros") or ros_tests:
            continue
        found = imports(path) & (MIDDLEWARE | messages)
        assert not found, f"{path} imports {found}: ROS code belongs in app/ros/"


# app/'s own order, bottom up: a module imports from its own package and the layers below it,
# never from a peer or from above (app/X.py counts as package X).
APP_LAYERS = (
    {"errors"},  # the one error path for what the user gave
    {"cell"},  # the cell file, assembled
    {"runtime"},  # the decision layer's builder, live sources, recording, the tick loop
    {"viewer", "sim"},  # the live viewer; the simulated cell, sessions, scenarios, replay
    {"evaluation", "bench", "training"},  # what runs simulated sessions to measure or learn
    {"ros"},  # the ROS nodes
    {"cli"},  # the command line
)


def _app_unit(path: Path) -> str:
    return path.relative_to(ROOT / "app").parts[0].removesuffix(".py")


def _rank(unit: str) -> int:
    return next(k for k, layer in enumerate(APP_LAYERS) if unit in layer)


def test_every_package_of_app_has_its_place_in_the_order():
    units = {_app_unit(p) for p in (ROOT / "app").rglob("*.py")} - {"__init__", "__main__"}
    placed = set().union(*APP_LAYERS)
    assert units == placed, f"not in APP_LAYERS: {sorted(units - placed)}; gone: {sorted(placed - units)}"


@pytest.mark.parametrize("layer", sorted(set().union(*APP_LAYERS)))
def test_app_imports_point_down_its_order(layer):
    files = [p for p in (ROOT / "app").rglob("*.py") if _app_unit(p) == layer]
    assert files
    for path in files:
        for module in modules_imported(path):
            parts = module.split(".")
            if parts[0] != "app" or len(parts) < 2 or parts[1] == layer:
                continue
            assert _rank(parts[1]) < _rank(layer), (
                f"{path.relative_to(ROOT)} imports {module}: {parts[1]} is not below {layer} in APP_LAYERS"
            )


def _module_name(path: Path) -> str:
    parts = path.relative_to(ROOT).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def test_no_module_imports_itself_back_through_others():
    """No circle among the project's modules (lazy imports inside functions count too)."""
    paths = {_module_name(p): p for top in ("app", "trees", "skills", "modalities") for p in (ROOT / top).rglob("*.py")}
    graph: dict[str, set[str]] = {}
    for name, path in paths.items():
        found = set()
        for node in ast.walk(ast.parse(path.read_text(), str(path))):
            if isinstance(node, ast.Import):
                found |= {a.name for a in node.names}
            elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
                found |= {node.module} | {f"{node.module}.{a.name}" for a in node.names}
        graph[name] = {m for m in found if m in paths and m != name}
    done: set[str] = set()

    def visit(name: str, trail: list[str]) -> None:
        if name in trail:
            circle = [*trail[trail.index(name) :], name]
            pytest.fail(f"an import circle: {' -> '.join(circle)}")
        if name in done:
            return
        for other in sorted(graph[name]):
            visit(other, [*trail, name])
        done.add(name)

    for name in sorted(graph):
        visit(name, [])


@pytest.mark.parametrize("package", ["modalities", "skills", "trees"])
def test_the_subpackages_of_a_domain_layer_import_each_other_one_way(package):
    arrows = set()
    for path in (ROOT / package).rglob("*.py"):
        unit = path.relative_to(ROOT / package).parts[0].removesuffix(".py")
        for module in modules_imported(path):
            parts = module.split(".")
            if parts[0] == package and len(parts) > 1 and parts[1] != unit:
                arrows.add((unit, parts[1]))
    both = sorted((a, b) for a, b in arrows if (b, a) in arrows and a < b)
    assert not both, f"{package}/: these import each other: {both}"
