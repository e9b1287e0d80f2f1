frdac_add_test(test_phantom SOURCES test_phantom.cpp test_deformation.cpp
               DEPS frdac::phantom frdac::core)
