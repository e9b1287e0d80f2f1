# The ROS-vs-in-process consistency check of tests/ros/run_ros_test.sh (closed_loop) runs both on the
# fixed engagement margin: the online error bound's motion and calibration terms depend on the
# wall-clock frame timing and on calibration fiducials that the node is not given (docs/ros.md), so
# with it the two runs differ by design, not by a defect of the adapter.
ours:
  error_bound: false
