cmake_minimum_required(VERSION 3.8)
project(feature4irl_msgs)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(std_msgs REQUIRED)

# The .msg files in msg/ are the single source of truth: the rosbags typestore of
# feature4irl_ros reads the same files (tests check that this list and msg/ agree).
rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/Action.msg"
  "msg/EnvState.msg"
  "msg/EpisodeSummary.msg"
  "msg/FeatureSet.msg"
  "msg/IrlStatus.msg"
  "msg/RewardWeights.msg"
  DEPENDENCIES std_msgs
)

ament_export_dependencies(rosidl_default_runtime)
ament_package()
