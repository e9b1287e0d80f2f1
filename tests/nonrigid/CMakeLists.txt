frdac_add_test(test_nonrigid SOURCES test_bcpd.cpp DEPS frdac::nonrigid frdac::phantom frdac::core)
