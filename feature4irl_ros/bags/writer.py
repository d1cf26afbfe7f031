"""Recording rosbag2 bags (metadata.yaml version 9 + zstd-chunked MCAP) through rosbags.

Durability: the pending chunk is closed and handed to the OS every ``flush_every_s`` seconds (on the
next write and from a background thread while idle), so a recorder killed with SIGKILL loses at most
that much; :meth:`BagWriter.close` writes the summary, footer and ``metadata.yaml``.
"""

from __future__ import annotations

import atexit
import contextlib
import json
import signal
import struct
import threading
import time
import weakref
from collections import defaultdict
from collections.abc import Iterable, Iterator, Mapping, Sequence
from io import BytesIO
from pathlib import Path
from types import FrameType, TracebackType
from typing import Any, cast

import numpy as np
from rosbags.interfaces import Connection
from rosbags.rosbag2 import Writer
from rosbags.rosbag2.enums import CompressionFormat, CompressionMode, StoragePlugin
from rosbags.rosbag2.storage_mcap import McapWriter, write_record, write_string, write_uint32

from feature4irl_ros import __version__
from feature4irl_ros.core.demos import Demonstrations
from feature4irl_ros.msgs.typestore import MSG_NAMES, type_name, typestore

from .cdr import encode_action, encode_actions, encode_env_state, encode_env_states
from .errors import BagError
from .source import CUSTOM_DATA_RECORD  # MCAP metadata record with custom_data, written first (survives SIGKILL)

STATE_TOPIC, ACTION_TOPIC, EPISODE_TOPIC = "/sim/state", "/sim/action", "/demo/episode"


def full_type_name(msg_type: str) -> str:
    """``"EnvState"`` -> ``"feature4irl_msgs/msg/EnvState"``; full names (``pkg/msg/Name``) pass through."""
    if "/" not in msg_type:
        if msg_type not in MSG_NAMES:
            raise BagError(f"unknown message type '{msg_type}': short names are this project's messages "
                           f"({', '.join(MSG_NAMES)}); give other types in full, e.g. sensor_msgs/msg/JointState")
        return type_name(msg_type)
    if msg_type not in typestore().types:
        raise BagError(f"unknown message type '{msg_type}': not in the ROS 2 Jazzy typestore nor in msg_defs/; "
                       "check the spelling (pkg/msg/Name) or register its .msg definition")
    return msg_type


def _write_metadata_record(storage: McapWriter, name: str, values: Mapping[str, str]) -> None:
    rec = BytesIO()
    write_string(rec, name)
    entries = BytesIO()
    for key, value in values.items():
        write_string(entries, key)
        write_string(entries, value)
    write_uint32(rec, entries.tell())
    rec.write(entries.getbuffer())
    write_record(storage.bio, 0x0C, rec)


class _FastMcapWriter(McapWriter):
    """rosbags' MCAP storage with a lean per-message ``write`` (same records, several times faster).

    Time ranges and per-channel counts are computed once per chunk in :meth:`close_chunk` from the
    chunk's message index instead of on every message.
    """

    _MESSAGE_HEAD = struct.Struct("<BQHIQQ")  # opcode, record length, channel, sequence, log/publish time
    _RECORD_HEAD = struct.Struct("<BQ")
    CHUNK_BYTES = 2**20

    def write(self, connection: Connection, timestamp: int, data: bytes | memoryview) -> None:
        chunk = self.chunk
        bio = chunk.bio
        chunk.msgs[connection.id].append((timestamp, bio.tell()))
        bio.write(self._MESSAGE_HEAD.pack(0x05, 22 + len(data), connection.id, 0, timestamp, timestamp))
        bio.write(data)
        if bio.tell() > self.CHUNK_BYTES:
            self.close_chunk()

    def close_chunk(self) -> None:
        chunk = self.chunk
        indexes = {cid: np.array(msgs, dtype=np.uint64).reshape(-1, 2) for cid, msgs in chunk.msgs.items() if msgs}
        if indexes:
            chunk.message_start_time = int(min(int(a[:, 0].min()) for a in indexes.values()))
            chunk.message_end_time = int(max(int(a[:, 0].max()) for a in indexes.values()))
            self.message_start_time = min(self.message_start_time, chunk.message_start_time)
            self.message_end_time = max(self.message_end_time, chunk.message_end_time)
            for cid, array in indexes.items():
                self.channel_stats[cid] += len(array)
        content = chunk.bio.getvalue()
        compressed = self.compressor(content)
        rec = BytesIO()
        rec.write(struct.pack("<QQQI", chunk.message_start_time, chunk.message_end_time, len(content), 0))
        write_string(rec, self.compression)
        rec.write(struct.pack("<Q", len(compressed)))
        rec.write(compressed)
        chunk_start = self.bio.tell()
        write_record(self.bio, 0x06, rec)
        chunk_end = self.bio.tell()
        offsets: list[tuple[int, int]] = []
        for cid, array in indexes.items():
            offsets.append((cid, self.bio.tell()))
            body = struct.pack("<HI", cid, array.size * 8) + array.astype("<u8").tobytes()
            self.bio.write(self._RECORD_HEAD.pack(0x07, len(body)))
            self.bio.write(body)
        info = BytesIO()
        info.write(struct.pack("<QQQQI", chunk.message_start_time, chunk.message_end_time, chunk_start,
                               chunk_end - chunk_start, len(offsets) * 10))
        for cid, offset in offsets:
            info.write(struct.pack("<HQ", cid, offset))
        info.write(struct.pack("<Q", self.bio.tell() - chunk_end))
        write_string(info, self.compression)
        info.write(struct.pack("<QQ", len(compressed), len(content)))
        self.chunks.append(info)
        self.chunk = type(chunk)(2**63 - 1, 0, BytesIO(), defaultdict(list))


