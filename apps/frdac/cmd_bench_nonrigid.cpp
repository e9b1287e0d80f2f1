/// `frdac bench nonrigid --json [--seed S] [--repeats K]`
///
/// Non-rigid registration benchmark on the phantom's static inspiration and expiration states
/// (12,000-vertex phantom, 23,996 triangles; see bench/phantom_study.hpp) at the registration
/// sizes (2,000, 2,000) and (8,000, 8,000): our affine pipeline (FPFH + TEASER-style + affine ICP)
/// gives the warm start, then BCPD++ (bcpd.hpp). Reported per case: the BCPD++ time (median over
/// `repeats` runs; wall and thread-CPU, single-threaded), the paper's mean vertex error of BCPD++
/// and of the affine result it started from. The affine pipeline's own time is reported apart.
#include <time.h>

#include <algorithm>
#include <memory>

#include "command.hpp"
#include "frdac/core/stats.hpp"
#include "frdac/core/simd.hpp"
#include "frdac/nonrigid/bcpd.hpp"
#include "frdac/bench/phantom_study.hpp"

namespace {

using namespace frdac;
using namespace frdac::nonrigid;
using namespace frdac::bench;

struct Options {
  std::uint64_t seed = 1;
  int repeats = 5;
  std::size_t triangles = 23996;
  bool json = false;
};

double thread_cpu_ms() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return 1e3 * static_cast<double>(ts.tv_sec) + 1e-6 * static_cast<double>(ts.tv_nsec);
}


void run(const Options& o) {
  cli::progress("bench nonrigid: phantom (" + std::to_string(o.triangles) + " triangles)");
  const StudyModels m = make_study_models(o.triangles);
  const std::size_t V = m.rest.vertices.size();
  const BcppConfig bc = phantom_bcpp_config();
  nlohmann::json cases = nlohmann::json::array();
  for (const std::size_t n : {std::size_t{2000}, std::size_t{8000}}) {
    for (const bool insp : {true, false}) {
      const std::vector<Vec3>& dv = insp ? m.inspiration : m.expiration;
      const std::vector<Vec3>& dn = insp ? m.inspiration_normals : m.expiration_normals;
      const Scenario sc = make_scenario(V, n, n, o.seed);
      const PointCloud model = make_cloud(m.rest.vertices, m.rest_normals, sc.model_idx, Affine3::Identity());
      const PointCloud target = make_cloud(dv, dn, sc.target_idx, sc.T_camera_world);
      std::vector<Vec3> gt(V);
      for (std::size_t i = 0; i < V; ++i) gt[i] = sc.T_camera_world * dv[i];
      const AffineRun ar = run_affine_pipeline(model, target);
      nlohmann::json c;
      c["sizes"] = {n, n};
      c["level"] = insp ? "inspiration" : "expiration";
      if (!ar.ok) {
        c["status"] = "affine_failed";
        c["reason"] = ar.reason;
        cases.push_back(c);
        continue;
      }
      const std::vector<Vec3> p_aff = transform_points(ar.A, m.rest.vertices);
      const double e_aff = mean_vertex_error_mm(p_aff, gt);
      std::vector<double> wall, cpu;
      BcpdResult r;
      for (int k = 0; k < std::max(1, o.repeats); ++k) {
        const double c0 = thread_cpu_ms();
        r = register_bcpd_pp(model.points, target.points, bc, ar.A);
        cpu.push_back(thread_cpu_ms() - c0);
        wall.push_back(r.timings.total_ms);
      }
      const std::vector<Vec3> p_nr = r.field.apply(m.rest.vertices);
      const double e_nr = mean_vertex_error_mm(p_nr, gt);
      c["status"] = to_string(r.status);
      if (!r.reason.empty()) c["reason"] = r.reason;
      c["time_ms"] = median(wall);
      c["thread_cpu_ms"] = median(cpu);
      c["mean_vertex_error_mm"] = e_nr;
      c["affine_error_mm"] = e_aff;
      c["similarity_error_mm"] = mean_vertex_error_mm(transform_points(ar.S.affine(), m.rest.vertices), gt);
      c["affine_applied"] = ar.affine_applied;
      c["affine_pipeline_ms"] = ar.online_ms;
      c["iterations"] = r.iterations;
      c["registered_points"] = {r.source_used, r.target_used};
      c["stages_ms"] = {{"prepare", r.timings.prepare_ms},
                        {"kernel", r.timings.kernel_ms},
                        {"iterate", r.timings.iterate_ms},
                        {"interpolate", r.timings.interpolate_ms}};
      cli::progress("bench nonrigid: (" + std::to_string(n) + ", " + std::to_string(n) + ") " + c["level"].get<std::string>() +
                    ": bcpd++ " + std::to_string(e_nr) + " mm in " + std::to_string(median(wall)) + " ms (cpu " +
                    std::to_string(median(cpu)) + "), affine " + std::to_string(e_aff) + " mm");
      cases.push_back(c);
    }
  }
  nlohmann::json j;
  j["machine"] = cli::machine_description() + "; single-threaded";
  j["simd"] = simd::to_string(simd::active());  // the kernel path in use (core/simd.hpp)
  j["bench"] = "nonrigid";
  j["config"] = {{"seed", o.seed},
                 {"repeats", o.repeats},
                 {"phantom_vertices", V},
                 {"phantom_triangles", m.rest.triangles.size()},
                 {"source_samples", bc.source_samples},
                 {"target_samples", bc.target_samples},
                 {"beta", bc.bcpd.beta},
                 {"lambda", bc.bcpd.lambda},
                 {"gamma", bc.bcpd.gamma},
                 {"omega", bc.bcpd.omega},
                 {"nystrom_samples", bc.bcpd.nystrom_samples},
                 {"rank", bc.bcpd.rank},
                 {"method", "BCPD++ (farthest-point downsampling, Nystrom G, KD-tree P near convergence, GP "
                            "interpolation) warm-started from our affine pipeline"}};
  j["cases"] = cases;
  cli::print_json(j);
}

void add(cli::Parents& p) {
  auto* c = p.bench.add_subcommand("nonrigid", "BCPD++ non-rigid registration vs our affine pipeline on the phantom");
  auto o = std::make_shared<Options>();
  c->add_flag("--json", o->json, "print one JSON object (always on; accepted for uniformity)");
  c->add_option("--seed", o->seed, "seed of the vertex subsets and the rigid motion")->check(frdac::cli::seed_range());
  c->add_option("--repeats", o->repeats, "timed BCPD++ runs per case (median)")->check(frdac::cli::in_range<int>(1, 100));
  c->add_option("--triangles", o->triangles, "phantom triangle count (even)")->check(frdac::cli::in_range<std::size_t>(1000, frdac::cli::kMaxTriangles));
  c->callback([o] { run(*o); });  // main() reports any exception and exits 1
}

}  // namespace

FRDAC_REGISTER_COMMAND(add);
