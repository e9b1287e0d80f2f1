<!-- The closed loop with no hardware, as scripts/ros-sim starts it (without the bag and the private
     master): mock_psm + sim_camera + frdac_node, and mock_mtm for a teleop-* scenario.
     roslaunch frdac_ros frdac_sim.launch rviz:=true   (scenario:=teleop-dynamic-fast for teleoperation) -->
<launch>
  <arg name="scenario" default="dynamic-fast"/>
  <arg name="run" default="1"/>
  <arg name="rviz" default="false"/>
  <node pkg="frdac_ros" type="mock_psm" name="mock_psm" output="screen">
    <param name="scenario" value="$(arg scenario)"/>
    <param name="run" value="$(arg run)"/>
  </node>
  <node pkg="frdac_ros" type="sim_camera" name="sim_camera" output="screen">
    <param name="scenario" value="$(arg scenario)"/>
    <param name="run" value="$(arg run)"/>
    <!-- world time 0 when frdac_node's loop starts (its first status message), as in frdac::study -->
    <param name="start_after_topic" value="/frdac/status"/>
  </node>
  <node if="$(eval scenario.startswith('teleop-'))" pkg="frdac_ros" type="mock_mtm" name="mock_mtm" output="screen">
    <param name="scenario" value="$(arg scenario)"/>
    <param name="run" value="$(arg run)"/>
  </node>
  <node pkg="frdac_ros" type="frdac_node" name="frdac_node" output="screen" required="true">
    <rosparam command="load" file="$(find frdac_ros)/config/frdac_node.yaml"/>
    <param name="scenario" value="$(arg scenario)"/>
  </node>
  <node if="$(arg rviz)" pkg="rviz" type="rviz" name="rviz" args="-d $(find frdac_ros)/rviz/frdac.rviz"/>
</launch>
