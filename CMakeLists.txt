cmake_minimum_required(VERSION 3.25)
project(frdac VERSION 0.1.0 LANGUAGES CXX
        DESCRIPTION "Forbidden-region dynamic active constraints for robot-assisted MIS")

# ---------------------------------------------------------------------------
# Options. The build type comes from the presets (CMakePresets.json), never from here.
option(FRDAC_BUILD_TESTS      "Build the GoogleTest suites"                    ON)
option(FRDAC_BUILD_BENCHMARKS "Build the Google Benchmark micro-benchmarks"    ON)
# ROS 1 adapter: AUTO builds it when Debian's ROS 1 is found, ON requires it, OFF skips it. The core
# never needs ROS.
set(FRDAC_BUILD_ROS AUTO CACHE STRING "Build the ROS 1 adapter (AUTO, ON, OFF; needs Debian's ROS 1)")
set_property(CACHE FRDAC_BUILD_ROS PROPERTY STRINGS AUTO ON OFF)
option(FRDAC_WARNINGS_AS_ERRORS "Treat compiler warnings as errors (CI)"       OFF)
option(FRDAC_WITH_BASELINES     "Build comparison baselines (CGAL, Embree, FCL, Open3D registration)" ON)
if(DEFINED FRDAC_WITH_ANCHORS)  # the option's former name
  message(DEPRECATION "FRDAC_WITH_ANCHORS is now FRDAC_WITH_BASELINES")
  set(FRDAC_WITH_BASELINES ${FRDAC_WITH_ANCHORS} CACHE BOOL "" FORCE)
  unset(FRDAC_WITH_ANCHORS CACHE)
endif()
# libFuzzer binaries of the parsers (Clang only; fuzz/, scripts/fuzz). Their replay tests are built
# with the tests whatever the compiler.
# Python API (python/, docs/python.md): AUTO builds it when pybind11 and the Python headers are found.
set(FRDAC_BUILD_PYTHON AUTO CACHE STRING "Build the Python module (AUTO, ON, OFF; needs pybind11-dev)")
set_property(CACHE FRDAC_BUILD_PYTHON PROPERTY STRINGS AUTO ON OFF)
option(FRDAC_BUILD_FUZZERS    "Build the libFuzzer targets of the parsers (needs Clang)" OFF)
# Kernel path (src/frdac/core/simd.hpp): every x86-64 build carries the portable and the AVX2 kernels
# and picks one at run time from the CPU. This caps the choice (tests of one path, old CPUs).
set(FRDAC_SIMD auto CACHE STRING "ISA-dependent kernels: auto (from the CPU), portable, avx2")
set_property(CACHE FRDAC_SIMD PROPERTY STRINGS auto portable avx2)
if(NOT FRDAC_SIMD MATCHES "^(auto|portable|avx2)$")
  message(FATAL_ERROR "FRDAC_SIMD must be auto, portable or avx2 (got '${FRDAC_SIMD}')")
