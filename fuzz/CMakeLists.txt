# Fuzz targets of the parsers (docs/hardening.md, "Fuzzing"): one libFuzzer harness fuzz_<name>.cpp
# per parser, seed inputs in corpus/<name>/, every input that once found a bug in
# regressions/<name>/ (kept forever), libFuzzer dictionaries in dict/<name>.dict.
#  - Every build with tests: fuzz_<name>_replay (the harness + replay_main.cpp, any compiler) and
#    the ctest test of the same name (label `fuzz`), which runs the harness over corpus/<name>/ and
#    regressions/<name>/, so a crash input stays a regression test in the normal test suite.
#  - FRDAC_BUILD_FUZZERS=ON with Clang: the libFuzzer binaries fuzz_<name> (all of them: target
#    frdac_fuzzers; their names: <build>/fuzz/fuzzers.txt), linked with
#    -fsanitize=fuzzer,address,undefined; the frdac libraries they link are compiled with
#    -fsanitize=fuzzer-no-link,address,undefined so that coverage reaches the parsers. UBSan is
#    fatal (-fno-sanitize-recover=all), so libFuzzer sees every report. scripts/fuzz builds and
#    runs them in build/fuzz.
# fuzz_pointcloud2 exists when the ROS adapter is built (target frdac_ros). It compiles the parser's
# source (src/frdac/ros/cloud.cpp) itself rather than linking frdac::ros, whose engine needs the
# whole pipeline: the fuzz build then compiles only core, experiment and the harnesses.

set(_fuzz_clang OFF)
if(FRDAC_BUILD_FUZZERS)
  if(CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    set(_fuzz_clang ON)
  else()
    message(STATUS "fuzz: FRDAC_BUILD_FUZZERS=ON needs Clang for libFuzzer (the compiler is "
                   "${CMAKE_CXX_COMPILER_ID}); only the replay executables are built")
  endif()
endif()

set(_fuzz_sanitize -fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer)
if(_fuzz_clang)
  # Coverage and sanitizers in the parsers' libraries; consumers link the sanitizer runtimes.
  foreach(lib frdac_core frdac_experiment)
    target_compile_options(${lib} PRIVATE -fsanitize=fuzzer-no-link ${_fuzz_sanitize})
    target_link_options(${lib} INTERFACE $<BUILD_INTERFACE:-fsanitize=address,undefined>)
  endforeach()
endif()

set(FRDAC_FUZZERS "")
# frdac_add_fuzzer(<name> [CXX17] [SOURCES <extra sources>] [DEPS <libraries>] [SYSTEM_INCLUDES <dirs>])
function(frdac_add_fuzzer name)
  cmake_parse_arguments(ARG "CXX17" "" "SOURCES;DEPS;SYSTEM_INCLUDES" ${ARGN})
  set(variants fuzz_${name}_replay)
  if(_fuzz_clang)
    list(APPEND variants fuzz_${name})
  endif()
  foreach(target IN LISTS variants)
    add_executable(${target} fuzz_${name}.cpp ${ARG_SOURCES})
    target_include_directories(${target} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
    if(ARG_SYSTEM_INCLUDES)
      target_include_directories(${target} SYSTEM PRIVATE ${ARG_SYSTEM_INCLUDES})
    endif()
    target_link_libraries(${target} PRIVATE frdac::options ${ARG_DEPS})
    if(ARG_CXX17)
      set_target_properties(${target} PROPERTIES CXX_STANDARD 17)
    endif()
  endforeach()
  target_sources(fuzz_${name}_replay PRIVATE replay_main.cpp)
  if(_fuzz_clang)
    target_compile_options(fuzz_${name}_replay PRIVATE ${_fuzz_sanitize})
    target_compile_options(fuzz_${name} PRIVATE -fsanitize=fuzzer ${_fuzz_sanitize})
    target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer,address,undefined)
    set(FRDAC_FUZZERS ${FRDAC_FUZZERS} ${name} PARENT_SCOPE)
  endif()
  if(FRDAC_BUILD_TESTS)
    add_test(NAME fuzz_${name}_replay
             COMMAND fuzz_${name}_replay ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${name}
                     ${CMAKE_CURRENT_SOURCE_DIR}/regressions/${name})
    set_tests_properties(fuzz_${name}_replay PROPERTIES LABELS fuzz TIMEOUT 300)
  endif()
endfunction()

foreach(name ply stl obj pcd)
  frdac_add_fuzzer(${name} DEPS frdac::core)
endforeach()
frdac_add_fuzzer(study_config DEPS frdac::experiment)
if(TARGET frdac_ros)
  get_target_property(_fuzz_ros_includes frdac_ros INTERFACE_INCLUDE_DIRECTORIES)
  # cloud.cpp is compiled with the harness's flags (-fsanitize=fuzzer: coverage included).
  frdac_add_fuzzer(pointcloud2 CXX17 SOURCES ${PROJECT_SOURCE_DIR}/src/frdac/ros/cloud.cpp
                   DEPS frdac::core fmt::fmt SYSTEM_INCLUDES ${_fuzz_ros_includes})
endif()

set(_fuzz_replays "")
foreach(f IN ITEMS ply stl obj pcd study_config pointcloud2)
  if(TARGET fuzz_${f}_replay)
    list(APPEND _fuzz_replays fuzz_${f}_replay)
  endif()
endforeach()
add_custom_target(frdac_fuzz_replays DEPENDS ${_fuzz_replays})
if(_fuzz_clang)
  list(TRANSFORM FRDAC_FUZZERS PREPEND fuzz_ OUTPUT_VARIABLE _fuzz_bins)
  add_custom_target(frdac_fuzzers DEPENDS ${_fuzz_bins})
  list(JOIN FRDAC_FUZZERS "\n" _fuzz_list)
  file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/fuzzers.txt "${_fuzz_list}\n")
else()
  file(REMOVE ${CMAKE_CURRENT_BINARY_DIR}/fuzzers.txt)
endif()
