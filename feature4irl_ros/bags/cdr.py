"""Fast CDR (XCDR1, little endian) encoding of EnvState/Action and vectorised EnvState decoding.

rosbags' generic (de)serialiser costs 13-18 µs per EnvState; these hand-written layouts make bag
writing and reading an order of magnitude faster. They follow ROS 2's CDR rules exactly: alignment
is relative to the payload after the 4-byte encapsulation header, strings are a uint32 length
(including the NUL) plus the bytes and the NUL, and an empty sequence of doubles is not padded.
Tests compare them byte for byte with rosbags.
"""

from __future__ import annotations

import functools
import struct
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

CDR_LE_HEADER = b"\x00\x01\x00\x00"


class _Layout:
    """Builds a ``struct`` format while tracking the payload offset for CDR alignment."""

    def __init__(self) -> None:
        self.parts = ["<4s"]
        self.pos = 0
        self.slots: list[tuple[int, int]] = []  # (byte offset in the message, byte size) of each field

    def add(self, code: str, size: int, count: int = 1) -> None:
        if count == 0:
            self.slots.append((4 + self.pos, 0))
            return
        pad = -self.pos % size
        if pad:
            self.parts.append(f"{pad}x")
            self.pos += pad
        self.parts.append(f"{count}{code}" if count != 1 else code)
        self.slots.append((4 + self.pos, size * count))
        self.pos += size * count

    def add_string(self, nbytes_with_nul: int) -> None:
        self.add("I", 4)
        self.parts.append(f"{nbytes_with_nul}s")
        self.slots.append((4 + self.pos, nbytes_with_nul))
        self.pos += nbytes_with_nul

    def struct(self) -> struct.Struct:
        return struct.Struct("".join(self.parts))


def _add_header(layout: _Layout, frame_len: int) -> None:
    layout.add("i", 4)
    layout.add("I", 4)
    layout.add_string(frame_len)


@functools.lru_cache(maxsize=512)
def _env_state_struct(frame_len: int, env_len: int, n_obs: int, n_act: int, fs_len: int) -> struct.Struct:
    return _env_state_layout(frame_len, env_len, n_obs, n_act, fs_len).struct()


def _env_state_layout(frame_len: int, env_len: int, n_obs: int, n_act: int, fs_len: int) -> _Layout:
    layout = _Layout()
    _add_header(layout, frame_len)
    layout.add_string(env_len)
    layout.add("I", 4)
    layout.add("I", 4)
    layout.add("I", 4)
    layout.add("d", 8, n_obs)
    layout.add("I", 4)
    layout.add("d", 8, n_act)
    layout.add("d", 8)
    layout.add("d", 8)
    layout.add_string(fs_len)
    layout.add("q", 8)
    layout.add("?", 1)
    layout.add("?", 1)
    return layout


@functools.lru_cache(maxsize=512)
def _action_struct(frame_len: int, n_act: int) -> struct.Struct:
    return _action_layout(frame_len, n_act).struct()


def _action_layout(frame_len: int, n_act: int) -> _Layout:
    layout = _Layout()
    _add_header(layout, frame_len)
    layout.add("I", 4)
    layout.add("I", 4)
    layout.add("I", 4)
    layout.add("d", 8, n_act)
    return layout


def _fill(layout: _Layout, n: int, columns: Sequence[NDArray[np.generic] | bytes]) -> list[memoryview]:
    """N messages of one fixed ``layout`` from per-field columns (arrays of N rows, or bytes for all)."""
    size = 4 + layout.pos
    out = np.zeros((n, size), dtype=np.uint8)
    out[:, :4] = np.frombuffer(CDR_LE_HEADER, dtype=np.uint8)
    for (offset, nbytes), values in zip(layout.slots, columns, strict=True):
        if not nbytes:
            continue
        if isinstance(values, bytes):
            out[:, offset:offset + nbytes] = np.frombuffer(values, dtype=np.uint8)
        else:
            out[:, offset:offset + nbytes] = np.ascontiguousarray(values).view(np.uint8).reshape(n, nbytes)
    view = out.reshape(-1).data
    return [view[i * size:(i + 1) * size] for i in range(n)]


def encode_actions(
    *, stamp_ns: NDArray[np.int64], episode: NDArray[np.int64], step: NDArray[np.int64], data: NDArray[np.float64]
) -> list[memoryview]:
    """CDR of N Actions at once (``data`` ``(N, m)``, no frame id)."""
    n, m = data.shape
    sec, nanosec = np.divmod(stamp_ns, 1_000_000_000)
    return _fill(_action_layout(1, m), n, [
        sec.astype("<i4"), nanosec.astype("<u4"), np.full(n, 1, "<u4"), b"\0", episode.astype("<u4"),
        step.astype("<u4"), np.full(n, m, "<u4"), data.astype("<f8"),
    ])


