"""feature4irl_ros: automated feature selection for inverse reinforcement learning on ROS 2.

Pure algorithm code lives in :mod:`feature4irl_ros.core` (no rclpy), bag I/O in
:mod:`feature4irl_ros.bags`, ROS 2 nodes in :mod:`feature4irl_ros.nodes`.
"""

__version__ = "0.1.0"
