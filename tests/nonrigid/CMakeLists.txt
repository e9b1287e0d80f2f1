frdac_add_test(test_nonrigid SOURCES test_bcpd.cpp test_kernels.cpp DEPS frdac::nonrigid frdac::phantom frdac::core)