def encode_env_state(
    *,
    stamp_ns: int,
    env_id: bytes,
    episode: int,
    step: int,
    observation: Sequence[float],
    action: Sequence[float],
    reward: float,
    reset_seed: int,
    terminated: bool,
    truncated: bool,
    learned_reward: float = float("nan"),
    feature_set_id: bytes = b"",
    frame_id: bytes = b"",
) -> bytes:
    """CDR bytes of one ``feature4irl_msgs/msg/EnvState`` (strings given as UTF-8 bytes, no NUL)."""
    packer = _env_state_struct(len(frame_id) + 1, len(env_id) + 1, len(observation), len(action),
                               len(feature_set_id) + 1)
    sec, nanosec = divmod(stamp_ns, 1_000_000_000)
    return packer.pack(
        CDR_LE_HEADER, sec, nanosec, len(frame_id) + 1, frame_id, len(env_id) + 1, env_id, episode, step,
        len(observation), *observation, len(action), *action, reward, learned_reward,
        len(feature_set_id) + 1, feature_set_id, reset_seed, terminated, truncated,
    )


def encode_action(*, stamp_ns: int, episode: int, step: int, data: Sequence[float], frame_id: bytes = b"") -> bytes:
    """CDR bytes of one ``feature4irl_msgs/msg/Action``."""
    packer = _action_struct(len(frame_id) + 1, len(data))
    sec, nanosec = divmod(stamp_ns, 1_000_000_000)
    return packer.pack(CDR_LE_HEADER, sec, nanosec, len(frame_id) + 1, frame_id, episode, step, len(data), *data)


def encode_env_states(
    *,
    stamp_ns: NDArray[np.int64],
    env_id: bytes,
    episode: NDArray[np.int64],
    step: NDArray[np.int64],
    observation: NDArray[np.float64],
    action: NDArray[np.float64],
    reward: NDArray[np.float64],
    reset_seed: NDArray[np.int64],
    terminated: NDArray[np.bool_],
    truncated: NDArray[np.bool_],
) -> list[memoryview]:
    """CDR of N EnvStates at once (observation ``(N, d)``, action ``(N, m)``, m may be 0; no frame id,
    NaN learned reward, empty feature set id): one vectorised fill of the fixed byte layout."""
    n, d = observation.shape
    m = action.shape[1]
    sec, nanosec = np.divmod(stamp_ns, 1_000_000_000)
    return _fill(_env_state_layout(1, len(env_id) + 1, d, m, 1), n, [
        sec.astype("<i4"), nanosec.astype("<u4"), np.full(n, 1, "<u4"), b"\0",
        np.full(n, len(env_id) + 1, "<u4"), env_id + b"\0", episode.astype("<u4"), step.astype("<u4"),
        np.full(n, d, "<u4"), observation.astype("<f8"), np.full(n, m, "<u4"), action.astype("<f8"),
        reward.astype("<f8"), np.full(n, np.nan, "<f8"), np.full(n, 1, "<u4"), b"\0",
        reset_seed.astype("<i8"), terminated.astype(np.uint8), truncated.astype(np.uint8),
    ])


class FastDecodeUnsupportedError(Exception):
    """The messages are not in the layout the vectorised decoder handles; use the generic one."""


@dataclass(frozen=True)
class EnvStateColumns:
    """Fields of N EnvState messages as columns (rows in message order).

    observation: ``(N, d)``; action: ``(N, m)`` with NaN rows where a message has no action
    (``has_action`` False); the rest ``(N,)``.
    """

    env_ids: tuple[str, ...]
    episode: NDArray[np.int64]
    step: NDArray[np.int64]
    observation: NDArray[np.float64]
    action: NDArray[np.float64]
    has_action: NDArray[np.bool_]
    reward: NDArray[np.float64]
    reset_seed: NDArray[np.int64]
    terminated: NDArray[np.bool_]
    truncated: NDArray[np.bool_]


def _gather(buf: NDArray[np.uint8], pos: NDArray[np.int64], width: int, dtype: str) -> NDArray[np.generic]:
    """Values of ``dtype`` (``width`` bytes each, any alignment) at byte positions ``pos``."""
    rows = np.lib.stride_tricks.sliding_window_view(buf, width)[pos]  # row gather: no (N, width) index array
    return rows.view(dtype).reshape(len(pos))


