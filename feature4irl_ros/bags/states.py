"""State vectors from standard ROS 2 message types (bags not made by this project)."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import NDArray

from feature4irl_ros.msgs.typestore import typestore

from .errors import BagError
from .source import Bag

ENV_STATE = "feature4irl_msgs/msg/EnvState"


def _joint_state(msg: Any) -> tuple[NDArray[np.float64], list[str]]:
    names = list(msg.name)
    position = np.asarray(msg.position, dtype=np.float64)
    velocity = np.asarray(msg.velocity, dtype=np.float64)
    labels = [f"{n}.position" for n in names[:len(position)]] + [f"{n}.velocity" for n in names[:len(velocity)]]
    return np.concatenate([position, velocity]), labels


def _multi_array(msg: Any) -> tuple[NDArray[np.float64], list[str]]:
    return np.asarray(msg.data, dtype=np.float64), []


_ODOM_NAMES = [f"pose.position.{a}" for a in "xyz"] + [f"pose.orientation.{a}" for a in "xyzw"] + \
    [f"twist.linear.{a}" for a in "xyz"] + [f"twist.angular.{a}" for a in "xyz"]


def _odometry(msg: Any) -> tuple[NDArray[np.float64], list[str]]:
    p, o = msg.pose.pose.position, msg.pose.pose.orientation
    lin, ang = msg.twist.twist.linear, msg.twist.twist.angular
    values = [p.x, p.y, p.z, o.x, o.y, o.z, o.w, lin.x, lin.y, lin.z, ang.x, ang.y, ang.z]
    return np.array(values, dtype=np.float64), list(_ODOM_NAMES)


EXTRACTORS: dict[str, Callable[[Any], tuple[NDArray[np.float64], list[str]]]] = {
    "sensor_msgs/msg/JointState": _joint_state,
    "std_msgs/msg/Float64MultiArray": _multi_array,
    "std_msgs/msg/Float32MultiArray": _multi_array,
    "nav_msgs/msg/Odometry": _odometry,
}
SUPPORTED_STATE_TYPES = (ENV_STATE, *EXTRACTORS)


def foreign_states(bag: Bag, topic: str) -> tuple[NDArray[np.int64], NDArray[np.float64], tuple[str, ...]]:
    """``(times_ns (N,), states (N, d), state names)`` of ``topic`` of a standard state type.

    JointState gives positions then velocities (joints in the first message's order; later messages
    with the same joints in another order are reordered). Raises BagError on varying sizes.
    """
    msgtype = bag.topics()[topic].msgtype
    extract = EXTRACTORS.get(msgtype)
    if extract is None:
        raise BagError(f"{bag.path}: state topic {topic} has message type {msgtype}, which cannot be turned into "
                       f"a state vector; supported types: {', '.join(SUPPORTED_STATE_TYPES)}. Pick another "
                       f"topic ({bag.describe_topics()}) or republish the state as std_msgs/msg/Float64MultiArray")
    store = typestore()
    if msgtype not in store.types:
        raise BagError(f"{bag.path}: unknown message type {msgtype} on {topic}")
    times: list[int] = []
    rows: list[NDArray[np.float64]] = []
    names: list[str] = []
    first_joints: list[str] | None = None
    messages = bag.read({topic})
    for data, log_time in zip(messages.payloads, messages.log_time.tolist(), strict=True):
        msg: Any = store.deserialize_cdr(data, msgtype)
        vector, labels = extract(msg)
        if msgtype == "sensor_msgs/msg/JointState":
            joints = list(msg.name)
            if first_joints is None:
                first_joints = joints
            elif joints != first_joints and sorted(joints) == sorted(first_joints) and \
                    len(msg.position) == len(joints):
                order = [joints.index(j) for j in first_joints]
                n = len(joints)
                parts = [vector[:n][order]]
                if len(vector) > n:
                    parts.append(vector[n:][order])
                vector = np.concatenate(parts)
        if rows and len(vector) != len(rows[0]):
            raise BagError(
                f"{bag.path}: state vectors on {topic} vary in size: message 0 has {len(rows[0])} values, "
                f"message {len(rows)} (t={log_time} ns) has {len(vector)}. Record one fixed "
                "layout (for JointState: every joint, with velocities, in every message)"
            )
        if not rows:
            names = labels
        rows.append(vector)
        times.append(log_time)
    if not rows:
        raise BagError(f"{bag.path}: topic {topic} has no readable messages; topics: {bag.describe_topics()}")
    states = np.stack(rows)
    if states.shape[1] == 0:
        raise BagError(f"{bag.path}: messages on {topic} carry no values (empty state vectors)")
    if len(names) != states.shape[1]:
        names = [f"s{i}" for i in range(states.shape[1])]
    return np.array(times, dtype=np.int64), states, tuple(names)
