# Tests of the control stage: controller C1-C18 and I2, Rydén proxy T1-T16, virtual surgeon
# (the IDs are defined in docs/control.md, "Tests"). Release run time: a few seconds.
frdac_add_test(test_control
  SOURCES test_dissipative.cpp test_passivity.cpp test_virtual_surgeon.cpp test_ryden.cpp test_allocation.cpp
  DEPS frdac::control frdac::core)
