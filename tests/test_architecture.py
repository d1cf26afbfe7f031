"""The layer rules of docs/architecture.md, checked on every module's imports (top level and inside functions)."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

import feature4irl_ros

PACKAGE_DIR = Path(feature4irl_ros.__file__).parent
LAYERS = ("core", "msgs", "bags", "nodes", "cli")
# layer -> project layers it must not import
FORBIDDEN = {
    "core": {"msgs", "bags", "nodes", "cli"},
    "msgs": {"bags", "nodes", "cli"},
    "bags": {"nodes", "cli"},
    "nodes": {"cli"},
}
RCLPY_ALLOWED = {"nodes", "cli"}
RCLPY_ALLOWED_MODULES = {"bags/play.py"}  # replays a bag onto topics, so it publishes


def imported_modules(source: str) -> set[str]:
    """Absolute module names imported anywhere in ``source`` (relative imports are left out)."""
    names: set[str] = set()
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Import):
            names.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names.add(node.module)
            names.update(f"{node.module}.{alias.name}" for alias in node.names)
    return names


def violations(relative: str, source: str) -> list[str]:
    """What ``relative`` (``layer/module.py``) imports against the rules."""
    layer = relative.split("/")[0] if "/" in relative else ""
    found = []
    for name in sorted(imported_modules(source)):
        parts = name.split(".")
        if parts[0] == "feature4irl_ros" and len(parts) > 1 and parts[1] in FORBIDDEN.get(layer, set()):
            found.append(f"{relative} imports {name} (layer {layer} must not import {parts[1]})")
        if parts[0] == "rclpy" and layer not in RCLPY_ALLOWED and relative not in RCLPY_ALLOWED_MODULES:
            found.append(f"{relative} imports {name} (only nodes/, cli/ and bags/play.py use rclpy)")
    return found


def package_modules() -> list[Path]:
    return sorted(PACKAGE_DIR.rglob("*.py"))


def test_layers_import_only_downwards() -> None:
    problems = [problem for path in package_modules()
                for problem in violations(path.relative_to(PACKAGE_DIR).as_posix(), path.read_text())]
    assert not problems, "\n".join(problems)


def test_no_module_finds_files_relative_to_itself() -> None:
    offenders = [path.relative_to(PACKAGE_DIR).as_posix() for path in package_modules()
                 if "__file__" in path.read_text()]
    assert not offenders, f"use feature4irl_ros.locate instead of __file__ in {offenders}"


@pytest.mark.parametrize(("relative", "source", "expected"), [
    ("core/x.py", "import rclpy\n", "only nodes/"),
    ("core/x.py", "def f():\n    from feature4irl_ros.bags import reader\n", "must not import bags"),
    ("bags/x.py", "from feature4irl_ros.nodes import qos\n", "must not import nodes"),
    ("msgs/x.py", "from rclpy.node import Node\n", "only nodes/"),
])
def test_the_rules_catch_a_violation(relative: str, source: str, expected: str) -> None:
    assert any(expected in problem for problem in violations(relative, source))


@pytest.mark.parametrize(("relative", "source"), [
    ("nodes/x.py", "import rclpy\nfrom feature4irl_ros.core.demos import Demonstrations\n"),
    ("bags/play.py", "import rclpy\n"),
    ("cli/x.py", "from feature4irl_ros.nodes import qos\n"),
])
def test_the_rules_allow_what_the_layers_may_do(relative: str, source: str) -> None:
    assert violations(relative, source) == []
