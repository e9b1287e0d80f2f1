#include "frdac/bench/registration_study.hpp"

#include <fmt/format.h>

#include <sstream>

#include "frdac/core/timer.hpp"
#include "frdac/core/transforms.hpp"
#include "frdac/experiment/statistics.hpp"
#include "frdac/nonrigid/bcpd.hpp"
#include "frdac/bench/phantom_study.hpp"

namespace frdac::bench {

using nonrigid::phantom_bcpp_config;
using nonrigid::register_bcpd_pp;

namespace {

using Say = std::function<void(const std::string&)>;

nlohmann::json describe(const std::vector<double>& v) {
  const auto d = experiment::describe(v);
  return {{"n", d.n}, {"mean", d.mean}, {"sd", d.sd}, {"min", d.min}, {"max", d.max}, {"median", d.median}};
}

/// The true deformed vertices `dv` in a scenario's camera frame.
std::vector<Vec3> gt_of(const std::vector<Vec3>& dv, const Scenario& sc) {
  std::vector<Vec3> gt(dv.size());
  for (std::size_t i = 0; i < dv.size(); ++i) gt[i] = sc.T_camera_world * dv[i];
  return gt;
}

/// 1. The paper's Sec. II-A table: affine (ours) vs non-rigid (BCPD++) error at inspiration and
/// expiration, at 8,000 and 2,000 points.
nlohmann::json affine_vs_nonrigid(const RegistrationStudyConfig& o, const StudyModels& m, const BcppConfig& bc,
                                  const Say& say) {
  const std::size_t V = m.rest.vertices.size();
  nlohmann::json table = nlohmann::json::array();
  for (const bool insp : {true, false}) {
    const std::vector<Vec3>& dv = insp ? m.inspiration : m.expiration;
    const std::vector<Vec3>& dn = insp ? m.inspiration_normals : m.expiration_normals;
    for (const std::size_t n : {std::size_t{8000}, std::size_t{2000}}) {
      std::vector<double> e_aff, e_sim, e_nr, t_aff, t_nr;
      std::size_t failures = 0;
      for (int k = 0; k < o.table_seeds; ++k) {
        const std::uint64_t seed = o.seed + static_cast<std::uint64_t>(k);
        const Scenario sc = make_scenario(V, n, n, seed);
        const PointCloud model = make_cloud(m.rest.vertices, m.rest_normals, sc.model_idx, Affine3::Identity());
        const PointCloud target = make_cloud(dv, dn, sc.target_idx, sc.T_camera_world);
        const std::vector<Vec3> gt = gt_of(dv, sc);
        const AffineRun ar = run_affine_pipeline(model, target);
        if (!ar.ok) {
          ++failures;
          say("  affine failed: " + ar.reason);
          continue;
        }
        e_aff.push_back(mean_vertex_error_mm(transform_points(ar.A, m.rest.vertices), gt));
        e_sim.push_back(mean_vertex_error_mm(transform_points(ar.S.affine(), m.rest.vertices), gt));
        t_aff.push_back(ar.online_ms);
        const BcpdResult r = register_bcpd_pp(model.points, target.points, bc, ar.A);
        if (!r.ok()) {
          ++failures;
          say("  bcpd++ failed: " + r.reason);
          continue;
        }
        e_nr.push_back(mean_vertex_error_mm(r.field.apply(m.rest.vertices), gt));
        t_nr.push_back(r.timings.total_ms);
      }
      nlohmann::json row;
      row["level"] = insp ? "inspiration" : "expiration";
      row["sizes"] = {n, n};
      row["affine_error_mm"] = describe(e_aff);
      row["similarity_error_mm"] = describe(e_sim);
      row["nonrigid_error_mm"] = describe(e_nr);
      row["affine_online_ms"] = describe(t_aff);
      row["nonrigid_ms"] = describe(t_nr);
      row["failures"] = failures;
      say("study registration: " + row["level"].get<std::string>() + " (" + std::to_string(n) +
                    "): affine " + std::to_string(experiment::mean(e_aff)) + " mm, non-rigid " +
                    std::to_string(experiment::mean(e_nr)) + " mm");
      table.push_back(row);
    }
  }
  return table;
}

/// 2. Fig. 2: FPFH_old (the first round's pairs reused) vs FPFH_new (features on every frame), with
/// a Welch test per size.
nlohmann::json fpfh_reuse(const RegistrationStudyConfig& o, const StudyModels& m, const Say& say) {
  const std::size_t V = m.rest.vertices.size();
  nlohmann::json reuse = nlohmann::json::array();
  for (const std::size_t n : o.sizes) {
    std::vector<double> e_old, e_new, t_old, t_new, f_new;
    std::size_t failures = 0;
    for (int k = 0; k < o.seeds; ++k) {
      const std::uint64_t seed = o.seed + 1000 + static_cast<std::uint64_t>(k);
      const Scenario sc = make_scenario(V, n, n, seed);
      const PointCloud model = make_cloud(m.rest.vertices, m.rest_normals, sc.model_idx, Affine3::Identity());
      const PointCloud t_in = make_cloud(m.inspiration, m.inspiration_normals, sc.target_idx, sc.T_camera_world);
      const PointCloud t_ex = make_cloud(m.expiration, m.expiration_normals, sc.target_idx, sc.T_camera_world);
      const std::vector<Vec3> gt = gt_of(m.expiration, sc);
      const AffineRun first = run_affine_pipeline(model, t_in);  // rest -> inspiration: the pairs
      if (first.pairs.size() < 3) {
        ++failures;
        continue;
      }
      const AffineRun old_r = run_affine_pipeline(model, t_ex, &first.pairs);
      const AffineRun new_r = run_affine_pipeline(model, t_ex);
      if (!old_r.ok || !new_r.ok) {
        ++failures;
        say("  reuse failed at " + std::to_string(n) + ": " + old_r.reason + " | " + new_r.reason);
        continue;
      }
      e_old.push_back(mean_vertex_error_mm(transform_points(old_r.A, m.rest.vertices), gt));
      e_new.push_back(mean_vertex_error_mm(transform_points(new_r.A, m.rest.vertices), gt));
      t_old.push_back(old_r.online_ms);
      t_new.push_back(new_r.online_ms);
      f_new.push_back(new_r.target_features_ms);
    }
    const auto tt = experiment::welch_t_test(e_old, e_new);
    nlohmann::json row;
    row["size"] = n;
    row["fpfh_old_error_mm"] = describe(e_old);
    row["fpfh_new_error_mm"] = describe(e_new);
    row["fpfh_old_errors_mm"] = e_old;
    row["fpfh_new_errors_mm"] = e_new;
    row["fpfh_old_ms"] = describe(t_old);
    row["fpfh_new_ms"] = describe(t_new);
    row["fpfh_new_target_features_ms"] = describe(f_new);
    row["welch_t"] = tt.t;
    row["welch_df"] = tt.df;
    row["welch_p"] = tt.p;
    row["t_test_status"] = tt.status == experiment::TestStatus::Ok ? "ok" : "not_ok";
    row["significant_0_05"] = tt.status == experiment::TestStatus::Ok && tt.p < 0.05;
    row["failures"] = failures;
    say("study registration: reuse n=" + std::to_string(n) + ": old " +
                  std::to_string(experiment::mean(e_old)) + " mm, new " + std::to_string(experiment::mean(e_new)) +
                  " mm, p = " + std::to_string(tt.p));
    reuse.push_back(row);
  }

  return reuse;
}

}  // namespace

nlohmann::json run_registration_study(const RegistrationStudyConfig& o, const Progress& progress) {
  const Say say = [&](const std::string& line) {
    if (progress) progress(line);
  };
  Stopwatch total;
  say("study registration: phantom (" + std::to_string(o.triangles) + " triangles)");
  const StudyModels m = make_study_models(o.triangles);
  const std::size_t V = m.rest.vertices.size();
  const BcppConfig bc = phantom_bcpp_config();

  const nlohmann::json table = affine_vs_nonrigid(o, m, bc, say);
  nlohmann::json paper_table = nlohmann::json::array(
      {{{"level", "expiration"}, {"teaser_8000_mm", 2.52}, {"bcpdpp_2000_mm", 2.55}},
       {{"level", "inspiration"}, {"teaser_8000_mm", 2.40}, {"bcpdpp_2000_mm", 2.34}}});

  const nlohmann::json reuse = fpfh_reuse(o, m, say);

  nlohmann::json j;
  j["study"] = "registration";
  j["config"] = {{"seed", o.seed},
                 {"seeds", o.seeds},
                 {"table_seeds", o.table_seeds},
                 {"phantom_vertices", V},
                 {"phantom_triangles", m.rest.triangles.size()},
                 {"nonrigid", {{"method", "BCPD++ warm-started from the affine pipeline"},
                               {"source_samples", bc.source_samples},
                               {"target_samples", bc.target_samples},
                               {"beta", bc.bcpd.beta},
                               {"lambda", bc.bcpd.lambda},
                               {"gamma", bc.bcpd.gamma},
                               {"omega", bc.bcpd.omega}}},
                 {"affine", "FPFH (normals 0.02 m, features 0.06 m) + mutual matching + TEASER-style robust "
                            "solve + guarded affine ICP"},
                 {"error", "(1/N) sum |P_gt - P_reg| over all phantom vertices [mm]"}};
  j["affine_vs_nonrigid"] = table;
  j["paper_affine_vs_nonrigid"] = paper_table;
  j["fpfh_reuse"] = reuse;
  j["total_s"] = total.elapsed_s();

  return j;
}

std::string registration_table_markdown(const nlohmann::json& study) {
  const nlohmann::json& table = study["affine_vs_nonrigid"];
  std::ostringstream f;
  auto cell = [](const nlohmann::json& d) {
    return d.value("n", 0) > 0 ? fmt::format("{:.2f} ± {:.2f}", d["mean"].get<double>(), d["sd"].get<double>())
                               : std::string("n/a");
  };
  f << "# Affine vs non-rigid registration error (mean vertex error over all phantom vertices, mm)\n\n"
    << "Seeds per row: " << study["config"]["table_seeds"].get<int>() << " (mean ± SD). Paper (Sec. II-A): TEASER++ at 8,000 points "
    << "2.52 / 2.40 mm, BCPD++ at 2,000 points 2.55 / 2.34 mm (expiration / inspiration).\n\n"
    << "| level | points (model, camera) | similarity | affine (ours) | non-rigid (BCPD++) | affine ms | non-rigid ms | failures |\n"
    << "|---|---|---|---|---|---|---|---|\n";
  for (const auto& row : table)
    f << "| " << row["level"].get<std::string>() << " | " << row["sizes"][0].get<std::size_t>() << ", "
      << row["sizes"][1].get<std::size_t>() << " | " << cell(row["similarity_error_mm"]) << " | "
      << cell(row["affine_error_mm"]) << " | " << cell(row["nonrigid_error_mm"]) << " | "
      << cell(row["affine_online_ms"]) << " | " << cell(row["nonrigid_ms"]) << " | "
      << row["failures"].get<std::size_t>() << " |\n";
  return f.str();
}


}  // namespace frdac::bench
