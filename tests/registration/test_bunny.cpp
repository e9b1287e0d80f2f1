// Registration on public data this project did not make: the Stanford bunny (bun_zipper_res3.ply,
// the file TEASER++'s own tests use), under random similarity transforms (scale 0.5-2), bounded
// noise and 50-99 % outlier correspondences, as TEASER++'s tests do; ours against Open3D's RANSAC
// on the same correspondences in the same run; and the mesh-to-cloud case, the bunny's surface
// against partial, noisy, re-sampled views of it, against Open3D's RANSAC on the same features
// (docs/registration.md, "frdac register"). Open3D is seeded: every run repeats.
// The data directory is FRDAC_SHARED_DATA_DIR (outside the repository): without it every case skips.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <iostream>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include "frdac/core/closest_point.hpp"
#include "frdac/core/io.hpp"
#include "frdac/core/mesh_ops.hpp"
#include "frdac/core/rng.hpp"
#include "bunny_problem.hpp"
#include "frdac/registration/open3d_baselines.hpp"
#include "frdac/registration/pairwise.hpp"

namespace {

using namespace frdac;

using Case = frdac::registration::testing::BunnyCase;
using Problem = frdac::registration::testing::BunnyProblem;

struct Errors {
  bool ok = false;
  double rotation_deg = 180.0, translation_rel = 1e9, scale_rel = 1e9;
};

const std::vector<Vec3>* bunny() { return frdac::registration::testing::bunny_points(FRDAC_SHARED_DATA_DIR); }

Errors errors_of(const Problem& p, const Mat4& T) {
  Errors e;
  const Mat3 sR = T.topLeftCorner<3, 3>();
  const double s = std::cbrt(sR.determinant());
  if (!(s > 0.0) || !std::isfinite(s)) return e;
  e.ok = true;
  e.rotation_deg = rotation_angle((sR / s) * p.truth.R.transpose()) * 180.0 / std::numbers::pi;
  e.translation_rel = (T.topRightCorner<3, 1>() - p.truth.t).norm() / (p.extent * p.truth.s);
  e.scale_rel = std::abs(s / p.truth.s - 1.0);
  return e;
}

Errors ours(const Problem& p, bool scale, std::size_t* inliers = nullptr) {
  const registration::PairwiseConfig c = frdac::registration::testing::bunny_config(p, scale);
  PointCloud a, b;
  a.points = p.src;
  b.points = p.dst;
  const registration::PairwiseResult r = registration::register_pair(a, b, c);
  if (inliers) *inliers = r.inliers;
  if (!r.ok) return {};
  return errors_of(p, r.T_target_source.matrix());
}

Errors ransac(const Problem& p, bool scale) {
  registration::baselines::RansacParams rp;
  rp.max_correspondence_distance = p.bound;
  rp.with_scaling = scale;
  rp.mutual_filter = false;
  std::vector<std::pair<int, int>> pairs;
  for (int i = 0; i < static_cast<int>(p.src.size()); ++i) pairs.emplace_back(i, i);
  registration::baselines::set_open3d_seed(1);  // a run repeats
  const auto r = registration::baselines::ransac_correspondences(p.src, p.dst, pairs, rp);
  if (!r.ok) return {};
  return errors_of(p, r.T_target_source);
}

class Bunny : public ::testing::TestWithParam<Case> {};

TEST_P(Bunny, RecoversTheSimilarityAndIsNoWorseThanOpen3DRansac) {
  const std::vector<Vec3>* b = bunny();
  if (!b) GTEST_SKIP() << "no " << FRDAC_SHARED_DATA_DIR << "/bunny/bun_zipper_res3.ply";
  const Case c = GetParam();
  const Problem p = frdac::registration::testing::make_bunny_problem(*b, c);
  std::size_t inliers = 0;
  const Errors e = ours(p, c.scale, &inliers);
  ASSERT_TRUE(e.ok) << "no registration at " << c.outliers * 100 << " % outliers";
  EXPECT_LE(e.rotation_deg, 1.0);
  EXPECT_LE(e.translation_rel, 0.01);
  EXPECT_LE(e.scale_rel, 0.01);
  if (!registration::baselines::open3d_available()) GTEST_SKIP() << "Open3D baselines not built: comparison skipped";
  registration::baselines::set_open3d_threads(1);
  const Errors o = ransac(p, c.scale);
  // "No worse": below RANSAC's error, or both below half the accuracy target (0.5 deg, 0.5 % of the
  // extent), where the difference is estimation noise (RANSAC is randomised: it wins some runs by a
  // few hundredths of a degree and fails others by 100 degrees).
  if (o.ok) {
    EXPECT_LE(e.rotation_deg, std::max(o.rotation_deg, 0.5)) << "RANSAC " << o.rotation_deg << " deg";
    EXPECT_LE(e.translation_rel, std::max(o.translation_rel, 0.005)) << "RANSAC " << o.translation_rel;
  }
  std::cout << "[bunny] outliers " << c.outliers << (c.scale ? " scale" : " rigid") << " seed " << c.seed
            << ": ours " << e.rotation_deg << " deg, " << e.translation_rel * 100 << " %, scale " << e.scale_rel * 100
            << " %, " << inliers << " inliers; RANSAC " << (o.ok ? std::to_string(o.rotation_deg) + " deg, " +
                                                                        std::to_string(o.translation_rel * 100) + " %"
                                                                  : std::string("failed"))
            << "\n";
}

std::vector<Case> cases() {
  std::vector<Case> v;
  for (std::uint64_t seed = 1; seed <= 5; ++seed) {
    for (double o : {0.5, 0.8, 0.9, 0.95}) v.push_back({o, true, seed});
    for (double o : {0.5, 0.9, 0.95, 0.99}) v.push_back({o, false, seed});
  }
  // Of 120 cases at 90 and 95 % with scale (seeds 1-60), the one whose true scale is not among the
  // five strongest histogram peaks (robust_solver.hpp, histogram_hypotheses).
  v.push_back({0.95, true, 44});
  return v;
}

std::string case_name(const ::testing::TestParamInfo<Case>& info) {
  return std::string(info.param.scale ? "Scale" : "Rigid") + "Outliers" +
         std::to_string(static_cast<int>(std::lround(info.param.outliers * 100))) + "Seed" +
         std::to_string(info.param.seed);
}

INSTANTIATE_TEST_SUITE_P(TeaserProtocol, Bunny, ::testing::ValuesIn(cases()), case_name);

// --- The mesh-to-cloud case: the bunny's surface against a partial, noisy, re-sampled view of it.

/// A view of `mesh` from a seeded direction at twice its extent: 3,000 area-weighted samples of the
/// faces whose centroid the eye sees (facing it, and no other face crossing the sight line), noise
/// N(0, (0.2 % of the extent)^2 / 3) per axis, then a random similarity (scale log-uniform in
/// [0.5, 2]) that puts the eye at the origin: the target is in its camera's frame, as a depth
/// camera's cloud is. `truth` maps the mesh frame to the view's.
PointCloud partial_view(const TriangleMesh& mesh, std::uint64_t seed, Similarity3& truth) {
  Rng rng(derive_seed(seed, 77));
  std::normal_distribution<double> G(0.0, 1.0);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const Aabb box = bounding_box(mesh.vertices);
  const double extent = box.diagonal();
  Vec3 centre = Vec3::Zero();
  for (const Vec3& v : mesh.vertices) centre += v;
  centre /= static_cast<double>(mesh.vertices.size());
  const Vec3 eye = centre + 2.0 * extent * Vec3(G(rng), G(rng), G(rng)).normalized();
  const std::vector<Vec3> n = face_normals(mesh);
  std::vector<Vec3> centroid(mesh.triangles.size());
  std::vector<double> radius(mesh.triangles.size());  // of the face's bounding sphere about its centroid
  for (std::size_t f = 0; f < mesh.triangles.size(); ++f) {
    const Tri& t = mesh.triangles[f];
    centroid[f] = (mesh.vertices[t[0]] + mesh.vertices[t[1]] + mesh.vertices[t[2]]) / 3.0;
    for (int k = 0; k < 3; ++k) radius[f] = std::max(radius[f], (mesh.vertices[t[k]] - centroid[f]).norm());
  }
  TriangleMesh seen;
  seen.vertices = mesh.vertices;
  for (std::size_t f = 0; f < mesh.triangles.size(); ++f) {
    const Tri& t = mesh.triangles[f];
    const Vec3 c = (mesh.vertices[t[0]] + mesh.vertices[t[1]] + mesh.vertices[t[2]]) / 3.0;
    if (n[f].dot(eye - c) <= 0.0) continue;
    const Vec3 end = c + 1e-6 * (eye - c).normalized();  // stop short of the face itself
    bool hidden = false;
    for (std::size_t g = 0; g < mesh.triangles.size() && !hidden; ++g) {
      if (g == f) continue;
      const Tri& o = mesh.triangles[g];
      const double sg = closest_point_segment_param(centroid[g], eye, end);
      if ((centroid[g] - (eye + sg * (end - eye))).norm() > radius[g]) continue;  // cannot touch the sight line
      hidden = closest_segment_triangle(eye, end, mesh.vertices[o[0]], mesh.vertices[o[1]], mesh.vertices[o[2]])
                   .sq_distance == 0.0;
    }
    if (!hidden) seen.triangles.push_back(t);
  }
  PointCloud view = sample_surface(seen, 3000, derive_seed(seed, 78));
  view.normals.clear();
  const double sigma = 0.002 * extent / std::sqrt(3.0);
  for (Vec3& p : view.points) p += sigma * Vec3(G(rng), G(rng), G(rng));
  truth.s = std::exp(std::log(2.0) * u(rng));
  truth.R = Eigen::Quaterniond(Eigen::Vector4d(u(rng), u(rng), u(rng), u(rng)).normalized()).toRotationMatrix();
  truth.t = -truth.s * (truth.R * eye);
  for (Vec3& p : view.points) p = truth * p;
  return view;
}

TEST(BunnyPartialView, RegistersOrRefusesNeverWrongAndIsNoWorseThanOpen3DRansac) {
  const std::string path = std::string(FRDAC_SHARED_DATA_DIR) + "/bunny/bun_zipper_res3.ply";
  if (!std::filesystem::exists(path)) GTEST_SKIP() << "no " << path;
  const TriangleMesh mesh = read_mesh(path);
  const PointCloud source = sample_surface(mesh, 8000, 9);  // `frdac register --samples 8000`
  const double extent = bounding_box(mesh.vertices).diagonal();
  const bool o3d = registration::baselines::open3d_available();
  int registered = 0;
  for (std::uint64_t seed = 1; seed <= 8; ++seed) {
    Similarity3 truth;
    const PointCloud target = partial_view(mesh, seed, truth);
    registration::PairwiseConfig c;  // frdac register's defaults: the voxel from the target's extent
    c.voxel = c.length_scale = std::round(bounding_box(target.points).diagonal() / 100.0 * 1e4) / 1e4;
    c.scale_min = 0.25;
    c.scale_max = 4.0;
    Problem p;
    p.truth = truth;
    p.extent = extent;
    const registration::PairwiseBench b = registration::bench_pair(source, target, c);
    std::string line = "[bunny view] seed " + std::to_string(seed) + " (scale " + std::to_string(truth.s) + "): ours ";
    if (!b.ours.ok) {
      EXPECT_FALSE(b.ours.status.empty());  // a refusal carries its status and reason
      EXPECT_FALSE(b.ours.reason.empty());
      line += "refused (" + b.ours.status + ")";
    } else {
      ++registered;
      const Errors e = errors_of(p, b.ours.T_target_source.matrix());
      EXPECT_LE(e.rotation_deg, 1.0) << "seed " << seed;
      EXPECT_LE(e.translation_rel, 0.01) << "seed " << seed;
      EXPECT_LE(e.scale_rel, 0.02) << "seed " << seed;  // one side of a noisy surface: scale is the weakest
      line += "(source scale " + std::to_string(b.ours.source_scale_tried) + ") ";
      line += std::to_string(e.rotation_deg) + " deg, " + std::to_string(100 * e.translation_rel) + " %, scale " +
              std::to_string(100 * e.scale_rel) + " %";
      for (const registration::PairwiseBaseline& r : b.baselines) {
        if (r.method != "open3d_ransac_features" || !r.ok) continue;
        const Errors o = errors_of(p, r.T_target_source.matrix());
        EXPECT_LE(e.rotation_deg, std::max(o.rotation_deg, 0.5)) << "seed " << seed;
        EXPECT_LE(e.translation_rel, std::max(o.translation_rel, 0.005)) << "seed " << seed;
        line += "; RANSAC on the same features " + std::to_string(o.rotation_deg) + " deg";
      }
    }
    line += " [ours " + std::to_string(b.ours.timing_ms.total) + " ms";
    for (const registration::PairwiseBaseline& r : b.baselines) line += ", " + r.method + " " + std::to_string(r.solve_ms) + " ms";
    std::cout << line << "]\n";
  }
  // Measured when the test was written: all 8 (the views at scale 0.56 and 1.80-1.84 through the
  // source-scale search; without it they are refused). A regression of the features, the search or
  // the solver shows here.
  EXPECT_EQ(registered, 8);
  if (!o3d) std::cout << "[bunny view] Open3D baselines not built: comparison skipped\n";
}

TEST(BunnyInputs, BadCorrespondenceInputsAreStatusesNotCrashes) {
  registration::PairwiseConfig c;
  c.correspondences = true;
  c.noise_bound = 0.001;
  PointCloud a, b;
  a.points = {{0, 0, 0}, {1, 0, 0}};
  b.points = a.points;
  EXPECT_EQ(registration::register_pair(a, b, c).status, "too_few_correspondences");
  a.points = {{0, 0, 0}, {1, 0, 0}, {2, 0, 0}, {3, 0, 0}};  // collinear
  b.points = a.points;
  EXPECT_EQ(registration::register_pair(a, b, c).status, "degenerate");
  b.points.pop_back();
  EXPECT_FALSE(registration::register_pair(a, b, c).ok);
  a.points[1].x() = std::nan("");
  b.points = a.points;
  EXPECT_EQ(registration::register_pair(a, b, c).status, "invalid_input");
  c.noise_bound = -1.0;
  EXPECT_THROW((void)registration::register_pair(a, b, c), std::invalid_argument);
}

}  // namespace
