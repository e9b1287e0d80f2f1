#include <gtest/gtest.h>

#include <cmath>
#include <numeric>

#include "frdac/core/closest_point.hpp"
#include "frdac/sim/depth_camera.hpp"
#include "frdac/sim/primitives.hpp"
#include "frdac/sim/scene.hpp"
#ifdef FRDAC_SIM_HAVE_PHANTOM
#include "frdac/phantom/phantom.hpp"
#endif

using namespace frdac;
using namespace frdac::sim;

namespace {

// Camera at the world origin looking along +z (world = camera optical frame).
const Rigid3 kIdentity = Rigid3::Identity();

CameraConfig noiseless(CameraConfig c = {}) {
  c.scale_noise(0.0);
  return c;
}

Vec3 pixel_ray(const CameraConfig& c, std::uint32_t idx) {
  const int col = static_cast<int>(idx % static_cast<std::uint32_t>(c.width));
  const int row = static_cast<int>(idx / static_cast<std::uint32_t>(c.width));
  const double f = c.focal_px();
  return Vec3((col + 0.5 - 0.5 * c.width) / f, (row + 0.5 - 0.5 * c.height) / f, 1.0);
}

struct Stats {
  double mean = 0, sd = 0;
  std::size_t n = 0;
};
Stats stats(const std::vector<double>& x) {
  Stats s;
  s.n = x.size();
  if (x.empty()) return s;
  s.mean = std::accumulate(x.begin(), x.end(), 0.0) / static_cast<double>(x.size());
  double ss = 0;
  for (double v : x) ss += (v - s.mean) * (v - s.mean);
  s.sd = std::sqrt(ss / static_cast<double>(x.size() - 1));
  return s;
}

}  // namespace

TEST(DepthCamera, IntrinsicsGiveHalfMillimetreAt500mm) {
  CameraConfig c = noiseless();
  c.width = 1280;
  c.height = 800;
  EXPECT_NEAR(c.focal_px(), 1004.6, 1.0);
  DepthCamera cam(c, kIdentity);
  ASSERT_TRUE(cam.set_tissue(make_plane(Vec3(0, 0, 0.5), Vec3(0, 0, -1), 0.4, 2)).empty());
  const auto f = cam.capture(0.0, 0);
  ASSERT_EQ(f.status, CaptureStatus::Ok);
  EXPECT_GT(f.cloud.size(), 0.95 * 1280 * 800);
  // Exact geometry without noise (double-precision re-intersection).
  for (const auto& p : f.cloud.points) ASSERT_NEAR(p.z(), 0.5, 1e-12);
  // Lateral spacing of neighbouring pixels ~0.5 mm.
  std::size_t checked = 0;
  for (std::size_t i = 0; i + 1 < f.cloud.size() && checked < 1000; ++i)
    if (f.pixel[i + 1] == f.pixel[i] + 1) {
      EXPECT_NEAR((f.cloud.points[i + 1] - f.cloud.points[i]).norm(), 0.5 / c.focal_px(), 1e-12);
      EXPECT_NEAR((f.cloud.points[i + 1] - f.cloud.points[i]).norm(), 0.0005, 0.00001);
      ++checked;
    }
  EXPECT_EQ(checked, 1000u);
}

