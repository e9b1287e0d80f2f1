frdac_add_test(test_study SOURCES test_study.cpp DEPS frdac::study TIMEOUT 900)
