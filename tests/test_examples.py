"""The examples a user copies from, run as the README says, against real DDS on this run's domain."""

from __future__ import annotations

import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import pytest
from helpers.processes import stop

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


@pytest.mark.slow
def test_watch_reward_weights_prints_each_epoch_and_the_learned_reward_in_its_namespace(
        tmp_path: Path, rclpy_context: Any) -> None:
    import rclpy
    from feature4irl_msgs.msg import RewardWeights
    from rclpy.executors import SingleThreadedExecutor

    from feature4irl_ros.nodes.qos import LATCHED_QOS

    node = rclpy.create_node("irl", namespace="/robot1", context=rclpy_context)
    executor = SingleThreadedExecutor(context=rclpy_context)
    executor.add_node(node)
    # published before the watcher starts: latched, so it still receives both
    node.create_publisher(RewardWeights, "irl/reward_weights", LATCHED_QOS).publish(
        RewardWeights(feature_names=["s0^2", "1"], weights=[0.25, -1.5], epoch=3, gap_norm=0.5))
    node.create_publisher(RewardWeights, "irl/learned_reward", LATCHED_QOS).publish(
        RewardWeights(feature_names=["s0^2", "1"], weights=[0.125, -1.0], epoch=2, reward_scale=0.5))
    log = tmp_path / "watcher.log"
    watcher = subprocess.Popen([sys.executable, str(EXAMPLES / "watch_reward_weights.py"),
                                "--ros-args", "-r", "__ns:=/robot1"], stdout=open(log, "wb"), stderr=subprocess.STDOUT)
    expected = ("epoch 3 (gap 0.500): s0^2=+0.2500  1=-1.5000",
                "learned reward (scale 0.5, epoch 2): s0^2=+0.1250  1=-1.0000")
    try:
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline and not all(line in log.read_text() for line in expected):
            executor.spin_once(timeout_sec=0.1)
        text = log.read_text()
        assert all(line in text for line in expected), text
    finally:
        rc = stop(watcher)
        executor.shutdown()
        node.destroy_node()
    assert rc == 0, log.read_text()