// Fronto-parallel plane: depth error statistics match sigma_z(z, theta) (+ quantisation) within 5 %.
TEST(DepthCamera, PlaneDepthNoiseMatchesModel) {
  for (double z0 : {0.5, 0.6}) {
    CameraConfig c;   // default noise incl. lateral noise, dropouts, quantisation
    DepthCamera cam(c, kIdentity);
    ASSERT_TRUE(cam.set_tissue(make_plane(Vec3(0, 0, z0), Vec3(0, 0, -1), 0.6, 2)).empty());
    const auto f = cam.capture(0.0, 3);
    ASSERT_GT(f.cloud.size(), 200000u);
    std::vector<double> standardized, central;
    const double q2 = c.quantisation * c.quantisation / 12.0;
    for (std::size_t i = 0; i < f.cloud.size(); ++i) {
      const Vec3 d = pixel_ray(c, f.pixel[i]);
      const double theta = std::acos(1.0 / d.norm());
      const double s = c.sigma_axial(z0, theta);
      const double e = f.cloud.points[i].z() - z0;
      standardized.push_back(e / std::sqrt(s * s + q2));
      if (theta < 3.0 * M_PI / 180.0) central.push_back(e);
    }
    const Stats st = stats(standardized);
    EXPECT_NEAR(st.sd, 1.0, 0.05) << "z0 = " << z0;
    EXPECT_NEAR(st.mean, 0.0, 0.02);
    // Near the optical axis: sigma_z(z) = 0.25 mm (z/0.5)^2 within 5 %.
    const Stats sc = stats(central);
    const double expect = std::sqrt(std::pow(0.00025 * (z0 / 0.5) * (z0 / 0.5), 2) + q2);
    EXPECT_GT(sc.n, 1000u);
    EXPECT_NEAR(sc.sd / expect, 1.0, 0.05) << "z0 = " << z0;
    // Random dropout ~1 %.
    EXPECT_NEAR(static_cast<double>(f.dropped_random) / static_cast<double>(f.candidates), 0.01, 0.002);
  }
}

// Tilted plane (45 deg): the angle term of the model is reproduced pixel by pixel.
TEST(DepthCamera, TiltedPlaneNoiseFollowsAngleTerm) {
  CameraConfig c;
  c.lateral_sigma_px = 0.0;   // keep each point on its pixel ray so the true depth is known
  c.lateral_theta_px = 0.0;
  c.quantisation = 0.0;
  const Vec3 n = Vec3(0.0, std::sin(M_PI / 4), -std::cos(M_PI / 4));
  const Vec3 p0(0, 0, 0.55);
  DepthCamera cam(c, kIdentity);
  ASSERT_TRUE(cam.set_tissue(make_plane(p0, n, 0.6, 2)).empty());
  const auto f = cam.capture(0.0, 5);
  ASSERT_GT(f.cloud.size(), 100000u);
  std::vector<double> standardized;
  double theta_min = 10, theta_max = 0;
  for (std::size_t i = 0; i < f.cloud.size(); ++i) {
    const Vec3 d = pixel_ray(c, f.pixel[i]);
    const double z = n.dot(p0) / n.dot(d);
    const double theta = std::acos(std::abs(n.dot(d.normalized())));
    theta_min = std::min(theta_min, theta);
    theta_max = std::max(theta_max, theta);
    standardized.push_back((f.cloud.points[i].z() - z) / c.sigma_axial(z, theta));
  }
  EXPECT_LT(theta_min, 0.6);
  EXPECT_GT(theta_max, 0.9);   // a real spread of angles
  const Stats st = stats(standardized);
  EXPECT_NEAR(st.sd, 1.0, 0.05);
  EXPECT_NEAR(st.mean, 0.0, 0.02);
}

TEST(DepthCamera, GrazingDropoutGrowsWithAngle) {
  CameraConfig c = noiseless();
  c.random_dropout = 0.0;
  c.drop_flying_pixels = false;
  c.projector_shadow = false;
  c.hfov_deg = 8.0;   // narrow field: every ray meets the plane at about the tilt angle
  std::vector<double> ratio;
  for (double tilt_deg : {20.0, 62.0, 68.0, 74.0, 84.0}) {
    const double a = tilt_deg * M_PI / 180.0;
    DepthCamera cam(c, kIdentity);
    ASSERT_TRUE(cam.set_tissue(make_plane(Vec3(0, 0, 0.5), Vec3(std::sin(a), 0, -std::cos(a)), 1.5, 2)).empty());
    const auto f = cam.capture(0.0, 0);
    ASSERT_GT(f.candidates, 0u);
    ratio.push_back(static_cast<double>(f.dropped_grazing) / static_cast<double>(f.candidates - f.dropped_range));
    // Expected from the linear keep-probability ramp at the tilt angle (+-4 deg of field).
    EXPECT_NEAR(ratio.back(), 1.0 - c.grazing_keep_probability(a), 0.15) << tilt_deg;
  }
  EXPECT_LT(ratio.front(), 1e-9);
  for (std::size_t i = 1; i < ratio.size(); ++i) EXPECT_GT(ratio[i], ratio[i - 1]);
  EXPECT_GT(ratio.back(), 0.6);
}

