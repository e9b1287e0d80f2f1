# Tests of the sim stage. The phantom-based checks are compiled in when the phantom library
# provides generate_phantom (phantom.cpp) / Deformation (deformation.cpp); otherwise they skip.
set(_sim_test_deps frdac::sim)
set(_sim_test_defs "")
if(TARGET frdac_phantom)
  get_target_property(_phantom_sources frdac_phantom SOURCES)
  if("phantom.cpp" IN_LIST _phantom_sources)
    list(APPEND _sim_test_deps frdac::phantom)
    list(APPEND _sim_test_defs FRDAC_SIM_HAVE_PHANTOM=1)
  endif()
endif()
frdac_add_test(test_sim
  SOURCES test_primitives.cpp test_camera.cpp test_psm.cpp test_hand_eye.cpp test_trajectory.cpp
  DEPS ${_sim_test_deps})
target_compile_definitions(test_sim PRIVATE ${_sim_test_defs})
