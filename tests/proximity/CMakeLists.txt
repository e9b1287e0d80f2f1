frdac_add_test(test_proximity
  SOURCES test_kernels.cpp test_tree.cpp test_query.cpp test_robustness.cpp test_simd.cpp
  DEPS frdac::proximity)
if(TARGET frdac::phantom)
  target_link_libraries(test_proximity PRIVATE frdac::phantom)
  target_compile_definitions(test_proximity PRIVATE FRDAC_HAVE_PHANTOM=1)
endif()
# The same contracts on the portable kernels (core/simd.hpp), whatever the CPU: the brute-force
# query checks, the robustness cases and the refit's containment.
add_test(NAME Proximity.PortableKernelsKeepTheContracts
         COMMAND test_proximity "--gtest_filter=Simd.EnvironmentSelectsThePath:SegTri.*:Query.D5D6Icosphere1k:Query.D5D6Tube:Query.MultiSegmentSharesBest:Query.Posed*:Robustness.*:SphereTree.D2*:SphereTree.D4*:SphereTree.D14*")
set_tests_properties(Proximity.PortableKernelsKeepTheContracts PROPERTIES
  ENVIRONMENT FRDAC_SIMD=portable LABELS test_proximity TIMEOUT 300)
if(NOT FRDAC_SIMD STREQUAL "auto")
  target_compile_definitions(test_proximity PRIVATE FRDAC_TEST_SIMD_CAPPED=1)
endif()
