"""CDR bytes of single EnvState/Action messages, for the nodes until they publish typed rclpy messages.

Serialised by the typestore (rosbags' ``serialize_cdr``), so no byte layout is written here. Delete
this module once ``feature4irl_ros/nodes`` no longer imports it.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from feature4irl_ros.msgs.typestore import type_name, typestore


def _header(stamp_ns: int, frame_id: bytes) -> Any:
    types = typestore().types
    sec, nanosec = divmod(int(stamp_ns), 1_000_000_000)
    return types["std_msgs/msg/Header"](stamp=types["builtin_interfaces/msg/Time"](sec=sec, nanosec=nanosec),
                                        frame_id=frame_id.decode())


def encode_env_state(
    *, stamp_ns: int, env_id: bytes, episode: int, step: int, observation: Sequence[float], action: Sequence[float],
    reward: float, reset_seed: int, terminated: bool, truncated: bool, learned_reward: float = float("nan"),
    feature_set_id: bytes = b"", frame_id: bytes = b"",
) -> bytes:
    """CDR bytes of one ``feature4irl_msgs/msg/EnvState`` (strings given as UTF-8 bytes)."""
    store = typestore()
    msg = store.types[type_name("EnvState")](
        header=_header(stamp_ns, frame_id), env_id=env_id.decode(), episode=episode, step=step,
        observation=np.asarray(observation, dtype=np.float64), action=np.asarray(action, dtype=np.float64),
        reward=reward, learned_reward=learned_reward, feature_set_id=feature_set_id.decode(), reset_seed=reset_seed,
        terminated=terminated, truncated=truncated)
    return bytes(store.serialize_cdr(msg, type_name("EnvState")))


def encode_action(*, stamp_ns: int, episode: int, step: int, data: Sequence[float], frame_id: bytes = b"") -> bytes:
    """CDR bytes of one ``feature4irl_msgs/msg/Action``."""
    store = typestore()
    msg = store.types[type_name("Action")](header=_header(stamp_ns, frame_id), episode=episode, step=step,
                                           data=np.asarray(data, dtype=np.float64))
    return bytes(store.serialize_cdr(msg, type_name("Action")))
