"""``feature4irl bag info|play|export``."""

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

    export = commands.add_parser("export", help="write a bag's demonstrations for another learner (imitation)")
    export.add_argument("bags", nargs="+", help="bag directories or .mcap files")
    export.add_argument("--format", choices=["imitation"], default="imitation",
                        help="imitation: one .npz of observations, actions and episode ends (see bags/export.py)")
    export.add_argument("--out", required=True, help="file to write, e.g. demos.npz")
    export.add_argument("--env", default=None, help="gymnasium id (default: the env_id the bag records)")
    export.add_argument("--state-topic", default=None, help="state topic (default: the bag's only state topic)")
    export.set_defaults(func=_export)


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


def _export(args: argparse.Namespace) -> int:
    import gymnasium as gym

    from feature4irl_ros.bags.errors import BagError
    from feature4irl_ros.bags.export import export_imitation
    from feature4irl_ros.bags.reader import read_demonstrations
    from feature4irl_ros.core.tasks import make_env

    demos = read_demonstrations(args.bags, state_topic=args.state_topic)
    env_id = args.env or demos.env_id
    if not env_id:
        raise BagError(f"{args.bags[0]} records no env id: pass --env with the gymnasium id of its actions")
    env = make_env(env_id)
    discrete = isinstance(env.action_space, gym.spaces.Discrete)
    env.close()
    counts = export_imitation(demos, args.out, discrete_actions=discrete)
    for key, value in {"format": args.format, "env_id": env_id, **counts, "out": args.out}.items():
        print(f"{key}={value}")
    return 0
