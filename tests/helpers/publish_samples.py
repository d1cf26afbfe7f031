"""Child process: publishes one sample of every feature4irl_msgs type, latched, until killed.

Usage: python publish_samples.py SEED
"""

from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

from helpers.msg_samples import ALL_MESSAGES, rclpy_class, sample_dict, to_rclpy

LATCHED = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)


def main() -> None:
    seed = int(sys.argv[1])
    rclpy.init()
    node = rclpy.create_node("sample_publisher")
    try:  # a SIGINT at any point from here on still destroys the node (no DDS teardown at interpreter exit)
        publishers = []
        for name in ALL_MESSAGES:
            pub = node.create_publisher(rclpy_class(name), f"/test/{name}", LATCHED)
            pub.publish(to_rclpy(name, sample_dict(name, seed)))
            publishers.append(pub)
        print("published", flush=True)
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == "__main__":
    main()
