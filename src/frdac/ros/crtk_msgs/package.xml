<?xml version="1.0"?>
<package format="2">
  <!-- Built in-tree by frdac (Debian has no crtk_msgs package). The .msg files are identical to
       upstream collaborative-robotics/crtk_msgs, so the MD5 sums match a real dVRK's. -->
  <name>crtk_msgs</name>
  <version>1.1.0</version>
  <description>CRTK message definitions (in-tree copy of the upstream definitions for frdac)</description>
  <maintainer email="frdac@example.org">frdac</maintainer>
  <license>MIT</license>
  <buildtool_depend>catkin</buildtool_depend>
  <build_depend>message_generation</build_depend>
  <build_depend>std_msgs</build_depend>
  <exec_depend>message_runtime</exec_depend>
  <exec_depend>std_msgs</exec_depend>
</package>
