# Registration stage: FPFH + TEASER-style robust solver + affine refinement + tracking.
set(FRDAC_REGISTRATION_SOURCES spatial_grid.cpp features.cpp max_clique.cpp pair_rows.cpp robust_solver.cpp affine.cpp tracker.cpp pairwise.cpp
    open3d_baselines.cpp)
frdac_add_library(registration SOURCES ${FRDAC_REGISTRATION_SOURCES}
  PUBLIC_DEPS frdac::core Eigen3::Eigen
  PRIVATE_DEPS nanoflann::nanoflann nlohmann_json::nlohmann_json)
# The pair loops' square roots take non-negative arguments: without the errno branch they vectorise.
set_source_files_properties(pair_rows.cpp PROPERTIES COMPILE_OPTIONS -fno-math-errno)

# Comparison baselines (Open3D 0.16 RANSAC / FGR), private to this library: Open3D headers never
# reach our public headers.
if(FRDAC_WITH_BASELINES)
  find_package(Open3D QUIET GLOBAL)
  find_package(OpenMP QUIET GLOBAL)
  if(Open3D_FOUND AND OpenMP_CXX_FOUND)
    target_compile_definitions(frdac_registration PRIVATE FRDAC_HAVE_OPEN3D=1)
    set_property(GLOBAL PROPERTY FRDAC_EXPORT_OPEN3D ON)  # frdacConfig.cmake must find it downstream
    target_link_libraries(frdac_registration PRIVATE Open3D::Open3D fmt::fmt OpenMP::OpenMP_CXX)
    # Open3D's headers are not warning-clean under our flags: mark them as system headers.
    get_target_property(_o3d_inc Open3D::Open3D INTERFACE_INCLUDE_DIRECTORIES)
    if(_o3d_inc)
      target_include_directories(frdac_registration SYSTEM PRIVATE ${_o3d_inc})
    endif()
  else()
    message(STATUS "registration: Open3D baselines disabled (Open3D or OpenMP not found)")
  endif()
endif()