TEST(DepthCamera, ToolOccludesAndShadowsTheTissue) {
  CameraConfig c = noiseless();
  c.random_dropout = 0.0;
  c.flying_blend_probability = 0.0;   // surface points only (the mixed pixels have their own test)
  const ToolPose tool{Vec3(0.06, 0.01, 0.30), Vec3(0.0, 0.0, 0.42)};
  DepthCamera cam(c, kIdentity);
  ASSERT_TRUE(cam.set_tissue(make_plane(Vec3(0, 0, 0.5), Vec3(0, 0, -1), 0.6, 2)).empty());
  const auto without = cam.capture(0.0, 0);
  cam.set_tool(tool);
  const auto with = cam.capture(0.0, 0);
  EXPECT_GT(with.tool_hits, 500u);
  EXPECT_EQ(without.tool_hits, 0u);
  // The tool's own pixels plus its projector shadow are missing from the tissue.
  EXPECT_GE(without.cloud.size(), with.cloud.size() + with.tool_hits);
  EXPECT_GT(with.dropped_shadow, 0u);
  for (auto s : with.source) EXPECT_EQ(s, HitSource::Tissue);
  // No kept point is behind the shaft (wrist -> RCM), seen from the camera or from the projector.
  const double r_in = c.tool.shaft_radius * std::cos(M_PI / c.tool.segments) - 1e-7;
  const Vec3 proj = c.baseline * Vec3::UnitX();
  const Vec3 wrist = tool.tip + c.tool.jaw_length * tool.axis_to_rcm();
  // (Only rays whose closest approach is along the shaft side, not at its end caps, are decisive.)
  for (const auto& p : with.cloud.points)
    for (const Vec3& from : {Vec3(Vec3::Zero()), proj}) {
      const auto r = closest_segment_segment(from, p, wrist, tool.rcm);
      if (r.t > 0.01 && r.t < 0.99) {
        ASSERT_GE(std::sqrt(r.sq_distance), r_in);
      }
    }
  // Every removed pixel was really blocked: points present without the tool but missing with it.
  std::vector<char> present(static_cast<std::size_t>(c.width * c.height), 0);
  for (auto px : with.pixel) present[px] = 1;
  std::size_t removed = 0;
  for (std::size_t i = 0; i < without.cloud.size(); ++i) {
    if (present[without.pixel[i]]) continue;
    ++removed;
    const Vec3& p = without.cloud.points[i];
    const double dc = std::sqrt(closest_segment_segment(Vec3::Zero(), p, tool.tip, tool.rcm).sq_distance);
    const double dp = std::sqrt(closest_segment_segment(proj, p, tool.tip, tool.rcm).sq_distance);
    ASSERT_LE(std::min(dc, dp), std::hypot(c.tool.shaft_radius, 0.5 * c.tool.jaw_width) + 1e-4);
  }
  EXPECT_EQ(removed, without.cloud.size() - with.cloud.size());
  // Optionally keep the instrument's points.
  CameraConfig ck = c;
  ck.keep_tool_points = true;
  DepthCamera cam2(ck, kIdentity);
  ASSERT_TRUE(cam2.set_tissue(make_plane(Vec3(0, 0, 0.5), Vec3(0, 0, -1), 0.6, 2)).empty());
  cam2.set_tool(tool);
  const auto kept = cam2.capture(0.0, 0);
  const auto n_tool = std::count(kept.source.begin(), kept.source.end(), HitSource::Tool);
  EXPECT_GT(n_tool, 300);
  EXPECT_LE(static_cast<std::size_t>(n_tool), kept.tool_hits);
  // Removing the tool restores the frame.
  cam.set_tool(std::nullopt);
  EXPECT_EQ(cam.capture(0.0, 0).cloud.size(), without.cloud.size());
}

