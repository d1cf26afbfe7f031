"""ROS 2 nodes of feature4irl_ros: one thin Node subclass per module, each with a ``main()``."""
