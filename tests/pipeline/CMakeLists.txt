frdac_add_test(test_pipeline SOURCES test_supervisor.cpp test_command_resync.cpp DEPS frdac::pipeline frdac::proximity)
