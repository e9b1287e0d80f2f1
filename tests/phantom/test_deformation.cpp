// Tests of the respiratory deformation model and the deformation-range measurement.
#include <gtest/gtest.h>

#include <limits>

#include <algorithm>
#include <cmath>
#include <string>
#include <filesystem>

#include "common.hpp"
#include "frdac/core/io.hpp"
#include "frdac/core/mesh_ops.hpp"
#include "frdac/phantom/deformation.hpp"
#include "frdac/phantom/measure.hpp"

using namespace frdac;
using namespace frdac::phantom;

namespace {
DeformationConfig level_config(Level l) {
  DeformationConfig c;
  c.level = l;
  return c;
}

void expect_fold_free(const TriangleMesh& m) {
  const auto t = analyze_topology(m);
  EXPECT_TRUE(t.watertight());
  EXPECT_TRUE(t.consistently_oriented());
  EXPECT_GT(signed_volume(m), 0.0);
  EXPECT_EQ(count_self_intersections(m, 0), 0u);
}
}  // namespace

TEST(Deformation, ParseAndNames) {
  for (auto l : {Level::Static, Level::Slow, Level::Fast, Level::SuperFast, Level::Mixed, Level::Inspiration, Level::Expiration})
    EXPECT_EQ(parse_level(level_name(l)), l);
  EXPECT_THROW((void)parse_level("medium"), std::invalid_argument);
  for (auto p : {Profile::Sine, Profile::Breathing, Profile::Pump}) EXPECT_EQ(parse_profile(profile_name(p)), p);
  EXPECT_EQ(nominal_frequency(Level::Slow), 1.0);
  EXPECT_EQ(nominal_frequency(Level::Fast), 1.5);
  EXPECT_EQ(nominal_frequency(Level::SuperFast), 2.0);
}

TEST(Deformation, CalibratedRangesMatchPaper) {
  const auto& rest = test::phantom(122806);
  const std::pair<Level, double> cases[] = {
      {Level::Slow, 2.43e-3}, {Level::Fast, 3.64e-3}, {Level::SuperFast, 4.80e-3}};
  for (const auto& [level, target] : cases) {
    const Deformation d(rest, level_config(level));
    const auto m = measure_deformation_range(d);
    SCOPED_TRACE(level_name(level));
    EXPECT_NEAR(m.range, target, 0.05e-3);
    EXPECT_EQ(m.frames, 100u);
    EXPECT_GT(m.reference_points, rest.num_vertices() / 5);
    EXPECT_LT(m.reference_points, rest.num_vertices() * 3 / 4);
    EXPECT_GE(m.true_peak_to_peak, m.range - 1e-12);
    EXPECT_NEAR(m.min_mean, 0.0, 1e-12);  // the s = 0 frames are the reference itself
  }
  // At 2 Hz the 10 Hz camera never samples the peak (docs/phantom.md, aliasing): true p-p is larger.
  const auto sf = measure_deformation_range(Deformation(rest, level_config(Level::SuperFast)));
  EXPECT_GT(sf.true_peak_to_peak, sf.range + 0.2e-3);
  EXPECT_EQ(sf.distinct_states, 3u + 1u);  // phases 0, 0.2/0.8, 0.4/0.6 and the true peak
}

TEST(Deformation, RangeGrowsWithAmplitudeAndObserverCanBePlugged) {
  const auto& rest = test::phantom(23996);
  double prev = -1.0;
  for (double a : {0.0, 0.002, 0.004, 0.008}) {
    DeformationConfig c = level_config(Level::Slow);
    c.amplitude = a;
    const double r = measure_deformation_range(Deformation(rest, c)).range;
    EXPECT_GT(r, prev);
    prev = r;
  }
  // Observing every vertex instead: a uniform unit-weight inflation by a gives D = a exactly for
  // small a relative to the vertex spacing (the nearest rest vertex is the vertex itself).
  MeasureConfig mc;
  mc.observe = [](const TriangleMesh& m) { return m.vertices; };
  DeformationConfig c = level_config(Level::Slow);
  c.amplitude = 1e-5;
  const Deformation d(rest, c, std::vector<double>(rest.num_vertices(), 1.0));
  EXPECT_NEAR(measure_deformation_range(d, mc).range, 1e-5, 1e-9);
}

