"""Pure algorithm code of feature4irl_ros. Nothing under this package imports rclpy."""
