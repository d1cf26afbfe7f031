"""Test-wide settings: every test run gets its own ROS graph.

``ROS_DOMAIN_ID`` is derived from this pytest process id (so two parallel runs on one machine pick
different domains) and discovery is limited to localhost. The variables are set in ``os.environ``
before any rclpy context exists, so child processes started by tests inherit them.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

import pytest

# Domain ids 1..100 are valid for Fast DDS on Linux without port clashes; 0 (the default) is avoided.
_DOMAIN_ID = str(1 + os.getpid() % 100)
os.environ["ROS_DOMAIN_ID"] = os.environ.get("FEATURE4IRL_TEST_DOMAIN_ID", _DOMAIN_ID)
os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
os.environ.pop("ROS_STATIC_PEERS", None)
os.environ.setdefault("PYTHONUNBUFFERED", "1")

TESTS_DIR = Path(__file__).resolve().parent
sys.path.insert(0, str(TESTS_DIR))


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
