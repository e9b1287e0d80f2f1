/// `frdac track`: follows a recorded sequence of clouds with the study's tracker, exactly as the
/// pipeline does (FPFH once on the model, then the correspondences reused frame by frame, features
/// re-extracted when the reuse degrades): the model cloud is study::mapping::model_cloud of the mesh,
/// each frame is downsampled to registration.n_m (downsample_uniform) and given to the tracker of
/// study::mapping::tracker_config. Writes <out>/frames.csv and <out>/track.json atomically, prints
/// the summary JSON, one progress line per frame on stderr. Exit 1 when a frame failed (the
/// outputs are still written: the failed frames are in them).
#include <algorithm>
#include <filesystem>
#include <glob.h>
#include <memory>

#include "command.hpp"
#include "frdac/core/downsample.hpp"
#include "frdac/core/io.hpp"
#include "frdac/core/mesh_ops.hpp"
#include "frdac/experiment/config.hpp"
#include "frdac/study/config_mapping.hpp"

namespace {

namespace fs = std::filesystem;

struct Options {
  std::string model, clouds, units = "m", out, config;
};

bool is_cloud_file(const fs::path& p) {
  std::string ext = p.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return ext == ".ply" || ext == ".pcd";
}

/// The frames: every .ply/.pcd file of a directory, or the files a glob pattern matches (no shell:
/// POSIX glob), in name order.
std::vector<std::string> frame_files(const std::string& spec) {
  std::vector<std::string> files;
  std::error_code ec;
  if (fs::is_directory(spec, ec)) {
    for (const auto& e : fs::directory_iterator(spec, ec))
      if (e.is_regular_file() && is_cloud_file(e.path())) files.push_back(e.path().string());
    if (ec) throw std::runtime_error("cannot list " + spec + ": " + ec.message());
  } else {
    glob_t g{};
    const int rc = glob(spec.c_str(), GLOB_NOSORT, nullptr, &g);
    if (rc == 0)
      for (std::size_t i = 0; i < g.gl_pathc; ++i) files.emplace_back(g.gl_pathv[i]);
    globfree(&g);
    if (rc != 0 && rc != GLOB_NOMATCH) throw std::runtime_error("cannot expand the pattern " + spec);
  }
  std::sort(files.begin(), files.end());
  return files;
}

/// A CSV field in double quotes (a quote doubled), so any file name stays one field.
std::string csv_quoted(const std::string& v) {
  std::string q = "\"";
  for (char ch : v) q += ch == '"' ? std::string("\"\"") : std::string(1, ch);
  return q + "\"";
}

std::string matrix_row_major(const frdac::Mat4& M) {
  std::string s;
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j) {
      if (!s.empty()) s += ',';
      s += fmt::format("{:.17g}", M(i, j));
    }
  return s;
}

/// One frames.csv row.
std::string frame_csv_row(std::size_t k, const std::string& file, const std::string& status,
                          const frdac::registration::TrackingResult& r, std::size_t points) {
  namespace registration = frdac::registration;
  return fmt::format("{},{},{},{},{},{},{:.17g},{:.17g},{:.17g},{},{},{},{:.6f},\"{}\"\n", k,
                     csv_quoted(fs::path(file).filename().string()), status, registration::to_string(r.detail),
                     r.correspondences, r.inliers, r.inlier_ratio, r.coverage, r.icp_rms, r.affine_applied ? 1 : 0,
                     r.holding_last_good ? 1 : 0, points, r.frame_ms, matrix_row_major(r.T_camera_model.matrix()));
}

/// One track.json per_frame entry.
nlohmann::json frame_json(std::size_t k, const std::string& file, const std::string& status,
                          const frdac::registration::TrackingResult& r, std::size_t points) {
  const frdac::Mat4 T = r.T_camera_model.matrix();
  nlohmann::json Tj = nlohmann::json::array();
  for (int i = 0; i < 4; ++i) Tj.push_back({T(i, 0), T(i, 1), T(i, 2), T(i, 3)});
  return {{"frame", k},
          {"file", file},
          {"status", status},
          {"detail", frdac::registration::to_string(r.detail)},
          {"reason", r.reason},
          {"T_camera_model", Tj},
          {"scale", r.S_camera_model.s},
          {"correspondences", r.correspondences},
          {"inliers", r.inliers},
          {"inlier_ratio", r.inlier_ratio},
          {"coverage", r.coverage},
          {"icp_rms_m", r.icp_rms},
          {"affine_applied", r.affine_applied},
          {"holding_last_good", r.holding_last_good},
          {"points", points},
          {"frame_ms", r.frame_ms}};
}

