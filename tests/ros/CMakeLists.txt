# Tests of the ROS adapter (only when the ROS stage is built).
if(NOT TARGET frdac_ros)
  return()
endif()
# Logic without a roscore: cloud parsing, gate, conversions, marker contents.
frdac_add_test(test_ros_adapter SOURCES test_ros_adapter.cpp DEPS frdac::ros frdac::proximity)
set_target_properties(test_ros_adapter PROPERTIES CXX_STANDARD 17)  # ROS message headers (see src/frdac/ros/engine.hpp)
# The engine behind the nodes (C++20, no ROS): start-up errors, holds, the mock arm's semantics.
frdac_add_test(test_ros_core SOURCES test_ros_core.cpp DEPS frdac::ros_core frdac::proximity)

# Closed-loop runs over ROS (mock_psm + sim_camera + frdac_node + rosbag), each on its own roscore
# port so that they may run in parallel; each cleans up every process it started (scripts/ros-sim).
foreach(mode_port closed_loop:11571 faults:11572 teleop:11573)
  string(REPLACE ":" ";" mp ${mode_port})
  list(GET mp 0 mode)
  list(GET mp 1 port)
  add_test(NAME ros_${mode} COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/run_ros_test.sh ${mode} ${port} ${CMAKE_BINARY_DIR})
  # Own ports, so they could run side by side; ctest runs each alone (RUN_SERIAL): the nodes use
  # about a core and a half of this 2-core machine, and the checks are wall-clock rates and a
  # trajectory finished in a fixed wall-time window. Beside a long study test in CI the frdac node
  # started 20 s late and ros_faults / ros_teleop failed their windows.
  set_tests_properties(ros_${mode} PROPERTIES TIMEOUT 300 LABELS ros RUN_SERIAL TRUE)
endforeach()
add_dependencies(test_ros_adapter frdac_ros_nodes)
# Package files without a roscore: RViz config, launch files (roslaunch --nodes/--dump-params), crtk_msgs MD5s.
add_test(NAME ros_package_files COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/check_package.py ${CMAKE_BINARY_DIR})
set_tests_properties(ros_package_files PROPERTIES TIMEOUT 60 LABELS ros)
