"""Print each IRL epoch's reward weights by feature name, and the reward the run hands on when it ends:
run it beside a running `irl` node.

    .venv/bin/python examples/watch_reward_weights.py
    .venv/bin/python examples/watch_reward_weights.py --ros-args -r __ns:=/robot1   # an irl node in /robot1
"""

import rclpy
from feature4irl_msgs.msg import RewardWeights
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

# Same QoS as the irl node's publisher: latched, so the latest weights arrive even if we start late.
LATCHED = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)


def _terms(msg: RewardWeights) -> str:
    return "  ".join(f"{name}={weight:+.4f}" for name, weight in zip(msg.feature_names, msg.weights, strict=True))


class WeightWatcher(Node):
    def __init__(self) -> None:
        super().__init__("reward_weight_watcher")
        # relative: resolves in this node's namespace, like the irl node's publisher
        self.create_subscription(RewardWeights, "irl/reward_weights", self.on_weights, LATCHED)
        self.create_subscription(RewardWeights, "irl/learned_reward", self.on_learned_reward, LATCHED)

    def on_weights(self, msg: RewardWeights) -> None:
        self.get_logger().info(f"epoch {msg.epoch} (gap {msg.gap_norm:.3f}): {_terms(msg)}")

    def on_learned_reward(self, msg: RewardWeights) -> None:
        self.get_logger().info(f"learned reward (scale {msg.reward_scale:.4g}, epoch {msg.epoch}): {_terms(msg)}")


def main() -> None:
    rclpy.init()  # reads --ros-args from sys.argv
    node = WeightWatcher()
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == "__main__":
    main()
