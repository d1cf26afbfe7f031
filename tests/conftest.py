"""Test-wide settings: every test run gets its own ROS graph.

``ROS_DOMAIN_ID`` is derived from this pytest process id (so two parallel runs on one machine pick
different domains) and discovery is limited to localhost. The variables are set in ``os.environ``
before any rclpy context exists, so child processes started by tests inherit them.
"""

from __future__ import annotations

import os
import sys
import time
from importlib.metadata import entry_points
from pathlib import Path

import pytest

# Domain ids 1..100 are valid for Fast DDS on Linux without port clashes; 0 (the default) is avoided.
# Under pytest-xdist each of the n workers owns a block of 100 // n ids: its tests' domain and the private
# domains its pipelines pick (FEATURE4IRL_DOMAIN_IDS) never meet another worker's.
_WORKER = int(os.environ.get("PYTEST_XDIST_WORKER", "gw0").removeprefix("gw"))
_BLOCK = 100 // int(os.environ.get("PYTEST_XDIST_WORKER_COUNT", "1"))
_FIRST_ID = 1 + _WORKER * _BLOCK
_DOMAIN_ID = str(_FIRST_ID + os.getpid() % _BLOCK)
os.environ["ROS_DOMAIN_ID"] = os.environ.get("FEATURE4IRL_TEST_DOMAIN_ID", _DOMAIN_ID)
if "PYTEST_XDIST_WORKER" in os.environ:
    os.environ["FEATURE4IRL_DOMAIN_IDS"] = f"{_FIRST_ID}-{_FIRST_ID + _BLOCK - 1}"
os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
os.environ.pop("ROS_STATIC_PEERS", None)
os.environ.setdefault("PYTHONUNBUFFERED", "1")
# Every process this run starts inherits the marker, so a node a test leaves running can be found.
_RUN_MARKER = f"FEATURE4IRL_TEST_RUN={os.getpid()}"
os.environ["FEATURE4IRL_TEST_RUN"] = str(os.getpid())
# the package's console scripts (simulator, expert, selector, irl, feature4irl), as setup.py declares them
_NODE_SCRIPTS = frozenset(ep.name for ep in entry_points(group="console_scripts")
                          if ep.value.startswith("feature4irl_ros"))

TESTS_DIR = Path(__file__).resolve().parent
sys.path.insert(0, str(TESTS_DIR))
from helpers.processes import is_alive  # noqa: E402  (needs the path above)


@pytest.fixture(scope="session")
def ros_domain_id() -> int:
    """The ROS domain id every process of this test run uses."""
    return int(os.environ["ROS_DOMAIN_ID"])


@pytest.fixture()
def rclpy_context():
    """An initialised rclpy context for the test, shut down afterwards."""
    import rclpy
    from rclpy.context import Context

    context = Context()
    rclpy.init(context=context)
    try:
        yield context
    finally:
        context.try_shutdown()


def _leaked_node_processes() -> list[str]:
    """Command lines of this run's ROS node, CLI and rclpy script processes still alive (zombies excluded)."""
    leaked = []
    for proc in Path("/proc").iterdir():
        if not proc.name.isdigit() or int(proc.name) == os.getpid():
            continue
        try:
            if _RUN_MARKER.encode() not in (proc / "environ").read_bytes().split(b"\0"):
                continue
            if not is_alive(proc.name):
                continue
            argv = (proc / "cmdline").read_bytes().rstrip(b"\0").split(b"\0")
        except OSError:  # it exited while we looked, or is not ours to read
            continue
        words = [a.decode(errors="replace") for a in argv]
        # a node script, `python -m feature4irl_ros...`, or a `python -c` script that uses rclpy
        if any(Path(w).name in _NODE_SCRIPTS for w in words[:2]) or any("feature4irl_ros" in w or "rclpy" in w
                                                                       for w in words[1:3]):
            leaked.append(f"pid {proc.name}: {b' '.join(argv).decode(errors='replace')}")
    return leaked


@pytest.fixture(autouse=True)
def no_leaked_nodes():
    """Fails the test that leaves a node process running: it would join later tests' ROS graphs."""
    yield
    deadline = time.monotonic() + 10
    while (leaked := _leaked_node_processes()) and time.monotonic() < deadline:
        time.sleep(0.2)
    assert not leaked, "this test left node processes running:\n" + "\n".join(leaked)