TEST(Deformation, CalibrationBisectionFindsTheTarget) {
  const auto& rest = test::phantom(20000);
  const double a = calibrate_amplitude(rest, Level::Slow, 2.43e-3, {}, Profile::Sine, 1e-6);
  DeformationConfig c = level_config(Level::Slow);
  c.amplitude = a;
  EXPECT_NEAR(measure_deformation_range(Deformation(rest, c)).range, 2.43e-3, 0.01e-3);
  // The coarse mesh needs about the same amplitude as the default one.
  EXPECT_NEAR(a, kAmplitudeSlow, 0.15 * kAmplitudeSlow);
  EXPECT_THROW((void)calibrate_amplitude(rest, Level::Mixed, 2e-3), std::invalid_argument);
}

TEST(Deformation, DisplacementFollowsTheModel) {
  const auto& rest = test::phantom(23996);
  const Deformation d(rest, level_config(Level::Fast));
  // Sine at 1.5 Hz: s(0) = 0, s(1/3 s) = 1.
  EXPECT_NEAR(d.profile_at(0.0), 0.0, 1e-12);
  EXPECT_NEAR(d.profile_at(1.0 / 3.0), 1.0, 1e-12);
  EXPECT_NEAR(d.scale_at(1.0 / 3.0), kAmplitudeFast, 1e-12);
  const auto v0 = d.vertices_at(0.0);
  for (std::size_t i = 0; i < v0.size(); ++i) ASSERT_EQ(v0[i], rest.vertices[i]);
  const auto v = d.vertices_at(1.0 / 3.0);
  for (std::size_t i = 0; i < v.size(); i += 97) {
    const Vec3 disp = v[i] - rest.vertices[i];
    EXPECT_NEAR(disp.norm(), kAmplitudeFast * d.weights()[i], 1e-12);
    EXPECT_GT(disp.dot(rest.vertex_normals[i]), 0.0);  // outward
  }
  // Weights: Sailer anchors, between the abdominal 0.08 and the BCA 1.0.
  for (double w : d.weights()) {
    EXPECT_GE(w, 0.08 - 1e-9);
    EXPECT_LE(w, 1.0 + 1e-9);
  }
  // Weights and directions vary smoothly over the surface: neighbours differ little.
  double worst_w = 0.0, worst_dir = 1.0;
  for (const Tri& t : rest.triangles)
    for (int k = 0; k < 3; ++k) {
      const auto a = static_cast<std::size_t>(t[k]), b = static_cast<std::size_t>(t[(k + 1) % 3]);
      worst_w = std::max(worst_w, std::abs(d.weights()[a] - d.weights()[b]));
      worst_dir = std::min(worst_dir, d.normals()[a].dot(d.normals()[b]));
    }
  EXPECT_LT(worst_w, 0.05);
  EXPECT_GT(worst_dir, 0.5);
  // mesh_at keeps topology and labels.
  const auto m = d.mesh_at(0.2);
  EXPECT_EQ(m.triangles, rest.triangles);
  EXPECT_EQ(m.labels, rest.labels);
}

TEST(Deformation, ProfilesStayInUnitRange) {
  const auto& rest = test::phantom(20000);
  for (auto p : {Profile::Sine, Profile::Breathing, Profile::Pump}) {
    DeformationConfig c = level_config(Level::Slow);
    c.profile = p;
    const Deformation d(rest, c);
    double lo = 1.0, hi = 0.0;
    for (double t = 0.0; t < 3.0; t += 0.001) {
      const double s = d.profile_at(t);
      lo = std::min(lo, s);
      hi = std::max(hi, s);
      ASSERT_GE(s, -1e-12);
      ASSERT_LE(s, 1.0 + 1e-12);
    }
    EXPECT_LT(lo, 0.01) << profile_name(p);
    EXPECT_GT(hi, 0.99) << profile_name(p);
    // Periodic with 1 s.
    EXPECT_NEAR(d.profile_at(0.3), d.profile_at(1.3), 1e-9) << profile_name(p);
  }
}

