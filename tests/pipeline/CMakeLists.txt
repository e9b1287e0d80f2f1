frdac_add_test(test_pipeline SOURCES test_error_bound.cpp test_supervisor.cpp test_command_resync.cpp test_motion_predictor.cpp DEPS frdac::pipeline frdac::proximity)
