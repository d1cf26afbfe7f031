"""A lockstep spin loop: hot subscriptions served straight from a wait set, the rest by an executor.

rclpy's executors rebuild a wait set over every entity of the node (parameter services, timers, ...)
for each callback; measured here that caps a simulator/expert ping-pong near 900 round trips/s with
no work at all. The loop below waits only on the few hot subscriptions (``/sim/action`` in the
simulator, ``/sim/state`` in the expert) and takes their messages directly (about 3x faster), and
every ``housekeeping_s`` gives the executor a non-blocking turn so parameter services, timers and
the other subscriptions are still served. Callbacks run in this one thread either way, so a node
needs no locks.

SIGINT and SIGTERM only set :attr:`StopFlag.requested` (no exception in the middle of a callback or a
bag write); the loop returns at the next message boundary and ``main()`` finalises and exits 0.
"""

from __future__ import annotations

import signal
import time
from collections.abc import Callable, Sequence
from types import FrameType
from typing import Any

from rclpy.executors import ConditionReachedException, Executor, ShutdownException, TimeoutException
from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
from rclpy.node import Node
from rclpy.subscription import Subscription

# Messages taken per hot subscription per wake-up before the loop looks at the others again.
_DRAIN_LIMIT = 64


class StopFlag:
    """Set by SIGINT/SIGTERM (after :meth:`install`) or by the node itself (:meth:`set`)."""

    def __init__(self) -> None:
        self.requested = False
        self.signal: int | None = None

    def set(self) -> None:
        self.requested = True

    def install(self, signums: Sequence[int] = (signal.SIGINT, signal.SIGTERM)) -> None:
        """Replace the handlers of ``signums`` (rclpy's included) with one that only sets the flag."""

        def handler(signum: int, frame: FrameType | None) -> None:
            self.requested = True
            self.signal = signum

        for signum in signums:
            signal.signal(signum, handler)


def _executor_turn(executor: Executor, limit: int = 16) -> None:
    """Run up to ``limit`` callbacks that are ready now (services, timers, other topics; hot ones too)."""
    for _ in range(limit):
        try:
            handler = executor.wait_for_ready_callbacks(timeout_sec=0.0)[0]
        except (TimeoutException, ShutdownException, ConditionReachedException):
            return
        handler()
        if handler.exception() is not None:
            raise handler.exception()


def spin_lockstep(
    node: Node,
    executor: Executor,
    hot: Sequence[tuple[Subscription, Callable[[Any], None]]],
    stop: StopFlag,
    *,
    housekeeping_s: float = 0.01,
) -> None:
    """Serve ``hot`` (subscription, callback) pairs directly and the executor every ``housekeeping_s``.

    Returns when ``stop`` is set or the context shuts down. ``node`` must already be in ``executor``.
    """
    context = node.context
    wait_set = _rclpy.WaitSet(len(hot), 0, 0, 0, 0, 0, context.handle)
    handles = [(sub.handle, sub.msg_type, sub.raw, callback) for sub, callback in hot]
    period_ns = max(1, int(housekeeping_s * 1e9))
    next_housekeeping = time.monotonic_ns()
    while not stop.requested and context.ok():
        now = time.monotonic_ns()
        if now >= next_housekeeping:
            _executor_turn(executor)
            next_housekeeping = time.monotonic_ns() + period_ns
            continue
        wait_set.clear_entities()
        for handle, _type, _raw, _callback in handles:
            wait_set.add_subscription(handle)
        wait_set.wait(next_housekeeping - now)
        for handle, msg_type, raw, callback in handles:
            for _ in range(_DRAIN_LIMIT):
                if stop.requested:
                    return
                with handle:
                    taken = handle.take_message(msg_type, raw)
                if taken is None:
                    break
                callback(taken[0])
