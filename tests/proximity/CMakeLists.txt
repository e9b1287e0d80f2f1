frdac_add_test(test_proximity
  SOURCES test_kernels.cpp test_tree.cpp test_query.cpp test_robustness.cpp
  DEPS frdac::proximity)
if(TARGET frdac::phantom)
  target_link_libraries(test_proximity PRIVATE frdac::phantom)
  target_compile_definitions(test_proximity PRIVATE FRDAC_HAVE_PHANTOM=1)
endif()
