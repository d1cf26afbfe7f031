<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>feature4irl_ros</name>
  <version>0.1.0</version>
  <description>Automated feature selection for inverse reinforcement learning as ROS 2 nodes: a gymnasium simulator, an expert recorder writing MCAP bags, a feature selector (polynomial candidates, KDE trajectory likelihoods, F-statistic ranking) and a MaxEnt IRL node with PPO/SAC retraining.</description>
  <maintainer email="maintainers@feature4irl.dev">feature4irl_ros maintainers</maintainer>
  <license>MIT</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>feature4irl_msgs</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-sklearn</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <!-- Not in rosdep's keys on every platform: installed with pip (requirements/requirements.txt):
       gymnasium, stable-baselines3, torch, rosbags, mcap, mcap-ros2-support. -->

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
