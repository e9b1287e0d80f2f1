frdac_add_test(test_pipeline SOURCES test_supervisor.cpp DEPS frdac::pipeline)
