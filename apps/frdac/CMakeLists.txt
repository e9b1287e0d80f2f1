# The `frdac` CLI. Each sub-command is a cmd_*.cpp file that registers itself (command.hpp).
file(GLOB FRDAC_CLI_COMMANDS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cmd_*.cpp)
add_executable(frdac main.cpp ${FRDAC_CLI_COMMANDS})
target_link_libraries(frdac PRIVATE frdac::options CLI11::CLI11 nlohmann_json::nlohmann_json fmt::fmt
  ${FRDAC_STAGE_TARGETS} ${FRDAC_CLI_EXTRA_LIBS})
target_compile_definitions(frdac PRIVATE FRDAC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
install(TARGETS frdac RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

if(FRDAC_BUILD_TESTS)
  # CLI-level checks of the outputs the issues name (files, tables), on small inputs.
  add_test(NAME Cli.StudyRegistrationWritesJsonTableAndFigure
           COMMAND ${CMAKE_COMMAND} -DFRDAC=$<TARGET_FILE:frdac> -DOUT=${CMAKE_CURRENT_BINARY_DIR}/test_study_registration
                   -P ${PROJECT_SOURCE_DIR}/tests/cli/study_registration.cmake)
  set_tests_properties(Cli.StudyRegistrationWritesJsonTableAndFigure PROPERTIES TIMEOUT 300)
  add_test(NAME Cli.BenchRegistrationRunsWithTheOpen3DAnchors
           COMMAND ${CMAKE_COMMAND} -DFRDAC=$<TARGET_FILE:frdac> -DNM=${CMAKE_NM}
                   -P ${PROJECT_SOURCE_DIR}/tests/cli/bench_registration.cmake)
  set_tests_properties(Cli.BenchRegistrationRunsWithTheOpen3DAnchors PROPERTIES TIMEOUT 300)
  add_test(NAME Cli.BenchProximityPrintsTheJsonInterfaceAndTheTrace
           COMMAND ${CMAKE_COMMAND} -DFRDAC=$<TARGET_FILE:frdac> -DOUT=${CMAKE_CURRENT_BINARY_DIR}/test_bench_proximity
                   -P ${PROJECT_SOURCE_DIR}/tests/cli/bench_proximity.cmake)
  set_tests_properties(Cli.BenchProximityPrintsTheJsonInterfaceAndTheTrace PROPERTIES TIMEOUT 300)
  add_test(NAME Cli.BadInputGivesAClearErrorANonZeroExitAndLosesNothing
           COMMAND ${CMAKE_COMMAND} -DFRDAC=$<TARGET_FILE:frdac> -DOUT=${CMAKE_CURRENT_BINARY_DIR}/hardening
                   -P ${PROJECT_SOURCE_DIR}/tests/cli/hardening.cmake)
  set_tests_properties(Cli.BadInputGivesAClearErrorANonZeroExitAndLosesNothing PROPERTIES TIMEOUT 300)
  add_test(NAME Cli.AFailedWriteNeverReplacesAGoodFileAndExitsNonZero
           COMMAND ${CMAKE_COMMAND} -DFRDAC=$<TARGET_FILE:frdac> -DOUT=${CMAKE_CURRENT_BINARY_DIR}/full_disk
                   -P ${PROJECT_SOURCE_DIR}/tests/cli/full_disk.cmake)
  set_tests_properties(Cli.AFailedWriteNeverReplacesAGoodFileAndExitsNonZero PROPERTIES TIMEOUT 300)
endif()
