"""Message definitions from ``msg_defs/`` registered in a rosbags typestore (no rclpy needed).

The ``.msg`` files are the single source of truth: the compiled ``feature4irl_msgs`` package is built
from them by ``tools/setup.sh`` (or colcon), and this module registers the very same files with
rosbags for bag I/O.
"""

from __future__ import annotations

import functools

from rosbags.typesys import Stores, get_types_from_msg, get_typestore
from rosbags.typesys.store import Typestore

from feature4irl_ros.locate import MSG_PACKAGE, msg_dir

MSG_NAMES = ("Action", "EnvState", "EpisodeSummary", "FeatureSet", "IrlStatus", "RewardWeights")


def type_name(name: str) -> str:
    """Full rosbags/ROS 2 type name of one of this project's messages, e.g. ``feature4irl_msgs/msg/EnvState``."""
    return f"{MSG_PACKAGE}/msg/{name}"


@functools.cache
def typestore() -> Typestore:
    """A ROS 2 Jazzy typestore with every ``feature4irl_msgs`` message registered from ``msg_defs/``."""
    store = get_typestore(Stores.ROS2_JAZZY)
    directory = msg_dir()
    types = {}
    for name in MSG_NAMES:
        text = (directory / f"{name}.msg").read_text()
        types.update(get_types_from_msg(text, type_name(name)))
    store.register(types)
    return store