TEST(DepthCamera, FlyingPixelsAreDroppedOrBlendedBetweenTheTwoDepths) {
  // Tool in front of a plane: the plane's pixels next to the tool's silhouette see a depth jump of
  // ~0.1 m, far beyond flying_jump. Noiseless, so any point off the plane is a mixed pixel.
  const ToolPose tool{Vec3(0.06, 0.01, 0.30), Vec3(0.0, 0.0, 0.42)};
  auto render = [&](double p_blend) {
    CameraConfig c = noiseless();
    c.random_dropout = 0.0;
    c.projector_shadow = false;
    c.flying_blend_probability = p_blend;
    DepthCamera cam(c, kIdentity);
    EXPECT_TRUE(cam.set_tissue(make_plane(Vec3(0, 0, 0.5), Vec3(0, 0, -1), 0.6, 2)).empty());
    cam.set_tool(tool);
    return cam.capture(0.0, 0);
  };
  const auto all = render(1.0), none = render(0.0), half = render(0.5);
  auto off_plane = [](const CameraFrame& f) {
    std::size_t n = 0;
    for (const auto& q : f.cloud.points) {
      if (q.z() < 0.5 - 1e-9) {
        ++n;
        EXPECT_GT(q.z(), 0.30 - 1e-9);   // between the tool's nearest depth and the plane
      }
      EXPECT_LT(q.z(), 0.5 + 1e-9);      // never behind the plane
    }
    return n;
  };
  // p = 1: every flying pixel is kept, floating between the two surfaces, and labelled tissue.
  EXPECT_GT(all.blended_flying, 100u);
  EXPECT_EQ(all.dropped_flying, 0u);
  EXPECT_EQ(off_plane(all), all.blended_flying);
  // p = 0: the same pixels are dropped instead (the random streams are the same up to that choice;
  // at p = 1 a blend outside the depth range is dropped as out of range).
  EXPECT_EQ(none.blended_flying, 0u);
  EXPECT_EQ(none.dropped_flying, all.blended_flying + (all.dropped_range - none.dropped_range));
  EXPECT_EQ(off_plane(none), 0u);
  EXPECT_EQ(none.cloud.size() + all.blended_flying, all.cloud.size());
  // p = 0.5: about half of them are kept.
  const std::size_t flying = half.blended_flying + half.dropped_flying + (half.dropped_range - none.dropped_range);
  EXPECT_EQ(flying, none.dropped_flying);
  EXPECT_NEAR(static_cast<double>(half.blended_flying) / static_cast<double>(flying), 0.5, 0.1);
  EXPECT_EQ(off_plane(half), half.blended_flying);
  // With the projector shadow on, every candidate is either kept (exact or blended) or dropped for
  // exactly one reason; kept mixed pixels are never counted as dropped.
  {
    CameraConfig c = noiseless();
    c.flying_blend_probability = 0.5;
    DepthCamera cam(c, kIdentity);
    ASSERT_TRUE(cam.set_tissue(make_plane(Vec3(0, 0, 0.5), Vec3(0, 0, -1), 0.6, 2)).empty());
    cam.set_tool(tool);
    const auto f = cam.capture(0.0, 0);
    EXPECT_GT(f.blended_flying, 0u);
    EXPECT_GT(f.dropped_shadow, 0u);
    EXPECT_EQ(f.cloud.size() + f.dropped_range + f.dropped_grazing + f.dropped_random + f.dropped_shadow +
                  f.dropped_flying,
              f.candidates);
    EXPECT_EQ(off_plane(f), f.blended_flying);
  }
  // A bad probability is a configuration error.
  CameraConfig bad;
  bad.flying_blend_probability = 1.5;
  EXPECT_FALSE(bad.validate().empty());
}