def _gather_block(buf: NDArray[np.uint8], pos: NDArray[np.int64], count: int) -> NDArray[np.float64]:
    """``(len(pos), count)`` float64 read from ``count`` consecutive doubles at each position."""
    rows = np.lib.stride_tricks.sliding_window_view(buf, 8 * count)[pos]
    return rows.view("<f8").reshape(len(pos), count)


def _align(pos: NDArray[np.int64], size: int) -> NDArray[np.int64]:
    return (pos + (size - 1)) & ~np.int64(size - 1)


def _strings(buf: NDArray[np.uint8], pos: NDArray[np.int64], lengths: NDArray[np.int64]) -> tuple[str, ...]:
    """Distinct string values (without NUL) of the strings at ``pos`` with ``lengths`` incl. NUL."""
    first = int(lengths[0])
    block = buf[pos[:, None] + np.arange(first - 1, dtype=np.int64)] if np.all(lengths == first) else None
    if block is not None and np.all(block == block[0]):
        return (block[0].tobytes().decode("utf-8", "replace"),)  # the usual case: one value
    values: set[bytes] = set()
    for length in np.unique(lengths):
        rows = np.flatnonzero(lengths == length)
        block = buf[pos[rows][:, None] + np.arange(int(length) - 1, dtype=np.int64)]
        for row in np.unique(block, axis=0):
            values.add(row.tobytes())
    return tuple(sorted(v.decode("utf-8", "replace") for v in values))


def decode_env_states(buf: NDArray[np.uint8], starts: NDArray[np.int64], sizes: NDArray[np.int64]) -> EnvStateColumns:
    """Decode N EnvState messages whose CDR data lies at ``buf[starts[i]:starts[i] + sizes[i]]``.

    Raises ``FastDecodeUnsupportedError`` when a message is not little-endian CDR, the observation size
    varies, or a computed field would lie outside its message.
    """
    n = len(starts)
    if n == 0:
        raise FastDecodeUnsupportedError("no messages")
    starts = starts.astype(np.int64)
    ends = starts + sizes.astype(np.int64)
    if np.any(sizes < 4 + 8 + 4) or np.any(_gather(buf, starts, 2, "<u2") != 0x0100):
        raise FastDecodeUnsupportedError("not little-endian CDR")
    base = starts + 4  # payload start; CDR alignment is relative to it

    def u32(rel: NDArray[np.int64]) -> NDArray[np.int64]:
        if np.any(base + rel + 4 > ends):
            raise FastDecodeUnsupportedError("field outside message")
        return _gather(buf, base + rel, 4, "<u4").astype(np.int64)

    frame_len = u32(np.full(n, 8, dtype=np.int64))
    p_env = _align(12 + frame_len, 4)
    env_len = u32(p_env)
    p_episode = _align(p_env + 4 + env_len, 4)
    episode = u32(p_episode)
    step = u32(p_episode + 4)
    n_obs = u32(p_episode + 8)
    dims = np.unique(n_obs)
    if len(dims) != 1 or dims[0] == 0:
        raise FastDecodeUnsupportedError("observation size varies or is zero")
    d = int(dims[0])
    p_obs = _align(p_episode + 12, 8)
    p_act_len = _align(p_obs + 8 * d, 4)
    n_act = u32(p_act_len)
    act_sizes = np.unique(n_act[n_act > 0])
    if len(act_sizes) > 1:
        raise FastDecodeUnsupportedError("action size varies")
    m = int(act_sizes[0]) if len(act_sizes) else 0
    has_action = n_act > 0
    p_act = np.where(has_action, _align(p_act_len + 4, 8), p_act_len + 4)
    p_reward = _align(p_act + 8 * n_act, 8)
    fs_len = u32(p_reward + 16)
    p_seed = _align(p_reward + 20 + fs_len, 8)
    if np.any(base + p_seed + 10 > ends):
        raise FastDecodeUnsupportedError("field outside message")
    observation = _gather_block(buf, base + p_obs, d)
    action = np.full((n, m), np.nan)
    if m and np.any(has_action):
        action[has_action] = _gather_block(buf, (base + p_act)[has_action], m)
    flags = buf[(base + p_seed + 8)[:, None] + np.arange(2, dtype=np.int64)]
    return EnvStateColumns(
        env_ids=_strings(buf, base + p_env + 4, env_len),
        episode=episode,
        step=step,
        observation=observation,
        action=action,
        has_action=has_action,
        reward=_gather(buf, base + p_reward, 8, "<f8").astype(np.float64),
        reset_seed=_gather(buf, base + p_seed, 8, "<i8").astype(np.int64),
        terminated=flags[:, 0] != 0,
        truncated=flags[:, 1] != 0,
    )
