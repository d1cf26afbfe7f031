"""Bags not made by this project (written here with rosbags directly, as `ros2 bag record` would)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import Stores, get_typestore

from feature4irl_ros.bags.errors import BagError
from feature4irl_ros.bags.reader import read_demonstrations

STORE = get_typestore(Stores.ROS2_JAZZY)
T = STORE.types


def header(t_ns: int) -> Any:
    return T["std_msgs/msg/Header"](stamp=T["builtin_interfaces/msg/Time"](sec=t_ns // 10**9, nanosec=t_ns % 10**9),
                                    frame_id="base")


def joint_state(t_ns: int, names: list[str], pos: list[float], vel: list[float]) -> Any:
    return T["sensor_msgs/msg/JointState"](header=header(t_ns), name=names, position=np.array(pos),
                                           velocity=np.array(vel), effort=np.array([], dtype=np.float64))


def write_raw(path: Path, messages: list[tuple[str, str, int, Any]]) -> Path:
    """``messages``: (topic, type, time ns, rosbags message), written with plain rosbags."""
    with Writer(path, version=9, storage_plugin=StoragePlugin.MCAP) as writer:
        conns: dict[str, Any] = {}
        for topic, msgtype, t, msg in messages:
            if topic not in conns:
                conns[topic] = writer.add_connection(topic, msgtype, typestore=STORE)
            writer.write(conns[topic], t, STORE.serialize_cdr(msg, msgtype))
    return path


def arm_bag(path: Path, *, lengths: tuple[int, ...] = (4, 6, 5), gap_ns: int = 2 * 10**9) -> Path:
    """A 2-joint arm at 100 Hz: episodes separated by ``gap_ns`` pauses and ended by /episode_end."""
    msgs = []
    t = 10**9
    names = ["shoulder", "elbow"]
    for ep, n in enumerate(lengths):
        for k in range(n):
            # Later episodes publish the joints in the other order: the reader must reorder them.
            order = names if ep % 2 == 0 else names[::-1]
            value = {"shoulder": (ep + 0.1 * k, -1.0 * k), "elbow": (10.0 + k, 0.5 * ep)}
            msgs.append(("/joint_states", "sensor_msgs/msg/JointState", t,
                         joint_state(t, order, [value[j][0] for j in order], [value[j][1] for j in order])))
            t += 10**7
        msgs.append(("/episode_end", "std_msgs/msg/Empty", t - 5 * 10**6, T["std_msgs/msg/Empty"]()))
        t += gap_ns
    msgs.append(("/chatter", "std_msgs/msg/String", t, T["std_msgs/msg/String"](data="bye")))
    return write_raw(path, msgs)


def expected_arm_states(ep: int, n: int) -> np.ndarray:
    k = np.arange(n, dtype=np.float64)
    return np.stack([ep + 0.1 * k, 10.0 + k, -1.0 * k, np.full(n, 0.5 * ep)], axis=1)


@pytest.mark.parametrize("split", ["topic", "gap"])
def test_joint_state_bag_reads_into_episodes(tmp_path: Path, split: str) -> None:
    bag = arm_bag(tmp_path / "arm")
    kwargs: dict[str, Any] = {"episode_topic": "/episode_end"} if split == "topic" else {"gap_s": 0.5}
    demos = read_demonstrations(bag, **kwargs)  # the only JointState topic is picked automatically
    assert demos.state_names == ("shoulder.position", "elbow.position", "shoulder.velocity", "elbow.velocity")
    assert list(demos.lengths) == [4, 6, 5] and demos.state_dim == 4 and demos.env_id == ""
    for ep, episode in enumerate(demos):
        np.testing.assert_allclose(episode.states, expected_arm_states(ep, episode.length))
        assert episode.actions is None and episode.rewards is None


def test_joint_state_bag_without_split_is_one_episode_and_trailing_states_are_dropped(tmp_path: Path) -> None:
    bag = arm_bag(tmp_path / "arm")
    assert list(read_demonstrations(bag, state_topic="/joint_states").lengths) == [15]
    msgs = [("/js", "sensor_msgs/msg/JointState", t, joint_state(t, ["a"], [float(t)], [0.0])) for t in range(1, 8)]
    msgs.insert(3, ("/done", "std_msgs/msg/Empty", 3, T["std_msgs/msg/Empty"]()))
    demos = read_demonstrations(write_raw(tmp_path / "b", msgs), episode_topic="/done")
    assert list(demos.lengths) == [3]  # states after the last marker are not an ended episode
    assert "after the last /done" in demos.metadata["dropped_episodes"][0]


def test_float64_multiarray_and_odometry_states(tmp_path: Path) -> None:
    arr = [("/state", "std_msgs/msg/Float64MultiArray", t,
            T["std_msgs/msg/Float64MultiArray"](layout=T["std_msgs/msg/MultiArrayLayout"](dim=[], data_offset=0),
                                                data=np.array([t, 2.0 * t, -t], dtype=np.float64)))
           for t in [1, 2, 3, 10**10, 10**10 + 1]]
    demos = read_demonstrations(write_raw(tmp_path / "arr", arr), gap_s=1.0)
    assert list(demos.lengths) == [3, 2]
    np.testing.assert_array_equal(demos.episodes[1].states[:, 1], [2e10, 2e10 + 2])

    point = T["geometry_msgs/msg/Point"](x=1.0, y=2.0, z=3.0)
    quat = T["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=0.0, w=1.0)
    twist = T["geometry_msgs/msg/Twist"](linear=T["geometry_msgs/msg/Vector3"](x=4.0, y=5.0, z=6.0),
                                         angular=T["geometry_msgs/msg/Vector3"](x=7.0, y=8.0, z=9.0))
    odom = T["nav_msgs/msg/Odometry"](
        header=header(1), child_frame_id="base",
        pose=T["geometry_msgs/msg/PoseWithCovariance"](pose=T["geometry_msgs/msg/Pose"](position=point,
                                                                                        orientation=quat),
                                                       covariance=np.zeros(36)),
        twist=T["geometry_msgs/msg/TwistWithCovariance"](twist=twist, covariance=np.zeros(36)))
    demos = read_demonstrations(write_raw(tmp_path / "odom", [("/odom", "nav_msgs/msg/Odometry", t, odom)
                                                               for t in range(1, 4)]), state_topic="/odom")
    assert demos.state_dim == 13 and demos.state_names[0] == "pose.position.x"
    np.testing.assert_array_equal(demos.episodes[0].states[0], [1, 2, 3, 0, 0, 0, 1, 4, 5, 6, 7, 8, 9])


def test_joint_state_of_varying_size_is_an_error(tmp_path: Path) -> None:
    msgs = [("/js", "sensor_msgs/msg/JointState", 1, joint_state(1, ["a", "b"], [1.0, 2.0], [0.0, 0.0])),
            ("/js", "sensor_msgs/msg/JointState", 2, joint_state(2, ["a", "b"], [1.0, 2.0], []))]
    with pytest.raises(BagError, match=r"/js vary in size: message 0 has 4 values, message 1 .* has 2"):
        read_demonstrations(write_raw(tmp_path / "b", msgs))


def test_ambiguous_or_unusable_state_topic(tmp_path: Path) -> None:
    msgs = [("/a", "sensor_msgs/msg/JointState", 1, joint_state(1, ["a"], [1.0], [])),
            ("/b", "sensor_msgs/msg/JointState", 2, joint_state(2, ["a"], [1.0], []))]
    with pytest.raises(BagError, match=r"several state topic candidates.*state_topic="):
        read_demonstrations(write_raw(tmp_path / "two", msgs))
    chat = [("/chatter", "std_msgs/msg/String", 1, T["std_msgs/msg/String"](data="x"))]
    with pytest.raises(BagError, match=r"/chatter has message type std_msgs/msg/String.*supported types"):
        read_demonstrations(write_raw(tmp_path / "chat", chat), state_topic="/chatter")
