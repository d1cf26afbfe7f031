"""Recording rosbag2 bags (metadata.yaml version 9 + zstd-chunked MCAP) with rosbags' ``Writer``.

Messages are serialised with the typestore (``serialize_cdr``) and written through rosbags' public
``Writer.add_connection``/``Writer.write``; custom_data goes through ``Writer.set_custom_data`` into
``metadata.yaml``. Durability comes from the one seam in :mod:`.storage`: custom_data is also written
as an MCAP metadata record up front, and the pending chunk is handed to the OS every
``flush_every_s`` seconds (on the next write and from a background thread while idle), so a recorder
killed with SIGKILL loses at most that much. :meth:`BagWriter.close` writes summary, footer and
``metadata.yaml``.
"""

from __future__ import annotations

import atexit
import contextlib
import json
import signal
import threading
import time
import weakref
from collections.abc import Iterable, Iterator, Mapping, Sequence
from pathlib import Path
from types import FrameType, TracebackType
from typing import Any

import numpy as np
from rosbags.interfaces import Connection
from rosbags.rosbag2.enums import CompressionFormat, CompressionMode

from feature4irl_ros import __version__
from feature4irl_ros.core.demos import Demonstrations
from feature4irl_ros.msgs.typestore import MSG_NAMES, type_name, typestore

from .errors import BagError
from .source import CUSTOM_DATA_RECORD  # MCAP metadata record with custom_data, written first (survives SIGKILL)
from .storage import RosbagWriter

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
        self._writer = RosbagWriter(self.path)
        self._writer.set_compression(CompressionMode.STORAGE, CompressionFormat.ZSTD)
        for key, value in data.items():
            self._writer.set_custom_data(key, value)
        self._writer.open()
        self._writer.mcap.add_metadata(CUSTOM_DATA_RECORD, data)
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
                self._writer.write(connection, int(timestamp_ns), cdr)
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
        """Append (topic, CDR, timestamp ns) messages in order (the expert's buffered episodes)."""
        for topic, cdr, timestamp_ns in items:
            self.write_cdr(topic, cdr, timestamp_ns)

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
        self._writer.mcap.flush()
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
    """Writes the expert's recording layout (/sim/state, /sim/action, /demo/episode) into a BagWriter.

    Times are ns since the epoch; every message's header stamp is its log time.
    """

    def __init__(self, writer: BagWriter, *, env_id: str, state_topic: str = STATE_TOPIC,
                 action_topic: str = ACTION_TOPIC, episode_topic: str = EPISODE_TOPIC) -> None:
        self.writer = writer
        self.env_id = env_id
        self.topics = (state_topic, action_topic, episode_topic)
        writer.add_topic(state_topic, "EnvState")
        writer.add_topic(action_topic, "Action")
        writer.add_topic(episode_topic, "EpisodeSummary")
        types = typestore().types
        self._header, self._time = types["std_msgs/msg/Header"], types["builtin_interfaces/msg/Time"]
        self._state, self._action, self._summary = (types[type_name(n)] for n in ("EnvState", "Action",
                                                                                  "EpisodeSummary"))

    def _stamp(self, stamp_ns: int) -> Any:
        sec, nanosec = divmod(int(stamp_ns), 1_000_000_000)
        return self._header(stamp=self._time(sec=sec, nanosec=nanosec), frame_id="")

    def state(self, stamp_ns: int, *, episode: int, step: int, observation: Sequence[float],
              action: Sequence[float] = (), reward: float = 0.0, reset_seed: int = -1,
              terminated: bool = False, truncated: bool = False) -> None:
        self.writer.write(self.topics[0], self._state(
            header=self._stamp(stamp_ns), env_id=self.env_id, episode=episode, step=step,
            observation=np.asarray(observation, dtype=np.float64), action=np.asarray(action, dtype=np.float64),
            reward=reward, learned_reward=float("nan"), feature_set_id="", reset_seed=reset_seed,
            terminated=terminated, truncated=truncated), stamp_ns)

    def action(self, stamp_ns: int, *, episode: int, step: int, data: Sequence[float]) -> None:
        self.writer.write(self.topics[1], self._action(header=self._stamp(stamp_ns), episode=episode, step=step,
                                                       data=np.asarray(data, dtype=np.float64)), stamp_ns)

    def episode_end(self, stamp_ns: int, *, episode: int, length: int, true_return: float, reset_seed: int,
                    terminated: bool, truncated: bool) -> None:
        """One EpisodeSummary (learned return NaN)."""
        self.writer.write(self.topics[2], self._summary(
            header=self._stamp(stamp_ns), env_id=self.env_id, episode=episode, length=length,
            true_return=true_return, learned_return=float("nan"), reset_seed=reset_seed, terminated=terminated,
            truncated=truncated), stamp_ns)


def write_demonstrations(
    path: Path | str,
    demos: Demonstrations,
    *,
    env_id: str,
    custom_data: Mapping[str, str] | None = None,
    start_ns: int = 1_700_000_000_000_000_000,
    step_ns: int = 20_000_000,
) -> Path:
    """Write ``demos`` in the expert's recording layout through :class:`EnvStateRecorder`; returns the bag.

    Episode i (states ``(T+1, d)``, actions ``(T, m)`` or ``(T+1, m)``) becomes EnvStates of steps 0..T,
    step t carrying ``actions[t-1]``/``rewards[t-1]`` (NaN rewards when unknown), one Action per action
    (answering the state of its index), and one EpisodeSummary. Message times advance by ``step_ns``
    (>= 4) per state from ``start_ns``; actions follow their state by ``step_ns / 2``, summaries the
    final state by ``3 step_ns / 4``.
    """
    if step_ns < 4:
        raise BagError(f"step_ns must be >= 4 ns, got {step_ns}")
    data = {"env_id": env_id, "state_names": json.dumps(list(demos.state_names)), **dict(custom_data or {})}
    path = Path(path)
    with BagWriter(path, custom_data=data) as writer:
        recorder = EnvStateRecorder(writer, env_id=env_id)
        stamp = start_ns
        for index, episode in enumerate(demos.episodes):
            seed = int(episode.metadata.get("reset_seed", -1))
            actions, rewards, last = episode.actions, episode.rewards, episode.length - 1
            for step, observation in enumerate(episode.states):
                recorder.state(stamp, episode=index, step=step, observation=observation,
                               action=actions[step - 1] if step and actions is not None else (),
                               reward=(float(rewards[step - 1]) if rewards is not None else float("nan"))
                               if step else 0.0, reset_seed=seed,
                               terminated=step == last and episode.terminated,
                               truncated=step == last and episode.truncated)
                if actions is not None and step < len(actions):
                    recorder.action(stamp + step_ns // 2, episode=index, step=step, data=actions[step])
                if step == last:
                    recorder.episode_end(stamp + 3 * step_ns // 4, episode=index, length=last,
                                         true_return=episode.true_return, reset_seed=seed,
                                         terminated=episode.terminated, truncated=episode.truncated)
                stamp += step_ns
    return path
