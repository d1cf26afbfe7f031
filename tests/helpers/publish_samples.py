"""Child process: publishes one sample of every feature4irl_msgs type, latched, until killed.

Usage: python publish_samples.py SEED
"""

from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

from feature4irl_ros.nodes.runner import JobNode, run_node
from helpers.msg_samples import ALL_MESSAGES, rclpy_class, sample_dict, to_rclpy

LATCHED = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)


class SamplePublisher(JobNode):
    """Publishes one latched sample of every type, then spins (served by the nodes' own runner)."""

    def __init__(self, seed: int) -> None:
        super().__init__("sample_publisher")
        self.publishers_by_name = {name: self.create_publisher(rclpy_class(name), f"/test/{name}", LATCHED)
                                   for name in ALL_MESSAGES}
        for name, publisher in self.publishers_by_name.items():
            publisher.publish(to_rclpy(name, sample_dict(name, seed)))
        print("published", flush=True)


def main() -> None:
    seed = int(sys.argv[1])
    run_node(lambda: SamplePublisher(seed), sys.argv[2:], "sample_publisher")


if __name__ == "__main__":
    main()
