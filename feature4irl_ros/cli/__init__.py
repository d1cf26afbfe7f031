"""The ``feature4irl`` command: one subcommand module per job, each with ``register(subparsers)``.

To add a command, write ``feature4irl_ros/cli/<name>.py`` with ``register(subparsers)`` that adds a
subparser and sets ``func=handler`` (``handler(args) -> int``), and list the module in
``COMMAND_MODULES``. Handlers import heavy modules (rclpy, torch) themselves, so ``--help`` stays fast.
"""

from __future__ import annotations

import argparse
import contextlib
import faulthandler
import importlib
import io
import signal
import sys
from collections.abc import Sequence

from feature4irl_ros.cli.stopping import exit_code, stop_on_sigterm
from feature4irl_ros.errors import InputError

COMMAND_MODULES: tuple[str, ...] = (
    "feature4irl_ros.cli.bag",
    "feature4irl_ros.cli.pipeline",
    "feature4irl_ros.cli.record",
    "feature4irl_ros.cli.train_expert",
    "feature4irl_ros.cli.experiments",
    "feature4irl_ros.cli.transfer",
)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="feature4irl", description="Automated feature selection for IRL on ROS 2.")
    subparsers = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for name in COMMAND_MODULES:
        importlib.import_module(name).register(subparsers)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``feature4irl`` console script; returns the exit status.

    ``kill -USR1 <pid>`` prints every thread's Python stack to stderr (a grid or study runs for hours);
    ``kill <pid>`` (SIGTERM) stops it as Ctrl-C does and exits 143.
    """
    args = build_parser().parse_args(argv)
    if sys.__stderr__ is not None:  # the process's own stderr (pytest's capsys swaps sys.stderr for one without a fd)
        with contextlib.suppress(ValueError, io.UnsupportedOperation):
            faulthandler.register(signal.SIGUSR1, file=sys.__stderr__, all_threads=True)
    try:
        with stop_on_sigterm():
            return int(args.func(args) or 0)
    except InputError as error:  # bad input; the message names the thing and the fix (other errors are bugs)
        print(f"feature4irl {args.command}: error: {error}", file=sys.stderr)
        return 2
    except KeyboardInterrupt as stop:
        return exit_code(stop)


