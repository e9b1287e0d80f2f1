frdac_add_test(test_registration
  SOURCES test_max_clique.cpp test_robust_solver.cpp test_features_affine.cpp test_tracker.cpp test_bunny.cpp test_pair_rows.cpp
  DEPS frdac::registration)
