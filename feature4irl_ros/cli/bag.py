"""``feature4irl bag info|play``."""

from __future__ import annotations

import argparse
import json
from typing import Any


def register(subparsers: Any) -> None:
    """Add ``bag`` with its ``info`` and ``play`` subcommands."""
    bag = subparsers.add_parser("bag", help="inspect or replay rosbag2 MCAP bags")
    commands = bag.add_subparsers(dest="bag_command", required=True, metavar="SUBCOMMAND")

    info = commands.add_parser("info", help="topics, counts, duration, episodes and custom_data of a bag")
    info.add_argument("bag", help="bag directory or .mcap file")
    info.add_argument("--json", action="store_true", help="print JSON for scripts")
    info.add_argument("--state-topic", default=None, help="state topic to summarise episodes of")
    info.set_defaults(func=_info)

    play = commands.add_parser("play", help="publish a bag's messages through rclpy with the recorded timing")
    play.add_argument("bag", help="bag directory or .mcap file")
    play.add_argument("--rate", type=float, default=1.0, help="speed factor; 0 = as fast as reliable delivery allows")
    play.add_argument("--loop", action="store_true", help="repeat until Ctrl-C")
    play.add_argument("--topics", nargs="+", default=None, metavar="TOPIC", help="play only these topics")
    play.add_argument("--remap", nargs="+", default=[], metavar="OLD:=NEW", help="publish OLD on NEW")
    play.add_argument("--wait-subscribers", type=int, default=0, metavar="N",
                      help="wait until every played topic has N subscribers before starting")
    play.add_argument("--wait-timeout", type=float, default=10.0, metavar="S", help="give up waiting after S s")
    play.add_argument("--batch", type=int, default=1000,
                      help="with --rate 0, wait for acknowledgements after every BATCH messages")
    play.set_defaults(func=_play)


def _info(args: argparse.Namespace) -> int:
    from feature4irl_ros.bags.info import bag_info, format_info

    info = bag_info(args.bag, state_topic=args.state_topic)
    print(json.dumps(info, indent=2) if args.json else format_info(info))
    return 0


def _play(args: argparse.Namespace) -> int:
    from feature4irl_ros.bags.play import parse_remaps, play_bag

    play_bag(args.bag, rate=args.rate, loop=args.loop, topics=args.topics, remap=parse_remaps(args.remap),
             wait_subscribers=args.wait_subscribers, wait_timeout_s=args.wait_timeout, batch=max(1, args.batch))
    return 0
