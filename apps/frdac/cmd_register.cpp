/// `frdac register`: registers a source file (mesh or cloud) to a target cloud file with the study's
/// first round (registration::register_pair: normals, FPFH, matching, the TEASER-style robust solve
/// with or without scale, ICP, optional affine), or, with --correspondences, the robust solve alone
/// on pairs i -> i. Prints one JSON object (docs/registration.md, "frdac register"); --out writes it
/// atomically. Exit 1 when the registration fails (too few points, no consensus, degenerate).
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <memory>

#include "command.hpp"
#include "frdac/core/io.hpp"
#include "frdac/core/mesh_ops.hpp"
#include "frdac/core/rng.hpp"
#include "frdac/registration/pairwise.hpp"

namespace {

struct Options {
  std::string source, target, units = "m", out;
  bool no_scale = false, scale = false, affine = false, correspondences = false;
  double voxel = -1.0, fpfh_radius = 0.0, normal_radius = 0.0, noise_bound = 0.0;
  double scale_min = 0.1, scale_max = 10.0;
  std::size_t samples = 0;
  int views = 26;
  std::uint64_t seed = 1;
};

/// A cloud from a .ply/.pcd (its points) or a .stl/.obj mesh (its vertices, or `samples`
/// area-weighted surface samples). PLY files with faces are read as clouds of their vertices.
frdac::PointCloud load(const std::string& path, frdac::LengthUnit unit, std::size_t samples, std::uint64_t seed) {
  std::string ext = std::filesystem::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  if (ext == ".stl" || ext == ".obj" || (ext == ".ply" && samples > 0)) {
    const frdac::TriangleMesh mesh = frdac::read_mesh(path, unit);
    if (samples > 0) return frdac::sample_surface(mesh, samples, seed);
    return frdac::vertices_as_cloud(mesh);
  }
  frdac::PointCloud c = frdac::read_cloud(path, unit);
  return c;
}

double rounded(double x) {  // two significant digits, for a voxel that reads well when printed
  if (!(x > 0.0)) return x;
  const double p = std::pow(10.0, std::floor(std::log10(x)) - 1.0);
  return std::round(x / p) * p;
}

void add(frdac::cli::Parents& p) {
  using frdac::cli::in_range;
  auto* c = p.root.add_subcommand("register", "Register a source mesh/cloud file to a target cloud file");
  auto o = std::make_shared<Options>();
  c->add_option("--source", o->source, "source: .ply/.pcd cloud or .stl/.obj/.ply mesh (the model)")->required();
  c->add_option("--target", o->target, "target: .ply/.pcd cloud (or a mesh) (the view)")->required();
  c->add_option("--units", o->units, "length unit of both files: m or mm");
  auto* sc = c->add_flag("--scale", o->scale, "estimate the scale (the default)");
  c->add_flag("--no-scale", o->no_scale, "known scale 1 (rigid)")->excludes(sc);
  c->add_flag("--affine", o->affine, "add the guarded 12-dof affine refinement");
  c->add_option("--voxel", o->voxel,
                "[m] grid downsampling of both sides and the length unit of every radius and gate "
                "(default: the target's bounding-box diagonal / 100; 0 = no downsampling)")
      ->check(in_range<double>(0.0, 1e3));
  c->add_option("--normal-radius", o->normal_radius, "[m] PCA normal neighbourhood (default 10/3 voxels)")
      ->check(in_range<double>(0.0, 1e3));
  c->add_option("--fpfh-radius", o->fpfh_radius, "[m] FPFH neighbourhood (default 10 voxels)")
      ->check(in_range<double>(0.0, 1e3));
  c->add_option("--noise-bound", o->noise_bound,
                "[m] inlier bound of the robust solve and of the fitness (default 2/3 voxel; required "
                "with --correspondences)")
      ->check(in_range<double>(0.0, 1e3));
  c->add_flag("--correspondences", o->correspondences,
              "source point i corresponds to target point i: the robust solve only (TEASER++'s convention)");
  c->add_option("--scale-min", o->scale_min, "scale prior, lower end")->check(in_range<double>(1e-6, 1e6));
  c->add_option("--scale-max", o->scale_max, "scale prior, upper end")->check(in_range<double>(1e-6, 1e6));
  c->add_option("--samples", o->samples, "meshes: this many area-weighted surface samples instead of the vertices")
      ->check(in_range<std::size_t>(0, 100'000'000));
  c->add_option("--views", o->views, "source features on 26 virtual views (default) or 0 = the whole cloud")
      ->check(in_range<int>(0, 26));
  c->add_option("--seed", o->seed, "seed of the samples and the solver")->check(frdac::cli::seed_range());
  c->add_option("--out", o->out, "also write the JSON object to this file (atomically)");
  c->callback([o] {
    using namespace frdac;
    auto fail = [](const std::string& why) {
      cli::progress("register: " + why);
      throw CLI::RuntimeError(1);
    };
    LengthUnit unit{};
    PointCloud source, target;
    try {
      unit = parse_length_unit(o->units);
      source = load(o->source, unit, o->samples, derive_seed(o->seed, 1));
      target = load(o->target, unit, o->samples, derive_seed(o->seed, 2));
    } catch (const std::exception& e) {
      fail(e.what());
    }
    if (const std::string why = validate(source); !why.empty()) fail("source " + o->source + ": " + why);
    if (const std::string why = validate(target); !why.empty()) fail("target " + o->target + ": " + why);
    if (source.empty() || target.empty()) fail("an input has no points");

    registration::PairwiseConfig cfg;
    cfg.scale = !o->no_scale;
    cfg.affine = o->affine;
    cfg.correspondences = o->correspondences;
    cfg.normal_radius = o->normal_radius;
    cfg.fpfh_radius = o->fpfh_radius;
    cfg.noise_bound = o->noise_bound;
    cfg.scale_min = o->scale_min;
    cfg.scale_max = o->scale_max;
    cfg.model_views = o->views;
    cfg.seed = o->seed;
    const double diagonal = bounding_box(target.points).diagonal();
    bool voxel_auto = false;
    double unit_length = o->voxel;
    if (o->voxel < 0.0) {
      voxel_auto = true;
      unit_length = rounded(diagonal / 100.0);
      if (!(unit_length > 0.0)) fail("the target's extent is zero: a degenerate cloud");
    } else if (o->voxel == 0.0) {
      unit_length = rounded(diagonal / 100.0);
      if (!(unit_length > 0.0) && !o->correspondences) fail("the target's extent is zero: a degenerate cloud");
    }
    cfg.voxel = o->correspondences || o->voxel == 0.0 ? 0.0 : unit_length;
    cfg.length_scale = unit_length > 0.0 ? unit_length : 0.0;
    if (o->correspondences && !(o->noise_bound > 0.0)) fail("--correspondences needs --noise-bound (> 0)");
    if (const std::string why = registration::validate(cfg); !why.empty()) fail(why);
    if (voxel_auto && !o->correspondences)
      cli::progress(fmt::format("register: voxel {:g} m (the target's diagonal {:g} m / 100)", unit_length, diagonal));
    cli::progress(fmt::format("register: {} source and {} target points", source.size(), target.size()));

    const registration::PairwiseResult r = registration::register_pair(source, target, cfg);
    nlohmann::json j = nlohmann::json::parse(registration::to_json(r, cfg));
    j["source"] = o->source;
    j["target"] = o->target;
    j["units"] = o->units;
    j["parameters"]["voxel_auto"] = voxel_auto;
    j["source_points_read"] = source.size();
    j["target_points_read"] = target.size();
    if (!o->out.empty()) {
      try {
        write_file_atomic(o->out, j.dump(2) + "\n");
      } catch (const std::exception& e) {
        cli::print_json(j);
        fail(e.what());
      }
    }
    cli::print_json(j);
    if (!r.ok) fail("no registration: " + r.status + (r.reason.empty() ? "" : " (" + r.reason + ")"));
  });
}

}  // namespace
FRDAC_REGISTER_COMMAND(add);
