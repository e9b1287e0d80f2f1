/// @file proximity_bench.cpp
/// The proximity benchmark harness (see header).

#include "frdac/proximity/anchors/proximity_bench.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <sstream>
#include <numbers>
#include <random>
#include <time.h>

#include "frdac/core/io.hpp"
#include "frdac/core/rng.hpp"
#include "frdac/proximity/anchors/anchors.hpp"
#include "frdac/proximity/capsule_query.hpp"

namespace frdac::proximity::anchors {
namespace {

using Clock = std::chrono::steady_clock;
// Thread CPU time [us]: robust to other processes sharing the cores (wall time is not).
double thread_cpu_us() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return 1e6 * static_cast<double>(ts.tv_sec) + 1e-3 * static_cast<double>(ts.tv_nsec);
}
double us_since(Clock::time_point t0) { return std::chrono::duration<double, std::micro>(Clock::now() - t0).count(); }

double percentile(std::vector<double> v, double p) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const double idx = p * static_cast<double>(v.size() - 1);
  const auto lo = static_cast<std::size_t>(std::floor(idx));
  const auto hi = std::min(lo + 1, v.size() - 1);
  return v[lo] + (idx - static_cast<double>(lo)) * (v[hi] - v[lo]);
}

std::vector<Vec3> vertex_normals(const TriangleMesh& m) {
  std::vector<Vec3> n(m.vertices.size(), Vec3::Zero());
  for (const Tri& t : m.triangles) {
    const Vec3 f = (m.vertices[t[1]] - m.vertices[t[0]]).cross(m.vertices[t[2]] - m.vertices[t[0]]);
    for (int k = 0; k < 3; ++k) n[t[k]] += f;
  }
  for (auto& v : n) {
    const double l = v.norm();
    v = l > 0 ? Vec3(v / l) : Vec3::UnitZ();
  }
  return n;
}

struct Workload {
  std::vector<std::vector<Capsule>> poses;  // [frame][query]
  std::vector<Mat3> A;
  std::vector<Vec3> t;                       // x = A x_nonaffine + t
  std::vector<double> time;
};

}  // namespace

