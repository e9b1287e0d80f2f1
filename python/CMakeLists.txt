# The Python API (docs/python.md): the `frdac._core` pybind11 extension plus the pure-Python package
# `frdac` (python/frdac/: the submodules, docstrings, .pyi stubs). The importable package is laid out
# in the build tree at <build>/python/frdac, so `PYTHONPATH=<build>/python` works without installing;
# `cmake --install` puts it where Debian's /usr/bin/python3 finds it (<prefix>/lib/python3.X/dist-packages).
find_package(Python3 COMPONENTS Interpreter Development.Module QUIET)
if(Python3_FOUND)
  find_package(pybind11 2.6 CONFIG QUIET)
endif()
if(NOT (Python3_FOUND AND pybind11_FOUND))
  if(FRDAC_BUILD_PYTHON STREQUAL "ON")
    message(FATAL_ERROR "FRDAC_BUILD_PYTHON=ON but Python3 (Development.Module) or pybind11 was not found "
                        "(Debian: pybind11-dev python3-pybind11 python3-dev)")
  endif()
  message(STATUS "python: the Python API is not built (pybind11 or the Python headers not found)")
  return()
endif()
message(STATUS "python: building the frdac module for ${Python3_EXECUTABLE} (${Python3_VERSION})")

set(FRDAC_PYTHON_DIR ${PROJECT_BINARY_DIR}/python/frdac)
pybind11_add_module(frdac_python MODULE NO_EXTRAS  # no LTO: the build stays fast and warning-free
  src/module.cpp src/arrays.cpp src/bind_proximity.cpp src/bind_registration_control.cpp)
set_target_properties(frdac_python PROPERTIES OUTPUT_NAME _core LIBRARY_OUTPUT_DIRECTORY ${FRDAC_PYTHON_DIR})
target_link_libraries(frdac_python PRIVATE frdac::options frdac::study nlohmann_json::nlohmann_json)
target_compile_definitions(frdac_python PRIVATE FRDAC_VERSION="${PROJECT_VERSION}")

# The pure-Python files, copied next to the extension at build time (edits are picked up by a rebuild).
file(GLOB FRDAC_PYTHON_FILES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/frdac/*.py ${CMAKE_CURRENT_SOURCE_DIR}/frdac/*.pyi
     ${CMAKE_CURRENT_SOURCE_DIR}/frdac/py.typed)
set(_copied "")
foreach(f IN LISTS FRDAC_PYTHON_FILES)
  get_filename_component(name ${f} NAME)
  add_custom_command(OUTPUT ${FRDAC_PYTHON_DIR}/${name} COMMAND ${CMAKE_COMMAND} -E copy_if_different ${f} ${FRDAC_PYTHON_DIR}/${name}
                     DEPENDS ${f} COMMENT "python: ${name}" VERBATIM)
  list(APPEND _copied ${FRDAC_PYTHON_DIR}/${name})
endforeach()
add_custom_target(frdac_python_files ALL DEPENDS ${_copied})
add_dependencies(frdac_python frdac_python_files)

# Not CMAKE_INSTALL_LIBDIR: Debian's multiarch libdir (lib/x86_64-linux-gnu) is not on Python's path.
set(FRDAC_PYTHON_INSTALL_DIR "lib/python${Python3_VERSION_MAJOR}.${Python3_VERSION_MINOR}/dist-packages"
    CACHE STRING "Where `cmake --install` puts the frdac package, relative to the prefix")
install(TARGETS frdac_python LIBRARY DESTINATION ${FRDAC_PYTHON_INSTALL_DIR}/frdac)
install(FILES ${FRDAC_PYTHON_FILES} DESTINATION ${FRDAC_PYTHON_INSTALL_DIR}/frdac)

set(FRDAC_PYTHON_PATH ${PROJECT_BINARY_DIR}/python PARENT_SCOPE)
set(FRDAC_HAVE_PYTHON ON PARENT_SCOPE)
