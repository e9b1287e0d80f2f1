# Tests of the control stage (specs: dibs-and-dissipative-controller.md C1-C18, I2;
# ryden-proxy-baseline.md T1-T16; simulator.md 5.3). Release run time: a few seconds.
frdac_add_test(test_control
  SOURCES test_dissipative.cpp test_passivity.cpp test_virtual_surgeon.cpp test_ryden.cpp test_allocation.cpp
  DEPS frdac::control frdac::core)