class _Writer(Writer):
    """rosbags' rosbag2 Writer on :class:`_FastMcapWriter`; counts and time range come from the storage."""

    STORAGE_PLUGINS = {**Writer.STORAGE_PLUGINS, StoragePlugin.MCAP: _FastMcapWriter}  # noqa: RUF012

    def write(self, connection: Connection, timestamp: int, data: bytes | memoryview) -> None:
        assert self.storage is not None
        self.storage.write(connection, timestamp, data)

    def close(self) -> None:
        storage = cast(_FastMcapWriter, self.storage)
        if storage.chunk.bio.tell():
            storage.close_chunk()
        self.counts.update(storage.channel_stats)
        if any(storage.channel_stats.values()):
            self.min_timestamp, self.max_timestamp = storage.message_start_time, storage.message_end_time
        super().close()


def _close_if_alive(ref: weakref.ref[BagWriter]) -> None:
    writer = ref()
    if writer is not None:
        writer.close()


class BagWriter:
    """Writes one rosbag2 MCAP bag; use as a context manager (the bag is finalised on exit, also on errors).

    ``custom_data`` (str -> str) goes into ``metadata.yaml`` and into an MCAP metadata record written
    up front; ``feature4irl_version`` is added. ``flush_every_s`` <= 0 disables periodic flushing.
    """

    def __init__(
        self,
        path: Path | str,
        *,
        custom_data: Mapping[str, str] | None = None,
        flush_every_s: float = 1.0,
    ) -> None:
        self.path = Path(path)
        if self.path.exists():
            raise BagError(f"{self.path} exists already: bags are never overwritten; choose a new directory "
                           "or delete the old bag")
        data = {"feature4irl_version": __version__, **dict(custom_data or {})}
        for key, value in data.items():
            if not isinstance(key, str) or not isinstance(value, str):
                raise BagError(f"custom_data entry {key!r}: {value!r} is not str -> str; convert values with "
                               "str() or json.dumps() first")
        self._writer = _Writer(self.path, version=9, storage_plugin=StoragePlugin.MCAP)
        self._writer.set_compression(CompressionMode.STORAGE, CompressionFormat.ZSTD)
        for key, value in data.items():
            self._writer.set_custom_data(key, value)
        self._writer.open()
        self._storage = cast(_FastMcapWriter, self._writer.storage)
        _write_metadata_record(self._storage, CUSTOM_DATA_RECORD, data)
        self._storage.bio.flush()
        self.custom_data = data
        self._store = typestore()
        self._connections: dict[str, Connection] = {}
        self._lock = threading.Lock()
        self._local = threading.local()
        self._closed = False
        self._deferred_close = False
        self._deferred_signal = 0
        self._count = 0
        self.flushed_messages = 0  # messages handed to the OS (they survive SIGKILL of this process)
        self._flush_every = float(flush_every_s)
        self._last_flush = time.monotonic()
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        if self._flush_every > 0:
            self._thread = threading.Thread(target=self._flush_loop, name="bag-flush", daemon=True)
            self._thread.start()
        atexit.register(_close_if_alive, weakref.ref(self))

    # -- topics and messages ----------------------------------------------------------------------
    def add_topic(self, topic: str, msg_type: str) -> None:
        """Declare ``topic`` with ``msg_type`` ("EnvState" or a full name like "sensor_msgs/msg/JointState")."""
        full = full_type_name(msg_type)
        if topic in self._connections:
            if self._connections[topic].msgtype != full:
                raise BagError(f"topic {topic} was added as {self._connections[topic].msgtype}, not {full}")
            return
        with self._guard():
            self._connections[topic] = self._writer.add_connection(topic, full, typestore=self._store)

    def write_cdr(self, topic: str, cdr: bytes | memoryview, timestamp_ns: int) -> None:
        """Append one serialised (CDR) message received/produced at ``timestamp_ns`` (ns since epoch)."""
        connection = self._connections.get(topic)
        if connection is None:
            raise BagError(f"topic {topic} was not added to {self.path}: call add_topic(topic, type) first "
                           f"(added: {', '.join(self._connections) or 'none'})")
        # Inlined _guard(): this is the per-message hot path.
        local = self._local
        local.busy = True
        try:
            with self._lock:
                if self._closed:
                    raise BagError(f"{self.path} is closed: no more messages can be written")
                self._storage.write(connection, int(timestamp_ns), cdr)
                self._count += 1
                if self._flush_every > 0 and time.monotonic() - self._last_flush >= self._flush_every:
                    self._flush_locked()
        finally:
            local.busy = False
            if self._deferred_close or self._deferred_signal:
                self._run_deferred()

    def write(self, topic: str, msg: Any, timestamp_ns: int) -> None:
        """Append one rosbags message object (serialised with the project's typestore)."""
        connection = self._connections.get(topic)
        msgtype = connection.msgtype if connection is not None else ""
        self.write_cdr(topic, self._store.serialize_cdr(msg, msgtype) if msgtype else b"", timestamp_ns)

    def write_many(self, items: Iterable[tuple[str, bytes | memoryview, int]]) -> None:
        """Append many (topic, CDR, timestamp ns) messages under one lock (bulk export)."""
        with self._guard():
            write = self._storage.write
            for k, (topic, cdr, timestamp_ns) in enumerate(items):
                connection = self._connections.get(topic)
                if connection is None:
                    raise BagError(f"topic {topic} was not added to {self.path}: call add_topic(topic, type) first")
                write(connection, timestamp_ns, cdr)
                self._count += 1
                if k % 4096 == 4095 and self._flush_every > 0 and \
                        time.monotonic() - self._last_flush >= self._flush_every:
                    self._flush_locked()

    def serialize(self, msg: Any, msg_type: str) -> bytes | memoryview:
        """CDR of a rosbags message object of ``msg_type``."""
        return self._store.serialize_cdr(msg, full_type_name(msg_type))

    def message(self, msg_type: str, **fields: Any) -> Any:
        """A rosbags message object of ``msg_type`` built from ``fields``."""
        return self._store.types[full_type_name(msg_type)](**fields)

    @property
    def message_count(self) -> int:
        return self._count

    # -- durability -------------------------------------------------------------------------------
    def flush(self) -> None:
        """Close the pending chunk and hand it to the OS now."""
        with self._guard():
            self._flush_locked()

    def _flush_locked(self) -> None:
        chunk = self._storage.chunk
        if any(chunk.msgs.values()):
            self._storage.close_chunk()
        self._storage.bio.flush()
        self._last_flush = time.monotonic()
        self.flushed_messages = self._count

    def _flush_loop(self) -> None:
        while not self._stop.wait(self._flush_every / 2):
            with self._lock:
                if self._closed:
                    return
                if time.monotonic() - self._last_flush >= self._flush_every:
                    self._flush_locked()

    @contextlib.contextmanager
    def _guard(self) -> Iterator[None]:
        """Hold the lock; a close or stop signal arriving meanwhile (signal handler) runs afterwards."""
        self._local.busy = True
        try:
            with self._lock:
                if self._closed:
                    raise BagError(f"{self.path} is closed: no more messages can be written")
                yield
        finally:
            self._local.busy = False
            if self._deferred_close or self._deferred_signal:
                self._run_deferred()

    def _run_deferred(self) -> None:
        signum, self._deferred_signal = self._deferred_signal, 0
        self._deferred_close = False
        self.close()
        if signum:
            raise KeyboardInterrupt(f"signal {signum}: bag {self.path} closed")

    # -- closing ----------------------------------------------------------------------------------
    def close(self) -> None:
        """Finalise the bag (summary, footer, metadata.yaml). Idempotent; safe in a signal handler or finally."""
        if self._closed:
            return
        if getattr(self._local, "busy", False):
            self._deferred_close = True  # called from a signal handler in the middle of a write
            return
        self._stop.set()
        with self._lock:
            if self._closed:
                return
            self._closed = True
            try:
                self._writer.close()
            except BaseException:
                with contextlib.suppress(Exception):
                    self._writer.abort()
                raise
        if self._thread is not None and self._thread is not threading.current_thread():
            self._thread.join(timeout=2.0)

    @property
    def closed(self) -> bool:
        return self._closed

    @contextlib.contextmanager
    def stop_on_signals(self, signums: Sequence[int] = (signal.SIGINT, signal.SIGTERM)) -> Iterator[None]:
        """Inside this block SIGINT/SIGTERM finalise the bag at a message boundary, then raise KeyboardInterrupt.

        Main thread only (Python runs signal handlers there).
        """

        def handler(signum: int, frame: FrameType | None) -> None:
            if getattr(self._local, "busy", False):
                self._deferred_signal = signum
                return
            self.close()
            raise KeyboardInterrupt(f"signal {signum}: bag {self.path} closed")

        previous = {signum: signal.signal(signum, handler) for signum in signums}
        try:
            yield
        finally:
            for signum, old in previous.items():
                signal.signal(signum, old)

    def __enter__(self) -> BagWriter:
        return self

    def __exit__(
        self, exc_type: type[BaseException] | None, exc: BaseException | None, tb: TracebackType | None
    ) -> None:
        self.close()


