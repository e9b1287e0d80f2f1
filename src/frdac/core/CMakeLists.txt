# core: types, transforms, closest points, mesh operations, downsampling, file I/O (one file per
# format), child processes started with argv, the run-time choice of the SIMD kernels, the shared
# descriptive statistics.
frdac_add_library(core
  SOURCES types.cpp transforms.cpp closest_point.cpp mesh_ops.cpp downsample.cpp
          io.cpp io_ply.cpp io_stl_obj.cpp io_pcd.cpp process.cpp simd.cpp stats.cpp
  PUBLIC_DEPS Eigen3::Eigen
  PRIVATE_DEPS fmt::fmt)
target_compile_definitions(frdac_core PRIVATE FRDAC_SIMD_BUILD="${FRDAC_SIMD}")
