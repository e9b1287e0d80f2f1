#pragma once
/// @file register_inputs.hpp
/// The inputs of `frdac register` and of `frdac bench registration --source/--target`, read one way:
/// the file options, the loading of a mesh or cloud file, and the PairwiseConfig they give (the
/// default voxel from the target's extent). Why shared: the bench must register exactly what
/// `frdac register` registers.
#include <cstdint>
#include <string>

#include "command.hpp"
#include "frdac/core/types.hpp"
#include "frdac/registration/pairwise.hpp"

namespace frdac::cli {

struct RegisterInputOptions {
  std::string source, target, units = "m";
  bool no_scale = false, scale = false, affine = false, correspondences = false, no_scale_search = false;
  double voxel = -1.0, fpfh_radius = 0.0, normal_radius = 0.0, noise_bound = 0.0;  ///< voxel < 0: default
  double scale_min = 0.1, scale_max = 10.0;
  std::size_t samples = 0;
  int views = -1;  ///< source feature views; -1: 26 for a mesh source, 0 for a cloud
};

/// Adds --source, --target (required when `required`), --units, --scale / --no-scale, --affine,
/// --no-scale-search, --voxel, --normal-radius, --fpfh-radius, --noise-bound, --correspondences, --scale-min,
/// --scale-max, --samples and --views to `c`, bound to `o`. Returns the --source option.
CLI::Option* add_register_input_options(CLI::App* c, RegisterInputOptions& o, bool required);

/// The loaded pair and its config.
struct RegisterInputs {
  PointCloud source, target;
  registration::PairwiseConfig config;
  bool voxel_auto = false;
  double unit_length = 0.0;  ///< [m] the length unit of every radius and gate
};

/// Loads both files (a .ply/.pcd cloud's points, or a .stl/.obj mesh's vertices or `samples`
/// area-weighted surface samples; a PLY with faces is a mesh when `samples` > 0) and builds the config; `seed` seeds the samples and the solver.
/// Throws std::runtime_error with a one-line reason (unreadable file, non-finite or empty input, a
/// degenerate extent, --correspondences without --noise-bound, an invalid config).
[[nodiscard]] RegisterInputs load_register_inputs(const RegisterInputOptions& o, std::uint64_t seed);

}  // namespace frdac::cli
