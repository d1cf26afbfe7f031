"""``feature4irl bag play``: publish a bag's messages through rclpy, like ``ros2 bag play``.

Messages are published as their recorded CDR bytes (``Publisher.publish(bytes)``), in log-time order,
with RELIABLE QoS. ``rate`` scales the recorded timing; ``rate == 0`` publishes as fast as delivery
allows: after every ``batch`` messages it waits until every subscriber acknowledged them, so a
subscriber with KEEP_ALL history (or a depth above ``batch``) receives every message. Each wait can
last up to a DDS heartbeat period, so batches are large by default.
"""

from __future__ import annotations

import importlib
import time
import warnings
from collections.abc import Callable, Mapping, Sequence
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import rclpy
from rclpy.context import Context
from rclpy.duration import Duration
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from .errors import BagDamageWarning, BagError
from .source import open_bag


@dataclass
class PlayStats:
    """What one play published: ``counts`` per (remapped) topic, wall time ``elapsed_s`` (s)."""

    published: int = 0
    loops: int = 0
    elapsed_s: float = 0.0
    recorded_duration_s: float = 0.0
    counts: dict[str, int] = field(default_factory=dict)


def parse_remaps(items: Sequence[str]) -> dict[str, str]:
    """``["old:=new", ...]`` -> ``{"old": "new"}``."""
    out = {}
    for item in items:
        old, sep, new = item.partition(":=")
        if not sep or not old or not new:
            raise BagError(f"bad remap '{item}': write it as /old/topic:=/new/topic")
        out[old] = new
    return out


def message_class(msgtype: str) -> Any:
    """The rclpy message class of ``pkg/msg/Name``."""
    package, _, name = msgtype.partition("/msg/")
    try:
        return getattr(importlib.import_module(f"{package}.msg"), name)
    except (ImportError, AttributeError) as error:
        raise BagError(f"message type {msgtype} is not importable in rclpy ({error}): install its interface "
                       "package (e.g. ros-jazzy-common-interfaces), or leave the topic out with --topics") from error


def _qos(depth: int) -> QoSProfile:
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=depth, reliability=ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.VOLATILE)


def _wait_acked(publishers: Sequence[Any], timeout: Duration) -> None:
    """Wait until every subscriber acknowledged everything (in parallel: each wait can last a heartbeat)."""
    with ThreadPoolExecutor(max_workers=len(publishers)) as pool:
        list(pool.map(lambda p: p.wait_for_all_acked(timeout), publishers))


def play_bag(
    path: Path | str,
    *,
    rate: float = 1.0,
    loop: bool = False,
    topics: Sequence[str] | None = None,
    remap: Mapping[str, str] | None = None,
    wait_subscribers: int = 0,
    wait_timeout_s: float = 10.0,
    batch: int = 1000,
    max_loops: int | None = None,
    context: Context | None = None,
    log: Callable[[str], None] = print,
) -> PlayStats:
    """Publish the bag at ``path``; returns what was published. ``loop`` repeats until Ctrl-C (or ``max_loops``)."""
    if rate < 0:
        raise BagError(f"--rate must be >= 0 (0 = as fast as possible), got {rate}")
    bag = open_bag(path)
    if bag.damaged:
        warnings.warn(f"{bag.path} is damaged ({'; '.join(bag.problems)}); playing its readable messages",
                      BagDamageWarning, stacklevel=2)
    available = bag.topics()
    chosen = set(topics) if topics else set(available)
    unknown = sorted(chosen - set(available))
    if unknown:
        raise BagError(f"topics {', '.join(unknown)} are not in {bag.path}; its topics are: {bag.describe_topics()}")
    remap = dict(remap or {})
    names = sorted(chosen)
    messages = bag.read(chosen)
    if not len(messages):
        raise BagError(f"{bag.path} has no readable message on {', '.join(names)}")
    start_ns = int(messages.log_time[0])
    index = {name: k for k, name in enumerate(names)}
    schedule = [((int(t) - start_ns) / 1e9, index[topic], data)
                for topic, t, data in zip(messages.topic, messages.log_time.tolist(), messages.payloads, strict=True)]
    stats = PlayStats(recorded_duration_s=(int(messages.log_time[-1]) - start_ns) / 1e9)

    own_context = context is None
    ctx = Context() if context is None else context
    if own_context:
        rclpy.init(context=ctx)
    node = rclpy.create_node("feature4irl_bag_play", context=ctx)
    try:
        publishers = [node.create_publisher(message_class(available[t].msgtype), remap.get(t, t), _qos(max(batch, 100)))
                      for t in names]
        out_names = [remap.get(t, t) for t in names]
        stats.counts = dict.fromkeys(out_names, 0)
        if wait_subscribers > 0:
            deadline = time.monotonic() + wait_timeout_s
            while any(p.get_subscription_count() < wait_subscribers for p in publishers):
                if time.monotonic() > deadline:
                    missing = [n for n, p in zip(out_names, publishers, strict=True)
                               if p.get_subscription_count() < wait_subscribers]
                    raise BagError(f"no {wait_subscribers} subscriber(s) on {', '.join(missing)} after "
                                   f"{wait_timeout_s} s: start the subscribers first, check ROS_DOMAIN_ID, or "
                                   "drop --wait-subscribers")
                time.sleep(0.01)
        log(f"playing {len(schedule)} messages on {len(names)} topics from {bag.path} at rate {rate}")
        begin = time.perf_counter()
        ack = Duration(seconds=10)
        while True:
            loop_start = time.perf_counter()
            pending: set[int] = set()
            for k, (offset_s, topic, payload) in enumerate(schedule):
                if rate > 0:
                    delay = loop_start + offset_s / rate - time.perf_counter()
                    if delay > 0:
                        time.sleep(delay)
                publishers[topic].publish(payload)
                stats.counts[out_names[topic]] += 1
                stats.published += 1
                pending.add(topic)
                if rate == 0 and (k + 1) % batch == 0:
                    for t in pending:
                        publishers[t].wait_for_all_acked(ack)
                    pending.clear()
            _wait_acked(publishers, ack)
            stats.loops += 1
            if not loop or (max_loops is not None and stats.loops >= max_loops):
                break
        stats.elapsed_s = time.perf_counter() - begin
        log(f"published {stats.published} messages in {stats.elapsed_s:.3f} s "
            f"(recorded duration {stats.recorded_duration_s:.3f} s, {stats.loops} loop(s))")
        return stats
    finally:
        node.destroy_node()
        if own_context:
            ctx.try_shutdown()
