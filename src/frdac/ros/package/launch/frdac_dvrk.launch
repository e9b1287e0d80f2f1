<!-- frdac_node against a real dVRK PSM and a depth camera (docs/ros.md).
     roslaunch frdac_ros frdac_dvrk.launch arm:=PSM1 cloud:=/camera/depth/color/points
     Needs: the dVRK console with the CRTK ROS bridge, the camera driver, and the hand-eye result
     T_psmbase_camera. Frame R is the frame of the arm's measured_cp / setpoint_cp / servo_cp (the arm's
     base frame as configured on the dVRK; with SUJs that is not PSM1_base): calibrate the camera to that
     frame, name it in robot_frame, and set ~rcm to the RCM in it. The hand-eye result goes either in
     the parameter file, as hand_eye:="[x, y, z, qx, qy, qz, qw]" (metres, unit quaternion), or on tf
     (robot_frame <- camera_frame, e.g. from your calibration tool's static transform publisher).
     frdac_node streams servo_cp only while the arm is ENABLED and homed; enable and home it first. -->
<launch>
  <arg name="arm" default="PSM1"/>
  <arg name="cloud" default="/camera/depth/points"/>
  <arg name="camera_frame" default="camera_depth_optical_frame"/>
  <arg name="robot_frame" default="$(arg arm)_base"/>
  <arg name="params" default="$(find frdac_ros)/config/frdac_node.yaml"/>
  <arg name="model_mesh" default="procedural"/>
  <arg name="model_units" default="m"/>
  <arg name="reference" default="scenario"/>
  <arg name="hand_eye" default=""/>
  <arg name="rviz" default="false"/>

  <node pkg="frdac_ros" type="frdac_node" name="frdac_node" output="screen" required="true">
    <rosparam command="load" file="$(arg params)"/>
    <param name="arm_ns" value="/$(arg arm)"/>
    <param name="cloud_topic" value="$(arg cloud)"/>
    <param name="camera_frame" value="$(arg camera_frame)"/>
    <param name="robot_frame" value="$(arg robot_frame)"/>
    <param name="model_mesh" value="$(arg model_mesh)"/>
    <param name="model_units" value="$(arg model_units)"/>
    <param name="reference" value="$(arg reference)"/>
    <rosparam if="$(eval hand_eye != '')" param="T_psmbase_camera" subst_value="true">$(arg hand_eye)</rosparam>
  </node>

  <node if="$(arg rviz)" pkg="rviz" type="rviz" name="rviz" args="-d $(find frdac_ros)/rviz/frdac.rviz"/>
</launch>