/// `frdac track`: FPFH once, then correspondence reuse frame by frame, as the pipeline does.
void run(const Options& o) {
  using namespace frdac;
  auto fail = [](const std::string& why) {
    cli::progress("track: " + why);
    throw CLI::RuntimeError(1);
  };
  experiment::StudyConfig cfg = experiment::default_study_config();
  std::vector<std::string> files;
  TriangleMesh mesh;
  LengthUnit unit{};
  try {
    if (!o.config.empty()) cfg = experiment::load_study_config(o.config);
    if (const std::string why = experiment::validate(cfg); !why.empty()) fail(why);
    unit = parse_length_unit(o.units);
    mesh = read_mesh(o.model, unit);
    files = frame_files(o.clouds);
  } catch (const CLI::RuntimeError&) {
    throw;
  } catch (const std::exception& e) {
    fail(e.what());
  }
  if (const std::string why = validate(mesh); !why.empty()) fail(o.model + ": " + why);
  if (files.empty()) fail("no .ply/.pcd frames in " + o.clouds);
  std::error_code ec;
  fs::create_directories(o.out, ec);
  if (ec) fail("cannot create " + o.out + ": " + ec.message());

  const PointCloud model = study::mapping::model_cloud(cfg, mesh);
  const auto n_m = static_cast<std::size_t>(cfg.registration.n_m);
  registration::RegistrationTracker tracker(model, study::mapping::tracker_config(cfg));
  if (!tracker.model_reason().empty()) fail("model unusable: " + tracker.model_reason());
  cli::progress(fmt::format("track: model {} points ({} features, {:.0f} ms), {} frames", model.size(),
                            tracker.num_model_features(), tracker.model_features_ms(), files.size()));

  std::string csv =
      "frame,file,status,detail,correspondences,inliers,inlier_ratio,coverage,icp_rms_m,affine_applied,"
      "holding_last_good,points,frame_ms,T_camera_model_row_major\n";
  nlohmann::json frames = nlohmann::json::array();
  std::size_t failed = 0, reextracted = 0;
  double total_ms = 0.0;
  for (std::size_t k = 0; k < files.size(); ++k) {
    PointCloud cloud;
    std::string read_error;
    try {
      cloud = read_cloud(files[k], unit);
    } catch (const std::exception& e) {
      read_error = e.what();
    }
    registration::TrackingResult r;
    if (read_error.empty()) {
      r = tracker.update(downsample_uniform(cloud, n_m));
    } else {
      r.reason = "unreadable frame: " + read_error;
      r.T_camera_model = tracker.T_camera_model();
      r.holding_last_good = tracker.has_model();
    }
    const bool ok = read_error.empty() && r.status != registration::TrackStatus::Failed;
    failed += ok ? 0 : 1;
    reextracted += r.status == registration::TrackStatus::ReExtracted ? 1 : 0;
    total_ms += r.frame_ms;
    const std::string status = read_error.empty() ? registration::to_string(r.status) : "failed";
    csv += frame_csv_row(k, files[k], status, r, cloud.size());
    frames.push_back(frame_json(k, files[k], status, r, cloud.size()));
    cli::progress(fmt::format("track: [{}/{}] {} {}: {} inliers of {}, icp rms {:.2f} mm, {:.1f} ms{}", k + 1,
                              files.size(), fs::path(files[k]).filename().string(), status, r.inliers,
                              r.correspondences, r.icp_rms * 1e3, r.frame_ms,
                              r.reason.empty() ? "" : " (" + r.reason + ")"));
  }
  nlohmann::json j;
  j["model"] = o.model;
  j["clouds"] = o.clouds;
  j["units"] = o.units;
  j["model_points"] = model.size();
  j["model_features"] = tracker.num_model_features();
  j["model_features_ms"] = tracker.model_features_ms();
  j["camera_points"] = n_m;
  j["frames"] = files.size();
  j["failed"] = failed;
  j["re_extractions"] = reextracted;
  j["frame_ms_mean"] = total_ms / static_cast<double>(files.size());
  j["out"] = o.out;
  nlohmann::json full = j;
  full["per_frame"] = frames;
  try {
    write_file_atomic((fs::path(o.out) / "frames.csv").string(), csv);
    write_file_atomic((fs::path(o.out) / "track.json").string(), full.dump(2) + "\n");
  } catch (const std::exception& e) {
    fail(e.what());
  }
  cli::print_json(j);
  if (failed > 0) fail(fmt::format("{} of {} frames failed (listed in track.json)", failed, files.size()));
}

void add(frdac::cli::Parents& p) {
  auto* c = p.root.add_subcommand("track", "Track a mesh through a recorded sequence of clouds (the study's tracker)");
  auto o = std::make_shared<Options>();
  c->add_option("--model", o->model, "the tissue mesh (.ply/.stl/.obj) in the model frame")->required();
  c->add_option("--clouds", o->clouds, "a directory of .ply/.pcd frames or a glob pattern, tracked in name order")
      ->required();
  c->add_option("--units", o->units, "length unit of the files: m or mm");
  c->add_option("--config", o->config, "a study config whose registration settings to use (default: the study's)");
  c->add_option("--out", o->out, "output directory (frames.csv, track.json)")->required();
  c->callback([o] { run(*o); });
}

}  // namespace
FRDAC_REGISTER_COMMAND(add);
