frdac_add_test(test_core
  SOURCES test_closest_point.cpp test_downsample.cpp test_transforms.cpp test_io.cpp test_mesh_ops.cpp test_mesh_topology.cpp
  test_process.cpp
  DEPS frdac::core)
