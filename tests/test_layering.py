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
        if ".venv" in path.parts or path.is_relative_to(ROOT / "app" / "ros") or path.name == "test_ros.py":
            continue
        found = imports(path) & (MIDDLEWARE | messages)
        assert not found, f"{path} imports {found}: ROS code belongs in app/ros/"


def test_the_error_path_is_at_the_bottom_of_app_and_nothing_below_the_cli_imports_it():
    assert "app" not in imports(ROOT / "app" / "errors.py")
    for layer in ("runtime", "sim", "ros", "viewer", "evaluation", "training"):
        for path in (ROOT / "app" / layer).rglob("*.py"):
            up = {m for m in modules_imported(path) if m == "app.cli" or m.startswith("app.cli.")}
            assert not up, f"{path} imports {up}: the command line is above {layer}/"
