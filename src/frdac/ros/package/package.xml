<?xml version="1.0"?>
<package format="2">
  <name>frdac_ros</name>
  <version>0.1.0</version>
  <description>frdac's ROS 1 adapter: frdac_node (forbidden-region dynamic active constraints over CRTK), mock_psm and sim_camera</description>
  <maintainer email="frdac@example.org">frdac</maintainer>
  <license>unspecified</license>
  <buildtool_depend>catkin</buildtool_depend>
  <depend>roscpp</depend>
  <depend>std_msgs</depend>
  <depend>geometry_msgs</depend>
  <depend>sensor_msgs</depend>
  <depend>visualization_msgs</depend>
  <depend>tf2_ros</depend>
  <depend>crtk_msgs</depend>
</package>