class EnvStateRecorder:
    """Writes the expert's recording layout (/sim/state, /sim/action, /demo/episode) into a BagWriter."""

    def __init__(self, writer: BagWriter, *, env_id: str, state_topic: str = STATE_TOPIC,
                 action_topic: str = ACTION_TOPIC, episode_topic: str = EPISODE_TOPIC) -> None:
        self.writer = writer
        self.env_id = env_id
        self._env = env_id.encode()
        self.topics = (state_topic, action_topic, episode_topic)
        writer.add_topic(state_topic, "EnvState")
        writer.add_topic(action_topic, "Action")
        writer.add_topic(episode_topic, "EpisodeSummary")

    def state(self, stamp_ns: int, *, episode: int, step: int, observation: Sequence[float],
              action: Sequence[float] = (), reward: float = 0.0, reset_seed: int = -1,
              terminated: bool = False, truncated: bool = False) -> None:
        self.writer.write_cdr(self.topics[0], encode_env_state(
            stamp_ns=stamp_ns, env_id=self._env, episode=episode, step=step, observation=observation,
            action=action, reward=reward, reset_seed=reset_seed, terminated=terminated, truncated=truncated,
        ), stamp_ns)

    def action(self, stamp_ns: int, *, episode: int, step: int, data: Sequence[float]) -> None:
        self.writer.write_cdr(self.topics[1], encode_action(stamp_ns=stamp_ns, episode=episode, step=step,
                                                            data=data), stamp_ns)

    def summary_cdr(self, stamp_ns: int, *, episode: int, length: int, true_return: float, reset_seed: int,
                    terminated: bool, truncated: bool) -> bytes:
        """CDR of one EpisodeSummary (learned return NaN)."""
        w = self.writer
        sec, nanosec = divmod(stamp_ns, 1_000_000_000)
        header = w.message("std_msgs/msg/Header", stamp=w.message("builtin_interfaces/msg/Time", sec=sec,
                                                                  nanosec=nanosec), frame_id="")
        msg = w.message("EpisodeSummary", header=header, env_id=self.env_id, episode=episode, length=length,
                        true_return=true_return, learned_return=float("nan"), reset_seed=reset_seed,
                        terminated=terminated, truncated=truncated)
        return bytes(w.serialize(msg, "EpisodeSummary"))

    def episode_end(self, stamp_ns: int, *, episode: int, length: int, true_return: float, reset_seed: int,
                    terminated: bool, truncated: bool) -> None:
        self.writer.write_cdr(self.topics[2], self.summary_cdr(
            stamp_ns, episode=episode, length=length, true_return=true_return, reset_seed=reset_seed,
            terminated=terminated, truncated=truncated), stamp_ns)


