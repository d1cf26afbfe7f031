"""Message definitions from ``msg_defs/`` registered in a rosbags typestore (no rclpy needed).

The ``.msg`` files are the single source of truth: the compiled ``feature4irl_msgs`` package is built
from them by ``tools/setup.sh`` (or colcon), and this module registers the very same files with
rosbags for bag I/O.
"""

from __future__ import annotations

import functools
import os
import sys
from pathlib import Path

from rosbags.typesys import Stores, get_types_from_msg, get_typestore
from rosbags.typesys.store import Typestore

MSG_PACKAGE = "feature4irl_msgs"
MSG_NAMES = ("Action", "EnvState", "EpisodeSummary", "FeatureSet", "IrlStatus", "RewardWeights")


def msg_dir() -> Path:
    """Directory holding the ``.msg`` files.

    Looked up in order: ``$FEATURE4IRL_MSG_DIR``; ``msg_defs/feature4irl_msgs/msg`` of the source
    checkout this module runs from; ``<prefix>/share/feature4irl_msgs/msg`` of an installed package.
    """
    candidates: list[Path] = []
    if os.environ.get("FEATURE4IRL_MSG_DIR"):
        candidates.append(Path(os.environ["FEATURE4IRL_MSG_DIR"]))
    candidates.append(Path(__file__).resolve().parent.parent / "msg_defs" / MSG_PACKAGE / "msg")
    candidates.append(Path(sys.prefix) / "share" / MSG_PACKAGE / "msg")
    for prefix in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep):
        if prefix:
            candidates.append(Path(prefix) / "share" / MSG_PACKAGE / "msg")
    for candidate in candidates:
        if (candidate / "EnvState.msg").is_file():
            return candidate
    searched = ", ".join(str(c) for c in candidates)
    raise FileNotFoundError(
        f"feature4irl_msgs .msg files not found (searched {searched}); run tools/setup.sh, "
        "or set FEATURE4IRL_MSG_DIR to msg_defs/feature4irl_msgs/msg"
    )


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
