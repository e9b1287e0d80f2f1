# The Python API's tests (docs/python.md): pytest files run by Debian's /usr/bin/python3 under
# ctest, one ctest case per file, against the module in the build tree.
if(NOT FRDAC_HAVE_PYTHON)
  return()
endif()
execute_process(COMMAND ${Python3_EXECUTABLE} -c "import pytest, numpy" RESULT_VARIABLE _pytest_missing
                OUTPUT_QUIET ERROR_QUIET)
if(_pytest_missing)
  message(STATUS "python tests: not registered (python3-pytest or python3-numpy missing)")
  return()
endif()

add_executable(frdac_query_reference query_reference.cpp)
target_link_libraries(frdac_query_reference PRIVATE frdac::options frdac::proximity)

file(GLOB FRDAC_PYTHON_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.py)
foreach(f IN LISTS FRDAC_PYTHON_TESTS)
  get_filename_component(name ${f} NAME_WE)
  add_test(NAME Python.${name}
           COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider ${f}
           WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
  set_tests_properties(Python.${name} PROPERTIES TIMEOUT 600 LABELS python
    ENVIRONMENT "PYTHONPATH=${FRDAC_PYTHON_PATH};FRDAC_CLI=$<TARGET_FILE:frdac>;FRDAC_QUERY_REFERENCE=$<TARGET_FILE:frdac_query_reference>;FRDAC_SOURCE_DIR=${PROJECT_SOURCE_DIR};FRDAC_CMAKE=${CMAKE_COMMAND};FRDAC_BUILD_DIR=${PROJECT_BINARY_DIR}")
endforeach()
