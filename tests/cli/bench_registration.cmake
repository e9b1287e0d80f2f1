# CTest script: `frdac bench registration` runs to the end with the Open3D anchors in the same
# process and prints one JSON object with the three methods. (Regression: Open3D's FGR once bound
# to our AVX build of an Eigen template and crashed; symbols are hidden since.)
# Run as: cmake -DFRDAC=<exe> [-DNM=<nm>] -P bench_registration.cmake
execute_process(COMMAND "${FRDAC}" bench registration --json --frames 3 --triangles 30000
                RESULT_VARIABLE rc OUTPUT_VARIABLE stdout ERROR_VARIABLE stderr)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "frdac bench registration failed (${rc}):\n${stderr}")
endif()
foreach(key "\"frdac\"" "\"open3d_ransac\"" "\"open3d_fgr\"" "\"frame_solve_ms\"" "\"mean_vertex_error_mm\""
            "\"oracle_affine_error_mm\"")
  string(FIND "${stdout}" "${key}" at)
  if(at LESS 0)
    message(FATAL_ERROR "the JSON lacks ${key}:\n${stdout}")
  endif()
endforeach()
string(FIND "${stdout}" "built without Open3D" no_o3d)
if(no_o3d GREATER_EQUAL 0)
  message(STATUS "Open3D anchors not built: only frdac's figures were checked")
endif()
# The structural guard: the executable exports no Eigen symbol a shared library could bind to.
if(NM)
  execute_process(COMMAND "${NM}" -D --defined-only -C "${FRDAC}" RESULT_VARIABLE nm_rc OUTPUT_VARIABLE syms)
  if(nm_rc EQUAL 0)
    string(FIND "${syms}" "Eigen::" eigen_at)
    if(eigen_at GREATER_EQUAL 0)
      message(FATAL_ERROR "frdac exports Eigen symbols (build with hidden visibility):\n${syms}")
    endif()
  endif()
endif()