TEST(Deformation, MixedScheduleStepsSlowFastSuperFast) {
  const auto& rest = test::phantom(20000);
  DeformationConfig c = level_config(Level::Mixed);
  c.mixed_segment_s = 10.0;
  const Deformation d(rest, c);
  EXPECT_EQ(d.level_at(0.0), Level::Slow);
  EXPECT_EQ(d.level_at(9.99), Level::Slow);
  EXPECT_EQ(d.level_at(10.0), Level::Fast);
  EXPECT_EQ(d.level_at(19.99), Level::Fast);
  EXPECT_EQ(d.level_at(20.0), Level::SuperFast);
  EXPECT_EQ(d.level_at(100.0), Level::SuperFast);
  // Peak amplitude of each segment is that level's calibrated amplitude.
  auto peak = [&](double t0, double t1) {
    double m = 0.0;
    for (double t = t0; t < t1; t += 0.001) m = std::max(m, d.scale_at(t));
    return m;
  };
  EXPECT_NEAR(peak(0.0, 9.99), kAmplitudeSlow, 1e-6 * kAmplitudeSlow);
  EXPECT_NEAR(peak(10.0, 19.99), kAmplitudeFast, 1e-5 * kAmplitudeFast);
  EXPECT_NEAR(peak(20.0, 30.0), kAmplitudeSuperFast, 1e-5 * kAmplitudeSuperFast);
  // Integer cycles per segment: the switches happen at s = 0, so the motion is continuous.
  EXPECT_NEAR(d.scale_at(10.0 - 1e-9), d.scale_at(10.0), 1e-9);
  EXPECT_NEAR(d.scale_at(20.0 - 1e-9), d.scale_at(20.0), 1e-9);
  // Its measured range over the super fast segment equals super fast's.
  MeasureConfig mc;
  mc.start = 20.0;
  const double mixed_sf = measure_deformation_range(d, mc).range;
  const double sf = measure_deformation_range(Deformation(rest, level_config(Level::SuperFast))).range;
  EXPECT_NEAR(mixed_sf, sf, 1e-9);
}

TEST(Deformation, MixedOnRequestSwitchesAtTheNextRestPhaseAndStaysContinuous) {
  const auto& rest = test::phantom(20000);
  DeformationConfig c = level_config(Level::Mixed);
  c.mixed_segment_s = 0.0;  // switches only on request (the study: by progress along the trajectory)
  Deformation d(rest, c);
  EXPECT_EQ(d.level_at(1000.0), Level::Slow);  // nothing requested: slow for ever
  EXPECT_EQ(d.switch_times()[0], std::numeric_limits<double>::infinity());
  // Slow is 1 Hz: a request at 3.3 s takes effect at the rest phase at 4 s.
  EXPECT_NEAR(d.request_level(Level::Fast, 3.3), 4.0, 1e-12);
  EXPECT_NEAR(d.request_level(Level::Fast, 3.9), 4.0, 1e-12);  // already scheduled: unchanged
  EXPECT_EQ(d.level_at(3.999), Level::Slow);
  EXPECT_EQ(d.level_at(4.0), Level::Fast);
  // Fast is 1.5 Hz from 4 s: at 7.2 s it has run 4.8 cycles, so the next rest is 0.2 / 1.5 s later.
  const double t2 = d.request_level(Level::SuperFast, 7.2);
  EXPECT_NEAR(t2, 7.2 + 0.2 / 1.5, 1e-12);
  EXPECT_EQ(d.level_at(t2 - 1e-6), Level::Fast);
  EXPECT_EQ(d.level_at(t2), Level::SuperFast);
  // Continuous surface at both switches (the profile is 0 there), and every level's amplitude reached.
  for (const double ts : {4.0, t2}) {
    EXPECT_NEAR(d.scale_at(ts - 1e-9), d.scale_at(ts + 1e-9), 1e-9);
    EXPECT_NEAR(d.scale_at(ts), 0.0, 1e-12);
  }
  double peak_fast = 0.0, peak_super = 0.0;
  for (double t = 4.0; t < t2; t += 1e-4) peak_fast = std::max(peak_fast, d.scale_at(t));
  for (double t = t2; t < t2 + 1.0; t += 1e-4) peak_super = std::max(peak_super, d.scale_at(t));
  EXPECT_NEAR(peak_fast, kAmplitudeFast, 1e-5 * kAmplitudeFast);
  EXPECT_NEAR(peak_super, kAmplitudeSuperFast, 1e-5 * kAmplitudeSuperFast);
  // Super fast asked first schedules both, fast for one cycle; only the mixed level takes requests.
  Deformation e(rest, c);
  const double te = e.request_level(Level::SuperFast, 2.5);
  EXPECT_NEAR(e.switch_times()[0], 3.0, 1e-12);
  EXPECT_NEAR(te, 3.0 + 1.0 / 1.5, 1e-12);  // one whole fast cycle
  EXPECT_THROW((void)e.request_level(Level::Slow, 5.0), std::invalid_argument);
  Deformation f(rest, level_config(Level::Fast));
  EXPECT_THROW((void)f.request_level(Level::SuperFast, 1.0), std::invalid_argument);
}

