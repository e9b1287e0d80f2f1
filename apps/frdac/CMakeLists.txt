# The `frdac` CLI. Each sub-command is a cmd_*.cpp file that registers itself (command.hpp).
file(GLOB FRDAC_CLI_COMMANDS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cmd_*.cpp)
add_executable(frdac main.cpp register_inputs.cpp ${FRDAC_CLI_COMMANDS})
target_link_libraries(frdac PRIVATE frdac::options CLI11::CLI11 nlohmann_json::nlohmann_json fmt::fmt
  ${FRDAC_STAGE_TARGETS} ${FRDAC_CLI_EXTRA_LIBS})
target_compile_definitions(frdac PRIVATE FRDAC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
install(TARGETS frdac RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

if(FRDAC_BUILD_TESTS)
  # CLI-level checks of the outputs the issues name (files, tables), on small inputs: each runs
  # tests/cli/<script>.cmake with the frdac executable and a scratch directory (OUT).
  function(frdac_cli_test name script out)
    add_test(NAME ${name}
             COMMAND ${CMAKE_COMMAND} -DFRDAC=$<TARGET_FILE:frdac> -DOUT=${CMAKE_CURRENT_BINARY_DIR}/${out} ${ARGN}
                     -P ${PROJECT_SOURCE_DIR}/tests/cli/${script}.cmake)
    set_tests_properties(${name} PROPERTIES TIMEOUT 300)
  endfunction()
  frdac_cli_test(Cli.StudyRegistrationWritesJsonTableAndFigure study_registration test_study_registration)
  frdac_cli_test(Cli.BenchRegistrationRunsWithTheOpen3DBaselines bench_registration test_bench_registration -DNM=${CMAKE_NM})
  frdac_cli_test(Cli.BenchProximityPrintsTheJsonInterfaceAndTheTrace bench_proximity test_bench_proximity
    -DWITH_BASELINES=${FRDAC_WITH_BASELINES})
  frdac_cli_test(Cli.BadInputGivesAClearErrorANonZeroExitAndLosesNothing hardening hardening)
  frdac_cli_test(Cli.AFailedWriteNeverReplacesAGoodFileAndExitsNonZero full_disk full_disk)
  frdac_cli_test(Cli.RegisterOnFilesWithClearFailures register register)
endif()