endif()

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
# Hidden symbols: our Eigen template instantiations (built with whatever flags the builder chose,
# e.g. -march=native: AVX, 32-byte alignment) must not be exported, or a shared library built with
# another Eigen ABI (Debian's Open3D: SSE, 16-byte alignment) binds to them and crashes (seen: FGR's
# LDLT solve segfaulting in our copy). The presets add no -march: the ISA-dependent kernels pick
# their instruction set at run time (src/frdac/core/simd.hpp).
set(CMAKE_CXX_VISIBILITY_PRESET hidden)
set(CMAKE_VISIBILITY_INLINES_HIDDEN ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

# ---------------------------------------------------------------------------
# Dependencies: Debian 12 packages only (scripts/setup-deps installs them).
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(Threads REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(fmt REQUIRED)
find_package(spdlog REQUIRED)
find_package(TBB REQUIRED)
find_package(embree 3 REQUIRED)
find_package(nanoflann REQUIRED)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)

# Common compile settings for every frdac target.
add_library(frdac_options INTERFACE)
add_library(frdac::options ALIAS frdac_options)
target_compile_options(frdac_options INTERFACE
  $<$<CXX_COMPILER_ID:GNU,Clang>:-Wall -Wextra -Wpedantic -Wnon-virtual-dtor>
  $<$<CXX_COMPILER_ID:GNU>:-Wshadow=local>  # GCC's spelling; Clang (fuzz and sanitizer builds) has no such option
  # Arithmetic as written: no multiply-add fused behind our back (GCC's C++ default fuses whenever
  # FMA is enabled, i.e. under -march=x86-64-v3 and inside the AVX2 kernels). So results do not
  # depend on -march or the compiler, and a kernel's two paths can be made bit-identical.
  $<$<CXX_COMPILER_ID:GNU,Clang>:-ffp-contract=off>
  $<$<AND:$<BOOL:${FRDAC_WARNINGS_AS_ERRORS}>,$<CXX_COMPILER_ID:GNU,Clang>>:-Werror>)
install(TARGETS frdac_options EXPORT frdacTargets)

# Helper: one library target per pipeline stage, exported as frdac::<stage>.
function(frdac_add_library stage)
  cmake_parse_arguments(ARG "" "" "SOURCES;PUBLIC_DEPS;PRIVATE_DEPS" ${ARGN})
  add_library(frdac_${stage} ${ARG_SOURCES})
  add_library(frdac::${stage} ALIAS frdac_${stage})
  set_target_properties(frdac_${stage} PROPERTIES EXPORT_NAME ${stage} OUTPUT_NAME frdac_${stage})
  target_include_directories(frdac_${stage} PUBLIC
    $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/src>
    $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
  target_link_libraries(frdac_${stage} PUBLIC ${ARG_PUBLIC_DEPS} PRIVATE frdac::options ${ARG_PRIVATE_DEPS})
  install(TARGETS frdac_${stage} EXPORT frdacTargets
          ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
          LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
  install(DIRECTORY ${PROJECT_SOURCE_DIR}/src/frdac/${stage}
          DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/frdac FILES_MATCHING PATTERN "*.hpp")
endfunction()

# Helper: one GoogleTest executable per stage, registered with ctest.
function(frdac_add_test name)
  cmake_parse_arguments(ARG "" "TIMEOUT" "SOURCES;DEPS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE frdac::options GTest::gtest GTest::gtest_main ${ARG_DEPS})
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/tests/common)  # frdac_test/*.hpp
  target_compile_definitions(${name} PRIVATE
    FRDAC_SHARED_DATA_DIR="${PROJECT_SOURCE_DIR}/../shared/data")
  if(NOT ARG_TIMEOUT)
    set(ARG_TIMEOUT 600)
  endif()
  # Label = executable name, so a test preset can select whole stages (preset "debug").
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT ${ARG_TIMEOUT} LABELS ${name})
endfunction()

if(FRDAC_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
endif()
if(FRDAC_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
endif()

# ---------------------------------------------------------------------------
# The stages, in the order of the data flow of the paper's Algorithm 1:
#   phantom/sim -> camera cloud -> registration -> model update -> proximity (DIBS)
#   -> dissipative controller -> hybrid force-position -> robot (PSM)
set(FRDAC_STAGES core phantom sim registration nonrigid proximity control teleop pipeline experiment study bench)
set(FRDAC_STAGE_TARGETS "")
foreach(stage IN LISTS FRDAC_STAGES)
  # core: geometry types, transforms, closest points, I/O     phantom: aorta + respiratory deformation
  # sim: depth camera, PSM, hand-eye, trajectories             registration: FPFH + TEASER-style + affine
  # proximity: DIBS sphere tree                                control: dissipative, hybrid, Rydén proxy
  # pipeline: Algorithm 1, multi-rate loop, supervisor         experiment: config, metrics, statistics, report
  # study: the in-silico world (phantom + camera + PSM) and the study runner
  # bench: the study and benchmark harnesses that span stages
  if(EXISTS ${PROJECT_SOURCE_DIR}/src/frdac/${stage}/CMakeLists.txt)
    add_subdirectory(src/frdac/${stage})
    list(APPEND FRDAC_STAGE_TARGETS frdac::${stage})
  endif()
endforeach()
add_subdirectory(apps/frdac)              # the `frdac` command-line tool
# The ROS 1 adapter (frdac::ros, the nodes, crtk_msgs); before tests/ so tests/ros sees its targets.
if(FRDAC_BUILD_ROS STREQUAL "AUTO" OR FRDAC_BUILD_ROS)
  add_subdirectory(src/frdac/ros)
endif()

if(FRDAC_BUILD_PYTHON STREQUAL "AUTO" OR FRDAC_BUILD_PYTHON)
  add_subdirectory(python)                # before tests/ so tests/python sees FRDAC_HAVE_PYTHON
endif()

if(FRDAC_BUILD_TESTS)
  add_subdirectory(tests)
endif()
if(FRDAC_BUILD_TESTS OR FRDAC_BUILD_FUZZERS)
  add_subdirectory(fuzz)                  # fuzz targets of the parsers and their replay tests
endif()
if(FRDAC_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()

# ---------------------------------------------------------------------------
# Package config so other CMake projects can find_package(frdac).
install(EXPORT frdacTargets NAMESPACE frdac:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/frdac)
get_property(FRDAC_EXPORT_OPEN3D GLOBAL PROPERTY FRDAC_EXPORT_OPEN3D)
if(NOT FRDAC_EXPORT_OPEN3D)
  set(FRDAC_EXPORT_OPEN3D OFF)
endif()
configure_package_config_file(cmake/frdacConfig.cmake.in
  ${PROJECT_BINARY_DIR}/frdacConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/frdac)
write_basic_package_version_file(${PROJECT_BINARY_DIR}/frdacConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/frdacConfig.cmake ${PROJECT_BINARY_DIR}/frdacConfigVersion.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/frdac)
export(EXPORT frdacTargets NAMESPACE frdac:: FILE ${PROJECT_BINARY_DIR}/frdacTargets.cmake)
