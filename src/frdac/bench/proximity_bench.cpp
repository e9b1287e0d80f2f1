/// @file proximity_bench.cpp
/// The proximity benchmark harness (see header).

#include "frdac/bench/proximity_bench.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <sstream>
#include <limits>
#include <map>
#include <numbers>
#include <random>
#include <time.h>

#if defined(__GLIBC__)
#include <malloc.h>
#endif

#include "frdac/core/stats.hpp"
#include "frdac/core/io.hpp"
#include "frdac/core/rng.hpp"
#include "frdac/proximity/baselines/baselines.hpp"
#include "frdac/proximity/capsule_query.hpp"

namespace frdac::bench {

using namespace frdac::proximity;
using namespace frdac::proximity::baselines;

namespace {

using Clock = std::chrono::steady_clock;
// Thread CPU time [us]: robust to other processes sharing the cores (wall time is not).
double thread_cpu_us() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return 1e6 * static_cast<double>(ts.tv_sec) + 1e-3 * static_cast<double>(ts.tv_nsec);
}
double us_since(Clock::time_point t0) { return std::chrono::duration<double, std::micro>(Clock::now() - t0).count(); }

/// Bytes in use on the heap: malloc'd plus mmapped chunks (glibc's mallinfo2); -1 without glibc.
std::int64_t heap_in_use() {
#if defined(__GLIBC__)
  const struct mallinfo2 mi = mallinfo2();
  return static_cast<std::int64_t>(mi.uordblks + mi.hblkhd);
#else
  return -1;
#endif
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

/// The benchmark's input: per camera frame the affine map and the tool poses of its queries.
struct Workload {
  std::vector<std::vector<Capsule>> poses;  // [frame][query]
  std::vector<Mat3> A;
  std::vector<Vec3> t;                       // x = A x_nonaffine + t
  std::vector<double> time;
  Vec3 path_centre = Vec3::Zero();           // the rest vertex the tool circles around
  Vec3 e1 = Vec3::Zero(), e2 = Vec3::Zero(); // the tangent plane of the path
};

/// The affine perturbation of frame time tf about `centroid`: anisotropic scale, shear, rotation, translation.
void add_affine(Workload& W, double tf, const Vec3& centroid) {
  const double pi = std::numbers::pi;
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
}

/// The tool path over the rest surface (projected with an exact point query): a circle of 20 mm
/// around a random vertex at ~100 mm/s, the gap to the surface breathing between 0 and 30 mm, the
/// shaft tilted by up to 40 deg.
Workload make_workload(const TriangleMesh& rest, const std::vector<Vec3>& normals, const ProximityBenchOptions& o, Rng& rng) {
  const double pi = std::numbers::pi;
  Vec3 centroid = Vec3::Zero();
  for (const auto& v : rest.vertices) centroid += v;
  centroid /= static_cast<double>(rest.vertices.size());
  ProximityModel rest_model(rest);
  CapsuleQuery proj;
  std::uniform_int_distribution<std::size_t> pick(0, rest.vertices.size() - 1);
  std::size_t centre_v = pick(rng);
  if (o.path_centre_near) {
    double best = std::numeric_limits<double>::infinity();
    for (std::size_t i = 0; i < rest.vertices.size(); ++i) {
      const double d = (rest.vertices[i] - *o.path_centre_near).squaredNorm();
      if (d < best) best = d, centre_v = i;
    }
  }
  Workload W;
  W.path_centre = rest.vertices[centre_v];
  const Vec3 an = normals[centre_v];
  W.e1 = an.unitOrthogonal();
  W.e2 = an.cross(W.e1);
  const Vec3 e1 = W.e1, e2 = W.e2;
  const double path_radius = 0.020, omega = 5.0;  // [m], [rad/s]: ~100 mm/s tip speed
  const double tilt_max = 40.0 * pi / 180.0;
  const double dt_q = 1.0 / (o.camera_hz * o.queries_per_frame);
  for (int f = 0; f < o.frames; ++f) {
    const double tf = f / o.camera_hz;
    W.time.push_back(tf);
    add_affine(W, tf, centroid);
    std::vector<Capsule> fr;
    for (int j = 0; j < o.queries_per_frame; ++j) {
      const double t = tf + j * dt_q;
      const Vec3 target = W.path_centre + path_radius * (std::cos(omega * t) * e1 + std::sin(omega * t) * e2);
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
    }
    W.poses.push_back(std::move(fr));
  }
  return W;
}

/// Frame f's vertices: the non-affine part (the caller's deformation, or a radial pulsation plus a
/// moving bulge), then the frame's affine map.
std::vector<Vec3> frame_vertices(const TriangleMesh& rest, const std::vector<Vec3>& normals, const Workload& W,
                                 const ProximityBenchOptions& o, int f) {
  const double pi = std::numbers::pi;
  std::vector<Vec3> X;
  const double tf = W.time[f];
  if (o.deformation) {
    X = o.deformation(tf);
  } else {
    X = rest.vertices;
    const Vec3 bulge =
        W.path_centre + 0.015 * (std::cos(2 * pi * tf / 3.0) * W.e1 + std::sin(2 * pi * tf / 3.0) * W.e2);
    const double puls = 0.0008 * std::sin(2 * pi * 1.0 * tf);
    for (std::size_t i = 0; i < X.size(); ++i) {
      const double g = std::exp(-(X[i] - bulge).squaredNorm() / (0.020 * 0.020));
      X[i] += (puls + 0.002 * g) * normals[i];
    }
  }
  for (auto& x : X) x = W.A[f] * x + W.t[f];
  return X;
}

/// One method's headline figures, for the ratios.
struct Summary {
  std::string name;
  double median, p99, update_ms, cost, max_err;
  bool exact;
  double q_cpu, cost_cpu;
};

/// The state shared by the methods of one benchmark run: the brute-force reference of the checked
/// queries, the summaries, the per-method JSON and the optional per-query trace.
struct Bench {
  const TriangleMesh& rest;
  const std::vector<Vec3>& normals;
  const Workload& W;
  const ProximityBenchOptions& o;
  const std::function<void(const std::string&)>& progress;
  double diag = 0.0;
  std::vector<double> ref;     // [frame * Q + query], NaN when not checked
  std::vector<double> dmins;   // the reference's distances
  std::vector<Summary> sums;
  nlohmann::json methods = nlohmann::json::object();
  bool tracing = false;
  std::ostringstream trace;    // written atomically at the end (write_file_atomic)

  Bench(const TriangleMesh& rest_, const std::vector<Vec3>& normals_, const Workload& W_, const ProximityBenchOptions& o_,
        const std::function<void(const std::string&)>& progress_)
      : rest(rest_), normals(normals_), W(W_), o(o_), progress(progress_),
        diag(bounding_box(rest_.vertices).diagonal()),
        ref(static_cast<std::size_t>(o_.frames * o_.queries_per_frame), std::nan("")),
        tracing(!o_.trace_path.empty()) {
    if (tracing)
      trace << "method,frame,query,query_us,nodes_visited,exact_tests,entries_completed,leaves_visited,d_min_m\n";
  }
  [[nodiscard]] bool checked(int f, int j) const { return ((f * o.queries_per_frame + j) % o.check_every) == 0; }
  void run(Method& m, int frames, bool reference, bool is_exact);
};

/// Times method `m` over the first `frames` frames: update, then every query (only the checked ones
/// for the reference, which records their distances); the others are checked against the reference.
void Bench::run(Method& m, int frames, bool reference, bool is_exact) {
  const int Q = o.queries_per_frame;
  progress("bench proximity: " + m.name());
  const std::int64_t heap0 = heap_in_use();
  std::int64_t heap_bytes = -1;
  const auto t0 = Clock::now();
  m.build(rest);
  const double build_ms = us_since(t0) / 1e3;
  std::vector<double> qt, ut, cost, nodes, tests, ut_cpu, cost_cpu;
  double q_cpu_total = 0.0;
  std::size_t q_cpu_count = 0;
  double max_err = 0.0;
  int n_checked = 0, n_wrong = 0;
  for (int f = 0; f < frames; ++f) {
    const std::vector<Vec3> V = frame_vertices(rest, normals, W, o, f);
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
      const BaselineResult r = m.query(c);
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
    const double q_cpu = thread_cpu_us() - cq0;
    if (f == 0 && heap0 >= 0)  // what the method holds after its build and first frame (not this frame's input)
      heap_bytes = heap_in_use() - heap0 - static_cast<std::int64_t>(V.capacity() * sizeof(Vec3));
    cost.push_back(frame_us / 1e3);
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
  // Memory: heap bytes held after the build and the first frame (incl. the method's own vertex
  // copies); a library that counts its own allocations (Embree) may say more, and the larger counts.
  const std::int64_t reported = m.reported_bytes();
  const std::int64_t held = std::max(heap_bytes, reported);
  if (heap_bytes >= 0) j["heap_bytes"] = heap_bytes;
  if (reported >= 0) j["reported_bytes"] = reported;
  if (held >= 0) {
    j["memory_bytes"] = held;
    j["bytes_per_triangle"] = static_cast<double>(held) / static_cast<double>(std::max<std::size_t>(rest.triangles.size(), 1));
  }
  j["notes"] = m.notes();
  methods[m.name()] = j;
  sums.push_back({m.name(), percentile(qt, 0.5), percentile(qt, 0.99), percentile(ut, 0.5), cpf, max_err, is_exact,
                  j["query_cpu_mean_us"].get<double>(), percentile(cost_cpu, 0.5)});
}

/// Adds each method's ratios against ours (DIBS mode C) to `methods`; returns the "summary" object
/// (null without ours).
nlohmann::json ratios_and_summary(const std::vector<Summary>& sums, nlohmann::json& methods) {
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
  if (!ours) return nullptr;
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
  return s;
}

/// The "workload" object: what every method ran.
nlohmann::json workload_json(const ProximityBenchOptions& o, const Workload& W, const std::vector<double>& dmins) {
  nlohmann::json wl;
  wl["path_centre_m"] = {W.path_centre.x(), W.path_centre.y(), W.path_centre.z()};
  wl["frames"] = o.frames;
  wl["queries_per_frame"] = o.queries_per_frame;
  wl["camera_hz"] = o.camera_hz;
  wl["tool_radius_m"] = o.radius;
  wl["tool_length_m"] = o.tool_length;
  wl["check_every"] = o.check_every;
  wl["fcl_frames"] = std::min(o.fcl_frames, o.frames);
  wl["fcl_note"] = "FCL's correct (top-down) refit is slow, so FCL runs only fcl_frames frames";
  wl["deformation"] = o.deformation_name + " + affine (scale +-3 %, shear 1 %, rotation 1 deg, translation 1.5 mm)";
  wl["seed"] = o.seed;
  wl["d_min_reference_m"] = {{"min", percentile(dmins, 0.0)}, {"median", percentile(dmins, 0.5)},
                             {"max", percentile(dmins, 1.0)}};
  wl["single_thread"] = true;
  return wl;
}

}  // namespace

nlohmann::json run_proximity_benchmark(const TriangleMesh& rest, const ProximityBenchOptions& o,
                                       const std::function<void(const std::string&)>& progress) {
  Rng rng(derive_seed(o.seed, 501));
  const std::vector<Vec3> normals = vertex_normals(rest);
  const Workload W = make_workload(rest, normals, o, rng);
  progress("bench proximity: workload ready (" + std::to_string(o.frames) + " frames x " +
           std::to_string(o.queries_per_frame) + " queries)");

  Bench b(rest, normals, W, o, progress);

  const int frames_total = o.frames;
  auto run = [&](std::unique_ptr<Method> m, int frames, bool is_exact) {
    if (o.methods.empty() || std::find(o.methods.begin(), o.methods.end(), m->name()) != o.methods.end())
      b.run(*m, frames, false, is_exact);
  };
  { auto m = make_brute_force(); b.run(*m, frames_total, true, true); }
  run(make_dibs(SphereMode::Certified), frames_total, true);
  run(make_dibs(SphereMode::Implicit), frames_total, true);
  run(make_affine_map(), frames_total, false);
#ifndef FRDAC_PROXIMITY_WITH_LIBRARIES
  if (o.run_libraries) progress("bench proximity: built without FRDAC_WITH_BASELINES: CGAL, Embree, FCL skipped");
#else
  if (o.run_libraries) {
    run(make_cgal_aabb(), frames_total, true);
    run(make_embree(4), frames_total, true);
    run(make_fcl_obbrss(false), std::min(o.fcl_frames, frames_total), true);
    run(make_fcl_obbrss(true), std::min(o.fcl_frames, frames_total), false);
  }
#endif

  nlohmann::json summary = ratios_and_summary(b.sums, b.methods);
  nlohmann::json out;
  out["triangles"] = rest.triangles.size();
  out["vertices"] = rest.vertices.size();
  out["mesh"] = o.mesh_name;
  out["methods"] = b.methods;
  out["workload"] = workload_json(o, W, b.dmins);
  if (!summary.is_null()) out["summary"] = summary;
  if (b.tracing) write_file_atomic(o.trace_path, b.trace.str());
  return out;
}

namespace {

/// The fits of one method over the sizes (see run_proximity_scaling).
nlohmann::json scaling_fits(const std::vector<double>& n, const std::vector<double>& med,
                            const std::vector<double>& p99, const std::vector<double>& upd) {
  std::vector<double> ln_n, ln_med, ln_upd;
  for (std::size_t k = 0; k < n.size(); ++k) {
    ln_n.push_back(std::log(n[k]));
    ln_med.push_back(std::log(std::max(med[k], 1e-12)));
    ln_upd.push_back(std::log(std::max(upd[k], 1e-12)));
  }
  auto vs_ln_n = [&](const std::vector<double>& y) {
    const LineFit f = fit_line(ln_n, y);
    return nlohmann::json{{"intercept", f.intercept}, {"slope", f.slope}, {"r2", f.r2},
                          {"per_doubling_us", f.slope * std::log(2.0)}};
  };
  auto power = [&](const std::vector<double>& ln_y, const char* unit) {  // y = c n^k
    const LineFit f = fit_line(ln_n, ln_y);
    return nlohmann::json{{std::string("coefficient_") + unit, std::exp(f.intercept)}, {"exponent", f.slope}, {"r2", f.r2}};
  };
  const LineFit u = fit_line(n, upd);
  nlohmann::json j;
  j["query_median_us_vs_ln_n"] = vs_ln_n(med);
  j["query_p99_us_vs_ln_n"] = vs_ln_n(p99);
  j["update_ms_vs_n"] = {{"intercept_ms", u.intercept}, {"slope_ns_per_triangle", u.slope * 1e6}, {"r2", u.r2}};
  j["query_median_power"] = power(ln_med, "us");
  j["update_power"] = power(ln_upd, "ms");
  return j;
}

}  // namespace

nlohmann::json run_proximity_scaling(const std::vector<std::size_t>& sizes, const ProximityBenchOptions& options,
                                     const std::function<ProximityScalingCase(std::size_t)>& make_case,
                                     const std::function<void(const std::string&)>& progress) {
  nlohmann::json rows = nlohmann::json::array();
  struct Series {
    std::vector<double> n, med, p99, upd;
  };
  std::map<std::string, Series> series;
  std::optional<Vec3> centre = options.path_centre_near;
  for (const std::size_t size : sizes) {
    progress("bench proximity --scaling: " + std::to_string(size) + " triangles");
    ProximityBenchOptions o = options;
    const ProximityScalingCase c = make_case(size);
    if (c.mesh.triangles.empty()) throw std::runtime_error("the mesh of size " + std::to_string(size) + " has no triangles");
    const double n = static_cast<double>(c.mesh.triangles.size());
    o.check_every = std::max(options.check_every,
                             static_cast<int>(std::ceil(options.check_every * n / 330000.0)));
    o.deformation = c.deformation;
    if (!c.deformation_name.empty()) o.deformation_name = c.deformation_name;
    o.mesh_name = c.mesh_name;
    o.path_centre_near = centre;
    const nlohmann::json r = run_proximity_benchmark(c.mesh, o, progress);
    const auto& pc = r["workload"]["path_centre_m"];
    if (!centre) centre = Vec3(pc[0].get<double>(), pc[1].get<double>(), pc[2].get<double>());
    nlohmann::json row;
    row["triangles"] = r["triangles"];
    row["vertices"] = r["vertices"];
    row["check_every"] = o.check_every;
    row["mesh"] = o.mesh_name;
    for (auto it = r["methods"].begin(); it != r["methods"].end(); ++it) {
      const nlohmann::json& m = it.value();
      nlohmann::json k;
      for (const char* f : {"query_median_us", "query_p99_us", "update_ms", "memory_bytes", "bytes_per_triangle",
                            "max_error_m", "checked_queries", "wrong_queries", "build_ms"})
        if (m.contains(f)) k[f] = m[f];
      row["methods"][it.key()] = k;
      if (it.key() == "brute_force") continue;
      Series& s = series[it.key()];
      s.n.push_back(n);
      s.med.push_back(m["query_median_us"].get<double>());
      s.p99.push_back(m["query_p99_us"].get<double>());
      s.upd.push_back(m["update_ms"].get<double>());
    }
    if (r.contains("summary")) row["summary"] = r["summary"];
    row["d_min_reference_m"] = r["workload"]["d_min_reference_m"];
    row["path_centre_m"] = pc;
    rows.push_back(row);
  }
  nlohmann::json out;
  out["rows"] = rows;
  nlohmann::json fits = nlohmann::json::object();
  for (const auto& [name, s] : series)
    if (s.n.size() >= 2) fits[name] = scaling_fits(s.n, s.med, s.p99, s.upd);
  out["fits"] = fits;
  out["fits_note"] = "least squares: the query figures against ln(triangles) (per_doubling_us = slope * ln 2), the "
                     "update against triangles (slope in ns per triangle), and both as power laws c * triangles^exponent "
                     "(a line in ln-ln)";
  return out;
}

}  // namespace frdac::bench
