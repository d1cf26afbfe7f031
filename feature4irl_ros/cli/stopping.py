"""How a command stops on a signal: SIGTERM takes Ctrl-C's path (KeyboardInterrupt), exit code 128 + signal."""

from __future__ import annotations

import contextlib
import signal
import threading
from collections.abc import Iterator


class Terminated(KeyboardInterrupt):
    """SIGTERM arrived: raised in the main thread like Ctrl-C's KeyboardInterrupt, so the same cleanup runs."""


def exit_code(stop: KeyboardInterrupt) -> int:
    """128 + the signal's number, as a shell reports it: 143 after SIGTERM, 130 after Ctrl-C."""
    return 128 + (signal.SIGTERM if isinstance(stop, Terminated) else signal.SIGINT)


@contextlib.contextmanager
def stop_on_sigterm() -> Iterator[None]:
    """Inside this block SIGTERM (``kill``, a service manager) stops the command as Ctrl-C does: finished
    cells and checkpoints kept, workers and child nodes stopped. Left alone outside the main thread (only
    it can set handlers), when the caller ignores SIGTERM, or when a handler is already set."""
    main_thread = threading.current_thread() is threading.main_thread()
    if not main_thread or signal.getsignal(signal.SIGTERM) is not signal.SIG_DFL:
        yield
        return

    def raise_terminated(signum: int, frame: object) -> None:
        raise Terminated(f"signal {signum}")

    signal.signal(signal.SIGTERM, raise_terminated)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, signal.SIG_DFL)