TEST(Deformation, InspirationAndExpirationAreStaticOppositeStates) {
  const auto& rest = test::phantom(23996);
  const Deformation ins(rest, level_config(Level::Inspiration));
  const Deformation exp(rest, level_config(Level::Expiration));
  EXPECT_EQ(ins.vertices_at(0.0), ins.vertices_at(3.7));
  const auto a = ins.vertices_at(0.0), b = exp.vertices_at(0.0);
  for (std::size_t i = 0; i < a.size(); i += 13) {
    EXPECT_TRUE(((a[i] - rest.vertices[i]) + (b[i] - rest.vertices[i])).norm() < 1e-15);
    EXPECT_NEAR((a[i] - rest.vertices[i]).norm(), kAmplitudeRespiratory * ins.weights()[i], 1e-12);
  }
  EXPECT_GT(signed_volume(ins.mesh_at(0.0)), signed_volume(rest));
  EXPECT_LT(signed_volume(exp.mesh_at(0.0)), signed_volume(rest));
  const Deformation none(rest, level_config(Level::Static));
  EXPECT_EQ(none.vertices_at(1.0), rest.vertices);
}

TEST(Deformation, NoSelfIntersectionAtTheLargestAmplitudes) {
  // Without the fold guard, anatomy seed 1 at 122,806 triangles folds at the inner arch at the super
  // fast peak (4 pairs of neighbouring triangles); seed 0 (the study's phantom) does not.
  for (auto [n, seed] : {std::pair<std::size_t, std::uint64_t>{122806, 0}, {122806, 1}, {20000, 1}, {20000, 2}}) {
    const auto& rest = test::phantom(n, seed);
    SCOPED_TRACE(testing::Message() << n << " triangles, seed " << seed);
    DeformationConfig sf = level_config(Level::SuperFast);
    sf.anatomy_seed = seed;
    const Deformation d(rest, sf);
    ASSERT_NEAR(d.profile_at(0.25), 1.0, 1e-12);  // 2 Hz peak
    expect_fold_free(d.mesh_at(0.25));
    EXPECT_EQ(d.unresolved_folds(), 0u);
    // The guard is local: it lowers few weights, and only where the surface folded.
    const auto raw = region_weights(rest, sf.weight_smoothing, seed);
    std::size_t changed = 0;
    for (std::size_t i = 0; i < raw.size(); ++i) {
      EXPECT_LE(d.weights()[i], raw[i]);
      changed += d.weights()[i] != raw[i];
    }
    EXPECT_LT(changed, rest.num_vertices() / 100);
    if (n == 122806 && seed == 0) {
      EXPECT_EQ(changed, 0u);  // the study's phantom: bit-identical
    }
    // Headroom: 10 % more amplitude (the guard's margin) still does not fold.
    const auto w = d.weights();
    TriangleMesh over = rest;
    for (std::size_t i = 0; i < over.vertices.size(); ++i)
      over.vertices[i] = rest.vertices[i] + (1.1 * d.scale_at(0.25) * w[i]) * d.normals()[i];
    EXPECT_EQ(count_self_intersections(over, 0), 0u);
    for (auto l : {Level::Inspiration, Level::Expiration}) {
      DeformationConfig c = level_config(l);
      c.anatomy_seed = seed;
      expect_fold_free(Deformation(rest, c).mesh_at(0.0));
    }
  }
}

TEST(Deformation, FoldGuardLeavesAFoldFreeFieldUnchangedAndValidatesItsInput) {
  TriangleMesh m = test::phantom(20000);
  const auto dirs = displacement_directions(m, 0.040, 0);
  const std::vector<double> w(m.num_vertices(), 1.0);
  EXPECT_EQ(unfolded_weights(m, dirs, w, 1e-4), w);  // 0.1 mm folds nothing: bit for bit
  EXPECT_THROW((void)unfolded_weights(m, dirs, std::vector<double>(3, 1.0), 1e-3), std::invalid_argument);
  EXPECT_THROW((void)unfolded_weights(m, dirs, w, std::numeric_limits<double>::quiet_NaN()), std::invalid_argument);
  EXPECT_THROW((void)unfolded_weights(m, dirs, w, 1e-3, 0.5), std::invalid_argument);
  // A displacement beyond what the tubes take folds without the guard and not with it.
  const double a = 0.015;
  TriangleMesh raw = m;
  for (std::size_t i = 0; i < raw.vertices.size(); ++i) raw.vertices[i] += a * dirs[i];
  ASSERT_GT(count_self_intersections(raw, 1), 0u);
  std::size_t left = 99;
  const auto guarded = unfolded_weights(m, dirs, w, a, 1.1, 0.004, &left);
  EXPECT_EQ(left, 0u);
  TriangleMesh fixed = m;
  for (std::size_t i = 0; i < fixed.vertices.size(); ++i) fixed.vertices[i] += (a * guarded[i]) * dirs[i];
  EXPECT_EQ(count_self_intersections(fixed, 0), 0u);
}

