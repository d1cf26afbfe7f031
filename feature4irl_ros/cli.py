"""The ``feature4irl`` command: one subcommand module per job, each with ``register(subparsers)``.

To add a command, write ``feature4irl_ros/cli_<name>.py`` with ``register(subparsers)`` that adds a
subparser and sets ``func=handler`` (``handler(args) -> int``), and list the module in
``COMMAND_MODULES``. Handlers import heavy modules (rclpy, torch) themselves, so ``--help`` stays fast.
"""

from __future__ import annotations

import argparse
import importlib
import sys
from collections.abc import Sequence

COMMAND_MODULES: tuple[str, ...] = (
    "feature4irl_ros.cli_bag",
    "feature4irl_ros.pipeline",
    "feature4irl_ros.recording",
    "feature4irl_ros.train_expert",
    "feature4irl_ros.experiments",
)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="feature4irl", description="Automated feature selection for IRL on ROS 2.")
    subparsers = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for name in COMMAND_MODULES:
        importlib.import_module(name).register(subparsers)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``feature4irl`` console script; returns the exit status."""
    args = build_parser().parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except ValueError as error:  # BagError, DemonstrationError, ...: user errors with a fix in the message
        print(f"feature4irl {args.command}: error: {error}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        return 130


if __name__ == "__main__":
    sys.exit(main())
