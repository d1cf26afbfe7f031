"""Reading the fields the lockstep loop needs straight from received CDR bytes.

``rclpy.serialization.deserialize_message`` builds a full Python message (30-90 µs for an EnvState
here); the simulator and expert need a handful of fields per step, which ``struct`` reads in a few
µs. The layout is ROS 2's XCDR1 (little or big endian, per the encapsulation header): alignment is
relative to the payload after the 4-byte header, strings are a uint32 length (with the NUL) plus
bytes, an empty double sequence has no padding. Tests check these against ``deserialize_message``.
"""

from __future__ import annotations

import struct
from typing import NamedTuple

from feature4irl_ros.errors import InputError


class WireError(InputError):
    """Bytes that are not a CDR message of the expected type."""


class StateHead(NamedTuple):
    """The EnvState fields the expert acts on; ``observation`` is a tuple of floats."""

    env_id: str
    episode: int
    step: int
    observation: tuple[float, ...]
    terminated: bool
    truncated: bool
    stamp_ns: int = 0  # header stamp, ns


class ActionHead(NamedTuple):
    episode: int
    step: int
    data: tuple[float, ...]


def _endian(cdr: bytes) -> str:
    if len(cdr) < 16:
        raise WireError(f"{len(cdr)} bytes is too short for a CDR message")
    kind = cdr[1]
    if kind == 1:
        return "<"
    if kind == 0:
        return ">"
    raise WireError(f"encapsulation kind {kind} is not plain CDR (0 = big, 1 = little endian)")


def _skip_header(cdr: bytes, e: str) -> int:
    """Payload offset (relative to byte 4) just after std_msgs/Header."""
    (frame_len,) = struct.unpack_from(e + "I", cdr, 4 + 8)
    return 12 + frame_len


def _align(pos: int, size: int) -> int:
    return pos + (-pos % size)


def _doubles(cdr: bytes, e: str, pos: int) -> tuple[tuple[float, ...], int]:
    pos = _align(pos, 4)
    (count,) = struct.unpack_from(e + "I", cdr, 4 + pos)
    pos += 4
    if count == 0:
        return (), pos
    pos = _align(pos, 8)
    values = struct.unpack_from(f"{e}{count}d", cdr, 4 + pos)
    return values, pos + 8 * count


def decode_state_head(cdr: bytes) -> StateHead:
    """Episode, step, observation, terminated/truncated (and env_id) of one EnvState's CDR bytes."""
    e = _endian(cdr)
    try:
        pos = _align(_skip_header(cdr, e), 4)
        (env_len,) = struct.unpack_from(e + "I", cdr, 4 + pos)
        env_id = cdr[4 + pos + 4: 4 + pos + 3 + env_len].decode("utf-8", "replace")
        pos = _align(pos + 4 + env_len, 4)
        episode, step = struct.unpack_from(e + "II", cdr, 4 + pos)
        observation, pos = _doubles(cdr, e, pos + 8)
        _action, pos = _doubles(cdr, e, pos)
        pos = _align(pos, 8) + 16  # reward, learned_reward
        (fs_len,) = struct.unpack_from(e + "I", cdr, 4 + _align(pos, 4))
        pos = _align(_align(pos, 4) + 4 + fs_len, 8) + 8  # feature_set_id, reset_seed
        terminated, truncated = struct.unpack_from("??", cdr, 4 + pos)
    except struct.error as error:
        raise WireError(f"truncated EnvState: {error}") from error
    sec, nanosec = struct.unpack_from(e + "iI", cdr, 4)
    return StateHead(env_id, episode, step, observation, terminated, truncated, sec * 1_000_000_000 + nanosec)


def decode_action_head(cdr: bytes) -> ActionHead:
    """Episode, step and data of one Action's CDR bytes."""
    e = _endian(cdr)
    try:
        pos = _align(_skip_header(cdr, e), 4)
        episode, step = struct.unpack_from(e + "II", cdr, 4 + pos)
        data, _ = _doubles(cdr, e, pos + 8)
    except struct.error as error:
        raise WireError(f"truncated Action: {error}") from error
    return ActionHead(episode, step, data)