TEST(Deformation, UnlabelledMeshInflatesUniformly) {
  // A closed, unlabelled mesh: the phantom without labels and normals.
  TriangleMesh m = test::phantom(20000);
  m.labels.clear();
  m.vertex_normals.clear();
  const Deformation d(m, level_config(Level::Slow));
  for (double w : d.weights()) ASSERT_EQ(w, 1.0);
  const auto n = area_weighted_vertex_normals(m);
  const auto v = d.vertices_at(0.5);
  double mean_dot = 0.0;
  for (std::size_t i = 0; i < v.size(); ++i) {
    ASSERT_LT((v[i] - m.vertices[i] - kAmplitudeSlow * d.normals()[i]).norm(), 1e-12);
    ASSERT_NEAR(d.normals()[i].norm(), 1.0, 1e-9);
    ASSERT_GT(d.normals()[i].dot(n[i]), 0.3);  // smoothed normals stay close to the surface normals
    mean_dot += d.normals()[i].dot(n[i]) / static_cast<double>(v.size());
  }
  EXPECT_GT(mean_dot, 0.97);
  expect_fold_free(d.mesh_at(0.5));
  EXPECT_THROW(Deformation(TriangleMesh{}, level_config(Level::Slow)), std::invalid_argument);
}

TEST(Deformation, RealCtAortaDeformsSmoothly) {
  const std::filesystem::path path = std::filesystem::path(FRDAC_SHARED_DATA_DIR) / "aorta-ct.stl";
  if (!std::filesystem::exists(path)) GTEST_SKIP() << "shared data not found: " << path;
  const TriangleMesh ct = read_mesh(path.string(), LengthUnit::Millimetre);
  ASSERT_GT(ct.num_vertices(), 1000u);
  const auto topo = analyze_topology(ct);
  RecordProperty("ct_inconsistent_edges", std::to_string(topo.inconsistent_edges));
  RecordProperty("ct_boundary_edges", std::to_string(topo.boundary_edges));
  const Deformation d(ct, level_config(Level::Fast));
  const auto v = d.vertices_at(1.0 / 3.0);  // peak
  ASSERT_EQ(v.size(), ct.num_vertices());   // correspondence kept
  double worst = 0.0;
  for (std::size_t i = 0; i < v.size(); ++i) {
    ASSERT_TRUE(v[i].allFinite());
    const double disp = (v[i] - ct.vertices[i]).norm();
    // Unit weights: every vertex with a normal moves by exactly A.
    if (d.normals()[i].norm() > 0.5) {
      ASSERT_NEAR(disp, kAmplitudeFast, 1e-12);
    }
  }
  // Smooth: the displacement difference of neighbouring vertices stays well below A for almost
  // every edge (the CT surface has a staircase texture and a few folded slivers whose area-weighted
  // normals flip, so the extreme edge is not a useful measure).
  std::vector<double> diffs;
  for (const Tri& t : ct.triangles)
    for (int k = 0; k < 3; ++k) {
      const auto a = static_cast<std::size_t>(t[k]), b = static_cast<std::size_t>(t[(k + 1) % 3]);
      const Vec3 da = v[a] - ct.vertices[a], db = v[b] - ct.vertices[b];
      diffs.push_back((da - db).norm());
    }
  std::sort(diffs.begin(), diffs.end());
  const double p50 = diffs[diffs.size() / 2], p99 = diffs[diffs.size() * 99 / 100];
  RecordProperty("p50_over_A", std::to_string(p50 / kAmplitudeFast));
  RecordProperty("p99_over_A", std::to_string(p99 / kAmplitudeFast));
  EXPECT_LT(p50, 0.2 * kAmplitudeFast);
  EXPECT_LT(p99, 0.6 * kAmplitudeFast);
  (void)worst;
  const auto m = d.mesh_at(1.0 / 3.0);
  EXPECT_EQ(m.triangles, ct.triangles);
  EXPECT_GT(std::abs(signed_volume(m)), 0.0);
}