nlohmann::json run_proximity_benchmark(const TriangleMesh& rest, const BenchOptions& o,
                                       const std::function<void(const std::string&)>& progress) {
  const double pi = std::numbers::pi;
  Rng rng(derive_seed(o.seed, 501));
  const std::vector<Vec3> normals = vertex_normals(rest);
  Vec3 centroid = Vec3::Zero();
  for (const auto& v : rest.vertices) centroid += v;
  centroid /= static_cast<double>(rest.vertices.size());
  const double diag = bounding_box(rest.vertices).diagonal();

  // --- tool path over the rest surface (projected with an exact point query) ---
  ProximityModel rest_model(rest);
  CapsuleQuery proj;
  std::uniform_int_distribution<std::size_t> pick(0, rest.vertices.size() - 1);
  const std::size_t anchor_v = pick(rng);
  const Vec3 anchor = rest.vertices[anchor_v], an = normals[anchor_v];
  Vec3 e1 = an.unitOrthogonal(), e2 = an.cross(e1);
  const double path_radius = 0.020, omega = 5.0;  // [m], [rad/s]: ~100 mm/s tip speed
  const double tilt_max = 40.0 * pi / 180.0;
  const double dt_q = 1.0 / (o.camera_hz * o.queries_per_frame);
  const int frames_total = o.frames;
  Workload W;
  std::vector<double> gaps;
  for (int f = 0; f < frames_total; ++f) {
    const double tf = f / o.camera_hz;
    W.time.push_back(tf);
    // affine perturbation about the centroid
    const double a1 = 0.03 * std::sin(2 * pi * 0.5 * tf), a2 = -0.03 * std::sin(2 * pi * 0.4 * tf + 1.0),
                 a3 = 0.02 * std::sin(2 * pi * 0.7 * tf + 2.0), sh = 0.01 * std::sin(2 * pi * 0.3 * tf);
    Mat3 S = Mat3::Identity();
    S(0, 0) += a1; S(1, 1) += a2; S(2, 2) += a3; S(0, 1) += sh;
    const Mat3 R = Eigen::AngleAxisd((1.0 * pi / 180.0) * std::sin(2 * pi * 0.25 * tf),
                                     Vec3(1, 1, 0.5).normalized()).toRotationMatrix();
    const Mat3 A = R * S;
    const Vec3 tr = 0.0015 * Vec3(std::sin(2 * pi * 0.5 * tf), std::cos(2 * pi * 0.3 * tf), std::sin(2 * pi * 0.2 * tf));
    W.A.push_back(A);
    W.t.push_back(centroid + tr - A * centroid);
    std::vector<Capsule> fr;
    for (int j = 0; j < o.queries_per_frame; ++j) {
      const double t = tf + j * dt_q;
      const Vec3 target = anchor + path_radius * (std::cos(omega * t) * e1 + std::sin(omega * t) * e2);
      Capsule pt{target, target, 0.0};
      const ProximityResult pr = proj.query(rest_model, pt, QueryOptions{});
      const Tri& tri = rest.triangles[pr.triangle];
      Vec3 n = pr.barycentric[0] * normals[tri[0]] + pr.barycentric[1] * normals[tri[1]] +
               pr.barycentric[2] * normals[tri[2]];
      n = n.norm() > 0 ? Vec3(n.normalized()) : an;
      const double gap = 0.015 + 0.015 * std::sin(2 * pi * t / 1.5);
      // Side: probe 30 mm beyond the tip on both sides; outside a vessel the distance keeps growing,
      // inside it is capped by the lumen. Keeps the tool outside for meshes whose orientation is
      // inward or inconsistent (e.g. an open CT surface); outward closed meshes are unchanged.
      {
        const double probe = gap + o.radius + 0.030;
        const Vec3 out = pr.p_tissue + probe * n, in = pr.p_tissue - probe * n;
        CapsuleQuery side;
        const double d_out = side.query(rest_model, Capsule{out, out, 0.0}, QueryOptions{}).d_axis;
        side.reset();
        const double d_in = side.query(rest_model, Capsule{in, in, 0.0}, QueryOptions{}).d_axis;
        if (d_in > d_out) n = -n;
      }
      const Vec3 tip = pr.p_tissue + (gap + o.radius) * n;
      const Vec3 tangent = (-std::sin(omega * t) * e1 + std::cos(omega * t) * e2);
      const Vec3 axis_dir = Eigen::AngleAxisd(tilt_max * std::sin(2 * pi * t / 2.3), tangent.normalized()) * n;
      fr.push_back({tip, tip + o.tool_length * axis_dir, o.radius});
      gaps.push_back(gap);
    }
    W.poses.push_back(std::move(fr));
  }
  progress("bench proximity: workload ready (" + std::to_string(frames_total) + " frames x " +
           std::to_string(o.queries_per_frame) + " queries)");

  // Non-affine part, then the affine map.
  auto frame_vertices = [&](int f) {
    std::vector<Vec3> X;
    const double tf = W.time[f];
    if (o.deformation) {
      X = o.deformation(tf);
    } else {
      X = rest.vertices;
      const Vec3 bulge = anchor + 0.015 * (std::cos(2 * pi * tf / 3.0) * e1 + std::sin(2 * pi * tf / 3.0) * e2);
      const double puls = 0.0008 * std::sin(2 * pi * 1.0 * tf);
      for (std::size_t i = 0; i < X.size(); ++i) {
        const double g = std::exp(-(X[i] - bulge).squaredNorm() / (0.020 * 0.020));
        X[i] += (puls + 0.002 * g) * normals[i];
      }
    }
    for (auto& x : X) x = W.A[f] * x + W.t[f];
    return X;
  };

  // --- reference (brute force) on the checked subset ---
  const int Q = o.queries_per_frame;
  auto checked = [&](int f, int j) { return ((f * Q + j) % o.check_every) == 0; };
  std::vector<double> ref(static_cast<std::size_t>(frames_total * Q), std::nan(""));
  nlohmann::json methods = nlohmann::json::object();
  struct Summary {
    std::string name;
    double median, p99, update_ms, cost, max_err;
    bool exact;
    double q_cpu, cost_cpu;
  };
  std::vector<Summary> sums;
  std::vector<double> dmins;
  std::ostringstream trace;  // written atomically at the end (write_file_atomic)
  const bool tracing = !o.trace_path.empty();
  if (tracing) {
    trace << "method,frame,query,query_us,nodes_visited,exact_tests,entries_completed,leaves_visited,d_min_m\n";
  }

  auto run = [&](Method& m, int frames, bool reference, bool is_exact) {
    progress("bench proximity: " + m.name());
    const auto t0 = Clock::now();
    m.build(rest);
    const double build_ms = us_since(t0) / 1e3;
    std::vector<double> qt, ut, cost, nodes, tests, ut_cpu, cost_cpu;
    double q_cpu_total = 0.0;
    std::size_t q_cpu_count = 0;
    double max_err = 0.0;
    int n_checked = 0, n_wrong = 0;
    for (int f = 0; f < frames; ++f) {
      const std::vector<Vec3> V = frame_vertices(f);
      const double cu0 = thread_cpu_us();
      const auto tu = Clock::now();
      m.update(V, W.A[f], W.t[f]);
      const double u_us = us_since(tu);
      const double u_cpu = thread_cpu_us() - cu0;
      ut_cpu.push_back(u_cpu / 1e3);
      const double cq0 = thread_cpu_us();
      std::size_t nq = 0;
      ut.push_back(u_us / 1e3);
      double frame_us = u_us;
      for (int j = 0; j < Q; ++j) {
        if (reference && !checked(f, j)) continue;
        const Capsule& c = W.poses[f][j];
        const auto tq = Clock::now();
        const AnchorResult r = m.query(c);
        const double q_us = us_since(tq);
        ++nq;
        qt.push_back(q_us);
        frame_us += q_us;
        nodes.push_back(m.last_nodes_visited());
        tests.push_back(m.last_exact_tests());
        if (tracing)
          trace << m.name() << ',' << f << ',' << j << ',' << q_us << ',' << nodes.back() << ',' << tests.back() << ','
                << m.last_entries_completed() << ',' << m.last_leaves_visited() << ',' << r.d_min << '\n';
        const std::size_t k = static_cast<std::size_t>(f * Q + j);
        if (reference) {
          ref[k] = r.d_min;
          dmins.push_back(r.d_min);
        } else if (checked(f, j) && !std::isnan(ref[k])) {
          // FCL cannot report penetration: compare with the clearance clamped at 0.
          const double want = m.name().rfind("fcl", 0) == 0 ? std::max(ref[k], 0.0) : ref[k];
          const double err = std::abs(r.d_min - want);
          max_err = std::max(max_err, err);
          ++n_checked;
          if (err > 1e-9 * diag) ++n_wrong;
        }
      }
      cost.push_back(frame_us / 1e3);
      const double q_cpu = thread_cpu_us() - cq0;
      q_cpu_total += q_cpu;
      q_cpu_count += nq;
      cost_cpu.push_back((u_cpu + q_cpu * (reference ? double(Q) / std::max<std::size_t>(nq, 1) : 1.0)) / 1e3);
    }
    nlohmann::json j;
    j["query_median_us"] = percentile(qt, 0.5);
    j["query_p99_us"] = percentile(qt, 0.99);
    j["query_max_us"] = percentile(qt, 1.0);
    double mean = 0;
    for (double x : qt) mean += x;
    j["query_mean_us"] = qt.empty() ? 0.0 : mean / static_cast<double>(qt.size());
    j["update_ms"] = percentile(ut, 0.5);
    j["update_max_ms"] = percentile(ut, 1.0);
    j["build_ms"] = build_ms;
    // cost per camera frame = update + its queries; for the reference only a subset is timed,
    // so it is extrapolated from the median query time.
    const double cpf = reference ? percentile(ut, 0.5) + Q * percentile(qt, 0.5) / 1e3 : percentile(cost, 0.5);
    j["cost_per_frame_ms"] = cpf;
    j["query_cpu_mean_us"] = q_cpu_count ? q_cpu_total / static_cast<double>(q_cpu_count) : 0.0;
    j["update_cpu_ms"] = percentile(ut_cpu, 0.5);
    j["cost_per_frame_cpu_ms"] = percentile(cost_cpu, 0.5);
    j["frames"] = frames;
    j["queries"] = qt.size();
    if (!reference) {
      j["max_error_m"] = max_err;
      j["checked_queries"] = n_checked;
      j["wrong_queries"] = n_wrong;
    } else {
      j["max_error_m"] = 0.0;
      j["checked_queries"] = qt.size();
    }
    if (nodes.size() && percentile(nodes, 1.0) > 0) {
      j["nodes_visited_median"] = percentile(nodes, 0.5);
      j["exact_tests_median"] = percentile(tests, 0.5);
    }
    j["exact"] = is_exact;
    j["notes"] = m.notes();
    methods[m.name()] = j;
    sums.push_back({m.name(), percentile(qt, 0.5), percentile(qt, 0.99), percentile(ut, 0.5), cpf, max_err, is_exact,
                    j["query_cpu_mean_us"].get<double>(), percentile(cost_cpu, 0.5)});
  };

  { auto m = make_brute_force(); run(*m, frames_total, true, true); }
  { auto m = make_dibs(SphereMode::Certified); run(*m, frames_total, false, true); }
  { auto m = make_dibs(SphereMode::Implicit); run(*m, frames_total, false, true); }
  { auto m = make_affine_map(); run(*m, frames_total, false, false); }
#ifndef FRDAC_PROXIMITY_WITH_LIBRARIES
  if (o.run_libraries) progress("bench proximity: built without FRDAC_WITH_ANCHORS: CGAL, Embree, FCL skipped");
  const bool libs = false;
#else
  const bool libs = o.run_libraries;
#endif
  if (libs) {
#ifdef FRDAC_PROXIMITY_WITH_LIBRARIES
    { auto m = make_cgal_aabb(); run(*m, frames_total, false, true); }
    { auto m = make_embree(4); run(*m, frames_total, false, true); }
    { auto m = make_fcl_obbrss(false); run(*m, std::min(o.fcl_frames, frames_total), false, true); }
    { auto m = make_fcl_obbrss(true); run(*m, std::min(o.fcl_frames, frames_total), false, false); }
#endif
  }

  // Ratios against ours (mode C).
  const Summary* ours = nullptr;
  for (const auto& s : sums) if (s.name == "dibs_certified") ours = &s;
  double fastest_lib = std::numeric_limits<double>::infinity();
  std::string fastest_lib_name;
  double cheapest_other = std::numeric_limits<double>::infinity();
  double fastest_lib_cpu = std::numeric_limits<double>::infinity(), cheapest_other_cpu = fastest_lib_cpu;
  for (const auto& s : sums) {
    auto& j = methods[s.name];
    if (ours && ours->median > 0) {
      j["median_ratio_vs_dibs_certified"] = s.median / ours->median;
      j["p99_ratio_vs_dibs_certified"] = s.p99 / ours->p99;
      j["cost_per_frame_ratio_vs_dibs_certified"] = s.cost / ours->cost;
      j["query_cpu_ratio_vs_dibs_certified"] = s.q_cpu / ours->q_cpu;
      j["cost_per_frame_cpu_ratio_vs_dibs_certified"] = s.cost_cpu / ours->cost_cpu;
    }
    const bool lib = s.name == "cgal_aabb" || s.name == "embree" || s.name == "fcl_obbrss";
    if (lib && s.median < fastest_lib) { fastest_lib = s.median; fastest_lib_name = s.name; }
    if (lib) fastest_lib_cpu = std::min(fastest_lib_cpu, s.q_cpu);
    if (lib) cheapest_other_cpu = std::min(cheapest_other_cpu, s.cost_cpu);
    if (lib) cheapest_other = std::min(cheapest_other, s.cost);
  }
  nlohmann::json out;
  out["triangles"] = rest.triangles.size();
  out["vertices"] = rest.vertices.size();
  out["mesh"] = o.mesh_name;
  out["methods"] = methods;
  nlohmann::json wl;
  wl["frames"] = frames_total;
  wl["queries_per_frame"] = Q;
  wl["camera_hz"] = o.camera_hz;
  wl["tool_radius_m"] = o.radius;
  wl["tool_length_m"] = o.tool_length;
  wl["check_every"] = o.check_every;
  wl["fcl_frames"] = std::min(o.fcl_frames, frames_total);
  wl["fcl_note"] = "FCL's correct (top-down) refit is slow, so FCL runs only fcl_frames frames";
  wl["deformation"] = o.deformation_name + " + affine (scale +-3 %, shear 1 %, rotation 1 deg, translation 1.5 mm)";
  wl["seed"] = o.seed;
  wl["d_min_reference_m"] = {{"min", percentile(dmins, 0.0)}, {"median", percentile(dmins, 0.5)},
                             {"max", percentile(dmins, 1.0)}};
  wl["single_thread"] = true;
  out["workload"] = wl;
  if (ours) {
    nlohmann::json s;
    s["fastest_exact_library"] = fastest_lib_name;
    s["median_speedup_vs_fastest_exact_library"] = fastest_lib / ours->median;
    s["lowest_cost_per_frame"] = ours->cost < cheapest_other;
    s["cost_per_frame_ms_best_library"] = cheapest_other;
    s["query_cpu_speedup_vs_fastest_exact_library"] = fastest_lib_cpu / ours->q_cpu;
    s["lowest_cost_per_frame_cpu"] = ours->cost_cpu < cheapest_other_cpu;
    s["cost_per_frame_cpu_ms_best_library"] = cheapest_other_cpu;
    s["timing_note"] = "query_*_us, update_ms and cost_per_frame_ms are wall-clock (steady_clock) per call; *_cpu_* "
                       "are thread CPU time (per-frame batches), robust to other processes on a shared machine";
    out["summary"] = s;
  }
  if (tracing) write_file_atomic(o.trace_path, trace.str());
  return out;
}

}  // namespace frdac::proximity::anchors