TEST(DepthCamera, FramesAreReproducibleForASeed) {
  auto render = [](std::uint64_t seed, std::uint64_t frame) {
    CameraConfig c;
    c.seed = seed;
    DepthCamera cam(c, kIdentity);
    (void)cam.set_tissue(make_icosphere(Vec3(0, 0, 0.5), 0.08, 4));
    return cam.capture(0.1 * static_cast<double>(frame), frame);
  };
  const auto a = render(7, 3), b = render(7, 3), d = render(7, 4), e = render(8, 3);
  ASSERT_EQ(a.cloud.size(), b.cloud.size());
  ASSERT_GT(a.cloud.size(), 1000u);
  for (std::size_t i = 0; i < a.cloud.size(); ++i) ASSERT_EQ(a.cloud.points[i], b.cloud.points[i]);
  EXPECT_EQ(a.pixel, b.pixel);
  EXPECT_DOUBLE_EQ(a.cloud.stamp, 0.1 * 3.0);
  auto differs = [](const CameraFrame& x, const CameraFrame& y) {
    if (x.cloud.size() != y.cloud.size()) return true;
    for (std::size_t i = 0; i < x.cloud.size(); ++i)
      if (x.cloud.points[i] != y.cloud.points[i]) return true;
    return false;
  };
  EXPECT_TRUE(differs(a, d));
  EXPECT_TRUE(differs(a, e));
}

TEST(DepthCamera, RefitFollowsTheDeformedMesh) {
  CameraConfig c = noiseless();
  DepthCamera cam(c, kIdentity);
  auto plane = make_plane(Vec3(0, 0, 0.5), Vec3(0, 0, -1), 0.1, 8);
  ASSERT_TRUE(cam.set_tissue(plane).empty());
  const auto f0 = cam.capture(0.0, 0);
  for (auto& v : plane.vertices) v.z() += 0.05;
  ASSERT_TRUE(cam.update_tissue(plane.vertices));
  const auto f1 = cam.capture(0.1, 1);
  ASSERT_GT(f0.cloud.size(), 1000u);
  ASSERT_GT(f1.cloud.size(), 1000u);
  for (const auto& p : f1.cloud.points) ASSERT_NEAR(p.z(), 0.55, 1e-12);
  EXPECT_LT(f1.cloud.size(), f0.cloud.size());   // farther plane covers fewer pixels
  // Wrong vertex count or non-finite input is rejected and keeps the old geometry.
  EXPECT_FALSE(cam.update_tissue(std::vector<Vec3>(3, Vec3::Zero())));
  auto bad = plane.vertices;
  bad[0].x() = std::nan("");
  EXPECT_FALSE(cam.update_tissue(bad));
  EXPECT_EQ(cam.capture(0.1, 1).cloud.size(), f1.cloud.size());
}

// Phantom-like curved surface: per-pixel depth error against a noiseless render with the same seed
// (identical dropouts) matches the model, using the hit normals for theta.
namespace {
void check_surface_noise(const TriangleMesh& mesh, const Rigid3& T_world_camera, std::size_t min_points) {
  CameraConfig c;
  c.output_normals = true;
  CameraConfig c0 = c;
  c0.scale_noise(0.0);
  DepthCamera noisy(c, T_world_camera), clean(c0, T_world_camera);
  ASSERT_TRUE(noisy.set_tissue(mesh).empty());
  ASSERT_TRUE(clean.set_tissue(mesh).empty());
  const auto fn = noisy.capture(0.0, 11), fc = clean.capture(0.0, 11);
  ASSERT_EQ(fn.pixel, fc.pixel);
  ASSERT_GT(fn.cloud.size(), min_points);
  const double q2 = c.quantisation * c.quantisation / 12.0;
  std::vector<double> standardized;
  double theta_max = 0;
  for (std::size_t i = 0; i < fc.cloud.size(); ++i) {
    const Vec3& p = fc.cloud.points[i];
    const double theta = std::acos(std::min(1.0, std::abs(fc.cloud.normals[i].dot(p.normalized()))));
    theta_max = std::max(theta_max, theta);
    const double s = c.sigma_axial(p.z(), theta);
    standardized.push_back((fn.cloud.points[i].z() - p.z()) / std::sqrt(s * s + q2));
  }
  EXPECT_GT(theta_max, 60.0 * M_PI / 180.0);
  const Stats st = stats(standardized);
  EXPECT_NEAR(st.sd, 1.0, 0.05);
  EXPECT_NEAR(st.mean, 0.0, 0.03);
}
}  // namespace