def _episode_columns(demos: Demonstrations, start_ns: int, step_ns: int) -> dict[str, Any]:
    """Per-state columns of the expert's recording layout for all episodes (see write_demonstrations)."""
    lengths = demos.lengths
    n = int(lengths.sum())
    first = np.concatenate([[0], np.cumsum(lengths)[:-1]])
    episode = np.repeat(np.arange(len(demos)), lengths)
    step = np.arange(n) - np.repeat(first, lengths)
    last = step == np.repeat(lengths - 1, lengths)
    m_of = [e.actions.shape[1] if e.actions is not None else 0 for e in demos]
    m = max(m_of, default=0)
    action = np.full((n, m), np.nan)
    reward = np.zeros(n)
    act_rows, act_data = [], []
    for i, e in enumerate(demos.episodes):
        a, t = int(first[i]), e.length - 1
        if e.actions is not None and m_of[i] == m:
            action[a + 1:a + 1 + t] = e.actions[:t]
            act_rows.append(np.arange(a, a + len(e.actions)))
            act_data.append(e.actions)
        reward[a + 1:a + 1 + t] = e.rewards if e.rewards is not None else np.nan
    flags = np.array([[e.terminated, e.truncated] for e in demos], dtype=bool)
    seeds = np.array([int(e.metadata.get("reset_seed", -1)) for e in demos], dtype=np.int64)
    return {
        "n": n, "m_of": m_of, "episode": episode, "step": step, "stamp_ns": start_ns + np.arange(n) * step_ns,
        "action": action, "has_action": (step > 0) & np.repeat(np.array(m_of) == m, lengths) & (m > 0),
        "reward": reward, "terminated": last & np.repeat(flags[:, 0], lengths),
        "truncated": last & np.repeat(flags[:, 1], lengths), "reset_seed": np.repeat(seeds, lengths),
        "act_rows": np.concatenate(act_rows) if act_rows else np.zeros(0, np.int64),
        "act_data": np.concatenate(act_data) if act_data else np.zeros((0, m)), "seeds": seeds, "flags": flags,
        "last_rows": first + lengths - 1,
    }


