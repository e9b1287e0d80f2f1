# The ROS-vs-in-process consistency check of tests/ros/run_ros_test.sh (closed_loop) runs both on the
# fixed engagement margin: the online error bound's motion and registration terms follow the
# wall-clock frame timing in ROS and the simulated one in-process (docs/ros.md), so with it the two
# runs differ by design, not by a defect of the adapter.
ours:
  error_bound: false