TEST(DepthCamera, CurvedSurfaceNoiseMatchesModel) {
  check_surface_noise(make_icosphere(Vec3(0, 0, 0.55), 0.1, 5), kIdentity, 20000);
}

TEST(DepthCamera, PhantomNoiseMatchesModel) {
#ifdef FRDAC_SIM_HAVE_PHANTOM
  phantom::PhantomConfig pc;
  pc.triangles = 40000;
  const TriangleMesh mesh = phantom::generate_phantom(pc);
  check_surface_noise(mesh, SceneConfig::default_scene().T_world_camera, 5000);
#else
  GTEST_SKIP() << "phantom library (generate_phantom) not available in this build";
#endif
}

TEST(DepthCamera, BadInputGivesErrorOrStatus) {
  CameraConfig c;
  c.width = 0;
  EXPECT_THROW(DepthCamera(c, kIdentity), CameraError);
  c.width = 640;
  c.height = -1;
  EXPECT_THROW(DepthCamera(c, kIdentity), CameraError);
  EXPECT_FALSE(CameraConfig{}.validate().size());
  // Nothing in the scene.
  DepthCamera cam(CameraConfig{}, kIdentity);
  const auto f0 = cam.capture(0.0, 0);
  EXPECT_EQ(f0.status, CaptureStatus::NoGeometry);
  EXPECT_TRUE(f0.cloud.empty());
  // Invalid mesh.
  TriangleMesh bad;
  EXPECT_FALSE(cam.set_tissue(bad).empty());
  // Looking away: the sphere is behind the camera.
  ASSERT_TRUE(cam.set_tissue(make_icosphere(Vec3(0, 0, -0.5), 0.1, 3)).empty());
  const auto f1 = cam.capture(0.0, 1);
  EXPECT_EQ(f1.status, CaptureStatus::NoHits);
  EXPECT_TRUE(f1.cloud.empty());
  EXPECT_EQ(f1.hits, 0u);
  EXPECT_DOUBLE_EQ(f1.dropout_ratio(), 0.0);
  // Out of the depth range: hits but no points.
  ASSERT_TRUE(cam.set_tissue(make_icosphere(Vec3(0, 0, 1.5), 0.1, 3)).empty());
  const auto f2 = cam.capture(0.0, 2);
  EXPECT_EQ(f2.status, CaptureStatus::NoHits);
  EXPECT_GT(f2.dropped_range, 0u);
  EXPECT_DOUBLE_EQ(f2.dropout_ratio(), 1.0);
}

TEST(FrameSchedule, DeliversTheNewestFrameAfterLatency) {
  FrameSchedule s;
  EXPECT_TRUE(s.validate().empty());
  EXPECT_EQ(s.latest_delivered(0.0), -1);
  EXPECT_EQ(s.latest_delivered(0.054), -1);
  EXPECT_EQ(s.latest_delivered(0.066), 0);
  for (int i = 0; i < 5000; ++i) {
    const double t = 0.0005 * i;
    const auto k = s.latest_delivered(t);
    if (k >= 0) {
      ASSERT_LE(s.delivery_time(k), t);
    }
    ASSERT_GT(s.delivery_time(k + 1), t);
    ASSERT_NEAR(s.delivery_time(k + 1) - s.capture_time(k + 1), s.latency, s.jitter + 1e-12);
  }
  FrameSchedule bad;
  bad.jitter = 0.06;
  EXPECT_FALSE(bad.validate().empty());
  bad = FrameSchedule{};
  bad.period = 0.0;
  EXPECT_FALSE(bad.validate().empty());
}
