"""The ``main()`` of every node: Jazzy's init / spin / shutdown pattern around one :class:`JobNode`.

Signals are rclpy's own (``rclpy.init()`` installs its SIGINT and SIGTERM handlers): a signal shuts the
context down, the spin ends with ``ExternalShutdownException`` after the running callback and
:meth:`JobNode.close` finalises (bag, checkpoints) before the process exits 0. rclpy's handler also
calls Python's, whose default raises ``KeyboardInterrupt`` inside whatever callback is running (a state
written to the bag but not yet counted), so Python's SIGINT handler is set to only log. rclpy shuts the
context down from its own thread, so a callback that publishes meanwhile, or the executor's own next rcl
call, raises ``RCLError`` (a RuntimeError): after a shutdown that is the signal, not a bug, and the node
finalises and exits 0. Such an exit skips the interpreter's teardown (``os._exit``): rclpy 7.1.6's
EventsExecutor, once a spin raised that way, aborts the process when it is destroyed ("Destroying
callback manager with callbacks remaining", SIGABRT).
"""

from __future__ import annotations

import os
import signal
import sys
import threading
from collections.abc import Callable
from types import FrameType
from typing import NoReturn

import rclpy
from rclpy.executors import Executor, ExternalShutdownException, SingleThreadedExecutor
from rclpy.experimental import EventsExecutor
from rclpy.node import Node
from rclpy.task import Future

from feature4irl_ros.errors import InputError

# rclpy 7.1.6's EventsExecutor never returns from a spin without a timeout (not even for a done
# future or a signal): the loop below spins in bounded slices.
_SPIN_SLICE_S = 1.0
EXECUTORS: dict[str, Callable[[], Executor]] = {"events": EventsExecutor, "single": SingleThreadedExecutor}


class JobNode(Node):
    """A node that ends by completing :attr:`finished` with its exit code (0 = done, 2 = bad input)."""

    def __init__(self, name: str) -> None:
        super().__init__(name)
        self.finished = Future()
        self.executor_kind = "events"
        self._workers: list[threading.Thread] = []

    def finish(self, exit_code: int = 0) -> None:
        """Ends the spin (from a callback or another thread); the first code set wins."""
        if not self.finished.done():
            self.finished.set_result(exit_code)

    def close(self) -> None:
        """Finalises what the node wrote (called once, also after a signal or an error)."""

    def start_worker(self, job: Callable[[], None], name: str) -> threading.Thread:
        """Runs ``job`` in a thread beside the spin, so parameter services keep answering.

        An exception in ``job`` ends the node with it (an :class:`InputError`: exit 2, else a traceback).
        """

        def run() -> None:
            try:
                job()
            except BaseException as error:
                if not self.finished.done():
                    self.finished.set_exception(error)

        thread = threading.Thread(target=run, name=name, daemon=True)
        self._workers.append(thread)
        thread.start()
        return thread

    def join_workers(self, timeout_s: float = 30.0) -> None:
        """Waits for the workers once :attr:`finished` is done.

        Future sets its state before it schedules its done callbacks on the executor, so a worker that
        ended the job may still be inside ``executor.create_task``: tearing the executor down under it
        crashed the selector once (SIGSEGV on an error exit).
        """
        for thread in self._workers:
            thread.join(timeout=timeout_s)


def run_node(make_node: Callable[[], JobNode], args: list[str] | None, name: str) -> NoReturn:
    """Inits rclpy, spins ``make_node()`` until it finishes or a signal arrives, exits with its code.

    An :class:`InputError` (bad parameter, file, bag) is logged as one fatal line and exits 2; any
    other exception is a bug and keeps its traceback.
    """
    spinning = threading.Event()
    _defer_sigint_to_rclpy(name, spinning)
    rclpy.init(args=args)
    node: JobNode | None = None
    exit_code = 0
    cut_short = False
    try:
        node = make_node()
        executor = EXECUTORS[node.executor_kind]()
        executor.add_node(node)
        spinning.set()
        while rclpy.ok() and not node.finished.done():
            executor.spin_until_future_complete(node.finished, timeout_sec=_SPIN_SLICE_S)
        exit_code = int(node.finished.result() or 0) if node.finished.done() else 0
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except InputError as error:
        (node.get_logger() if node else rclpy.logging.get_logger(name)).fatal(str(error))
        exit_code = 2
    except RuntimeError as error:  # rclpy's RCLError
        if rclpy.ok():
            raise
        # rclpy's signal thread shut the context down while the spin ran; it ended at its next rcl call
        rclpy.logging.get_logger(name).info(f"the spin was cut short by the shutdown: {error}")
        cut_short = True
    finally:
        if node is not None:
            node.close()
            if node.finished.done():
                node.join_workers()
            node.destroy_node()
        rclpy.try_shutdown()
    if cut_short:  # finalised above; the executor's destructor would abort (module docstring)
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(exit_code)
    raise SystemExit(exit_code)


def _defer_sigint_to_rclpy(name: str, spinning: threading.Event) -> None:
    """Once ``spinning`` is set, Python's SIGINT handler only logs and rclpy's handler stops the spin.

    Before that (node construction) SIGINT raises ``KeyboardInterrupt`` as usual. Set before
    ``rclpy.init``: ``signal.signal`` after it would replace rclpy's handler.
    """

    def defer(signum: int, frame: FrameType | None) -> None:
        if not spinning.is_set():
            raise KeyboardInterrupt
        rclpy.logging.get_logger(name).info("SIGINT: finishing the running callback, then finalising")

    if threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGINT, defer)
