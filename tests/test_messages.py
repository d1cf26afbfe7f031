"""The feature4irl_msgs interfaces: real DDS between processes, rosbags typestore from msg_defs/."""

from __future__ import annotations

import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from helpers.msg_samples import (
    ALL_MESSAGES,
    rclpy_class,
    rclpy_to_dict,
    rosbags_to_dict,
    same,
    sample_dict,
    to_rclpy,
    to_rosbags,
)
from helpers.processes import read_until

from feature4irl_ros.msgs.typestore import msg_dir, type_name, typestore

REPO = Path(__file__).resolve().parents[1]


def test_msg_files_are_the_ones_built() -> None:
    on_disk = sorted(p.stem for p in msg_dir().glob("*.msg"))
    assert on_disk == sorted(ALL_MESSAGES)
    cmake = (REPO / "msg_defs" / "feature4irl_msgs" / "CMakeLists.txt").read_text()
    assert sorted(re.findall(r'"msg/(\w+)\.msg"', cmake)) == on_disk
    assert msg_dir().resolve() == (REPO / "msg_defs" / "feature4irl_msgs" / "msg").resolve()


def test_every_field_is_documented() -> None:
    for path in msg_dir().glob("*.msg"):
        lines = path.read_text().splitlines()
        for i, line in enumerate(lines):
            if line.strip() and not line.startswith("#"):
                assert i > 0 and lines[i - 1].startswith("#"), f"{path.name}: field '{line}' has no comment line"


@pytest.mark.parametrize("name", ALL_MESSAGES)
def test_rosbags_round_trip_and_rclpy_wire_compatibility(name: str) -> None:
    """The typestore built from msg_defs/ round-trips, and its CDR is the compiled class's CDR.

    Bytes are compared through each side's decoder, not byte for byte: Fast CDR leaves alignment
    padding uninitialised, rosbags zeroes it.
    """
    from rclpy.serialization import deserialize_message, serialize_message

    store = typestore()
    values = sample_dict(name, seed=7)
    cdr = store.serialize_cdr(to_rosbags(name, values), type_name(name))
    assert same(rosbags_to_dict(store.deserialize_cdr(cdr, type_name(name))), values)
    assert same(rclpy_to_dict(deserialize_message(bytes(cdr), rclpy_class(name))), values)
    rclpy_bytes = serialize_message(to_rclpy(name, values))
    assert len(rclpy_bytes) == len(cdr)
    assert same(rosbags_to_dict(store.deserialize_cdr(rclpy_bytes, type_name(name))), values)


@pytest.mark.parametrize("name", ALL_MESSAGES)
def test_rosbags_fields_match_compiled_class(name: str) -> None:
    store = typestore()
    bag_fields = [f for f in store.types[type_name(name)].__dataclass_fields__ if f != "__msgtype__"]
    assert bag_fields == list(rclpy_class(name).get_fields_and_field_types())
    assert store.types[type_name(name)].__msgtype__ == type_name(name)


def test_domain_is_isolated(ros_domain_id: int) -> None:
    assert os.environ["ROS_DOMAIN_ID"] == str(ros_domain_id) != "0"
    assert os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] == "LOCALHOST"


def test_every_message_crosses_processes_over_dds(rclpy_context) -> None:
    """A child process publishes each type; this process receives each with every field intact."""
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

    seed = 11
    qos = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)
    child = subprocess.Popen([sys.executable, str(Path(__file__).parent / "helpers" / "publish_samples.py"), str(seed)],
                             stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    node = rclpy.create_node("sample_listener", context=rclpy_context)
    received: dict[str, object] = {}
    try:
        for name in ALL_MESSAGES:
            node.create_subscription(rclpy_class(name), f"/test/{name}",
                                     lambda msg, n=name: received.setdefault(n, msg), qos)
        executor = SingleThreadedExecutor(context=rclpy_context)
        executor.add_node(node)
        deadline = time.monotonic() + 30
        while len(received) < len(ALL_MESSAGES) and time.monotonic() < deadline and child.poll() is None:
            executor.spin_once(timeout_sec=0.1)
        executor.shutdown()
        # the last message can arrive before the child's publish() returns: interrupt it only once it
        # says it is done, so the test checks delivery, not a SIGINT in the middle of publishing
        said = read_until(child, "published", timeout=20)
    finally:
        child.send_signal(signal.SIGINT)
        try:
            rest, _ = child.communicate(timeout=20)
        except subprocess.TimeoutExpired:
            child.kill()
            rest = child.communicate()[0] + "\n[the child did not exit within 20 s of SIGINT]"
        node.destroy_node()
    output = said + rest
    missing = set(ALL_MESSAGES) - set(received)
    assert not missing, f"missing {missing}; child said:\n{output}"
    for name, msg in received.items():
        assert same(rclpy_to_dict(msg), sample_dict(name, seed)), name
    assert child.returncode == 0, output
