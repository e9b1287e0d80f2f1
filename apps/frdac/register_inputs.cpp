// The inputs of `frdac register` and `frdac bench registration --source/--target` (register_inputs.hpp).
#include "register_inputs.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <stdexcept>

#include "frdac/core/io.hpp"
#include "frdac/core/mesh_ops.hpp"
#include "frdac/core/rng.hpp"

namespace frdac::cli {
namespace {

/// A cloud from a .ply/.pcd (its points) or a .stl/.obj mesh (its vertices, or `samples`
/// area-weighted surface samples). A PLY file with faces is a mesh when `samples` > 0, else the
/// cloud of its vertices; one without faces is always a cloud (--samples applies to meshes only).
PointCloud load(const std::string& path, LengthUnit unit, std::size_t samples, std::uint64_t seed, bool& is_mesh) {
  std::string ext = std::filesystem::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  is_mesh = ext == ".stl" || ext == ".obj";
  if (is_mesh) {
    const TriangleMesh mesh = read_mesh(path, unit);
    return samples > 0 ? sample_surface(mesh, samples, seed) : vertices_as_cloud(mesh);
  }
  if (ext == ".ply") {
    const std::string bytes = read_file_bytes(path);
    is_mesh = ply_face_count(bytes, path) > 0;
    if (is_mesh && samples > 0) return sample_surface(parse_mesh(bytes, "ply", unit, path), samples, seed);
    return parse_cloud(bytes, "ply", unit, path);
  }
  return read_cloud(path, unit);
}

double rounded(double x) {  // two significant digits, for a voxel that reads well when printed
  if (!(x > 0.0)) return x;
  const double p = std::pow(10.0, std::floor(std::log10(x)) - 1.0);
  return std::round(x / p) * p;
}

}  // namespace

CLI::Option* add_register_input_options(CLI::App* c, RegisterInputOptions& o, bool required) {
  auto* src = c->add_option("--source", o.source, "source: .ply/.pcd cloud or .stl/.obj/.ply mesh (the model)");
  auto* tgt = c->add_option("--target", o.target, "target: .ply/.pcd cloud (or a mesh) (the view)");
  if (required) {
    src->required();
    tgt->required();
  } else {
    src->needs(tgt);
    tgt->needs(src);
  }
  c->add_option("--units", o.units, "length unit of both files: m or mm");
  auto* sc = c->add_flag("--scale", o.scale, "estimate the scale (the default)");
  c->add_flag("--no-scale", o.no_scale, "known scale 1 (rigid)")->excludes(sc);
  c->add_flag("--affine", o.affine, "add the guarded 12-dof affine refinement");
  c->add_flag("--no-scale-search", o.no_scale_search,
              "with the scale: no retry of a failed round on the source scaled by 1.41, 0.71, 2, 0.5");
  c->add_option("--voxel", o.voxel,
                "[m] grid downsampling of both sides and the length unit of every radius and gate "
                "(default: the target's bounding-box diagonal / 100; 0 = no downsampling)")
      ->check(in_range<double>(0.0, 1e3));
  c->add_option("--normal-radius", o.normal_radius, "[m] PCA normal neighbourhood (default 10/3 voxels)")
      ->check(in_range<double>(0.0, 1e3));
  c->add_option("--fpfh-radius", o.fpfh_radius, "[m] FPFH neighbourhood (default 10 voxels)")
      ->check(in_range<double>(0.0, 1e3));
  c->add_option("--noise-bound", o.noise_bound,
                "[m] inlier bound of the robust solve and of the fitness (default 2/3 voxel; required "
                "with --correspondences)")
      ->check(in_range<double>(0.0, 1e3));
  c->add_flag("--correspondences", o.correspondences,
              "source point i corresponds to target point i: the robust solve only (TEASER++'s convention)");
  c->add_option("--scale-min", o.scale_min, "scale prior, lower end")->check(in_range<double>(1e-6, 1e6));
  c->add_option("--scale-max", o.scale_max, "scale prior, upper end")->check(in_range<double>(1e-6, 1e6));
  c->add_option("--samples", o.samples, "meshes: this many area-weighted surface samples instead of the vertices")
      ->check(in_range<std::size_t>(0, 100'000'000));
  c->add_option("--views", o.views,
                "source features on this many virtual views (26) or 0 = the whole cloud (default: 26 for a "
                "mesh source, 0 for a cloud)")
      ->check(in_range<int>(0, 26));
  return src;
}

RegisterInputs load_register_inputs(const RegisterInputOptions& o, std::uint64_t seed) {
  RegisterInputs in;
  const LengthUnit unit = parse_length_unit(o.units);
  bool source_mesh = false, target_mesh = false;
  in.source = load(o.source, unit, o.samples, derive_seed(seed, 1), source_mesh);
  in.target = load(o.target, unit, o.samples, derive_seed(seed, 2), target_mesh);
  if (const std::string why = validate(in.source); !why.empty()) throw std::runtime_error("source " + o.source + ": " + why);
  if (const std::string why = validate(in.target); !why.empty()) throw std::runtime_error("target " + o.target + ": " + why);
  if (in.source.empty() || in.target.empty()) throw std::runtime_error("an input has no points");

  registration::PairwiseConfig& cfg = in.config;
  cfg.scale = !o.no_scale;
  cfg.affine = o.affine;
  cfg.correspondences = o.correspondences;
  cfg.normal_radius = o.normal_radius;
  cfg.fpfh_radius = o.fpfh_radius;
  cfg.noise_bound = o.noise_bound;
  cfg.scale_min = o.scale_min;
  cfg.scale_max = o.scale_max;
  // The virtual views model a mesh seen by a camera; a source that is itself a scan is used whole.
  cfg.model_views = o.views >= 0 ? o.views : (source_mesh ? 26 : 0);
  cfg.scale_search = !o.no_scale_search;
  cfg.seed = seed;
  const double diagonal = bounding_box(in.target.points).diagonal();
  in.unit_length = o.voxel;
  if (o.voxel < 0.0) {
    in.voxel_auto = true;
    in.unit_length = rounded(diagonal / 100.0);
    if (!(in.unit_length > 0.0)) throw std::runtime_error("the target's extent is zero: a degenerate cloud");
  } else if (o.voxel == 0.0) {
    in.unit_length = rounded(diagonal / 100.0);
    if (!(in.unit_length > 0.0) && !o.correspondences)
      throw std::runtime_error("the target's extent is zero: a degenerate cloud");
  }
  cfg.voxel = o.correspondences || o.voxel == 0.0 ? 0.0 : in.unit_length;
  cfg.length_scale = in.unit_length > 0.0 ? in.unit_length : 0.0;
  if (o.correspondences && !(o.noise_bound > 0.0)) throw std::runtime_error("--correspondences needs --noise-bound (> 0)");
  if (const std::string why = registration::validate(cfg); !why.empty()) throw std::runtime_error(why);
  if (in.voxel_auto && !o.correspondences)
    progress(fmt::format("register: voxel {:g} m (the target's diagonal {:g} m / 100)", in.unit_length, diagonal));
  progress(fmt::format("register: {} source and {} target points; source features on {}", in.source.size(),
                       in.target.size(), cfg.model_views > 0 ? std::to_string(cfg.model_views) + " virtual views (a mesh)"
                                                             : std::string("the whole cloud")));
  return in;
}

}  // namespace frdac::cli
