<?xml version="1.0"?>
<!-- A ROS package manifest so that roslaunch / rospack find the node in the build tree
     (<build>/ros/aquaev/); AquaEV is built with CMake, not catkin (docs/ros.md). -->
<package format="2">
  <name>aquaev</name>
  <version>0.1.0</version>
  <description>AquaEV: event-camera stereo SLAM for underwater robots (live node aquaev_node)</description>
  <maintainer email="aquaev@example.invalid">AquaEV</maintainer>
  <license>See LICENSE</license>
  <exec_depend>roscpp</exec_depend>
  <exec_depend>topic_tools</exec_depend>
  <exec_depend>tf2_ros</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
</package>