def write_demonstrations(
    path: Path | str,
    demos: Demonstrations,
    *,
    env_id: str,
    custom_data: Mapping[str, str] | None = None,
    start_ns: int = 1_700_000_000_000_000_000,
    step_ns: int = 20_000_000,
) -> Path:
    """Write ``demos`` in the expert's recording layout; returns the bag directory.

    Episode i (states ``(T+1, d)``, actions ``(T, m)``) becomes EnvStates of steps 0..T, step t carrying
    ``actions[t-1]``/``rewards[t-1]`` (NaN rewards when unknown), one Action per action (with one action
    per state, the final state's action exists only on /sim/action), and one EpisodeSummary. Message
    times advance by ``step_ns`` (>= 4) per step from ``start_ns``; actions follow their state by
    ``step_ns / 2``, summaries the final state by ``3 step_ns / 4``.
    """
    if step_ns < 4:
        raise BagError(f"step_ns must be >= 4 ns, got {step_ns}")
    data = {"env_id": env_id, "state_names": json.dumps(list(demos.state_names)), **dict(custom_data or {})}
    cols = _episode_columns(demos, start_ns, step_ns)
    observation = demos.all_states()
    blobs: list[memoryview | bytes] = [b""] * cols["n"]
    for has in (False, True):  # two fixed layouts: without and with an action
        rows = np.flatnonzero(cols["has_action"] == has)
        if len(rows):
            encoded = encode_env_states(
                stamp_ns=cols["stamp_ns"][rows], env_id=env_id.encode(), episode=cols["episode"][rows],
                step=cols["step"][rows], observation=observation[rows],
                action=cols["action"][rows] if has else np.zeros((len(rows), 0)), reward=cols["reward"][rows],
                reset_seed=cols["reset_seed"][rows], terminated=cols["terminated"][rows],
                truncated=cols["truncated"][rows])
            for row, blob in zip(rows.tolist(), encoded, strict=True):
                blobs[row] = blob
    act_rows = cols["act_rows"]
    act_times = cols["stamp_ns"][act_rows] + step_ns // 2
    actions = encode_actions(stamp_ns=act_times, episode=cols["episode"][act_rows], step=cols["step"][act_rows],
                             data=cols["act_data"])
    path = Path(path)
    with BagWriter(path, custom_data=data) as writer:
        recorder = EnvStateRecorder(writer, env_id=env_id)
        state_topic, action_topic, episode_topic = recorder.topics
        summary_times = cols["stamp_ns"][cols["last_rows"]] + 3 * step_ns // 4
        summaries = [recorder.summary_cdr(int(summary_times[i]), episode=i, length=e.length - 1,
                                          true_return=e.true_return, reset_seed=int(cols["seeds"][i]),
                                          terminated=e.terminated, truncated=e.truncated)
                     for i, e in enumerate(demos.episodes)]
        times = np.concatenate([cols["stamp_ns"], act_times, summary_times])
        topics = [state_topic] * len(blobs) + [action_topic] * len(actions) + [episode_topic] * len(summaries)
        payloads = blobs + actions + summaries
        order = np.argsort(times, kind="stable").tolist()
        times_list = times.tolist()
        writer.write_many((topics[i], payloads[i], times_list[i]) for i in order)
    return path
