// `frdac track` reproduces the study's tracker (study::mapping::model_cloud / tracker_config, frames
// downsampled to registration.n_m) on frames written by `frdac camera`: the transforms it writes
// equal the in-process tracker's on the same files to 1e-9. Also its failure modes.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "frdac/core/downsample.hpp"
#include "frdac/core/io.hpp"
#include "frdac/core/process.hpp"
#include "frdac/experiment/config.hpp"
#include "frdac/study/config_mapping.hpp"
#include "frdac_test/temp_dir.hpp"

namespace {

namespace fs = std::filesystem;
using namespace frdac;

std::string frame_name(std::size_t k) {  // (not "f" + to_string: GCC 12 -Wrestrict false positive)
  std::string n = "f";
  n += std::to_string(k);
  n += ".ply";
  return n;
}

int frdac_cli(const std::vector<std::string>& args, const fs::path& log) {
  std::vector<std::string> argv{FRDAC_CLI};
  argv.insert(argv.end(), args.begin(), args.end());
  return run_process(argv, log.string());
}

TEST(TrackCli, ReproducesTheStudyTrackerOnFramesWrittenByFrdacCamera) {
  const fs::path root = frdac::test::fresh_temp_dir("track_cli");
  const fs::path model = root / "phantom.ply", frames = root / "frames", out = root / "out";
  fs::create_directories(frames);
  ASSERT_EQ(frdac_cli({"phantom", "--triangles", "23996", "--out", model.string()}, root / "phantom.log"), 0);
  const std::vector<std::string> times{"0.0", "0.1", "0.2", "0.3", "0.4"};
  for (std::size_t k = 0; k < times.size(); ++k)
    ASSERT_EQ(frdac_cli({"camera", "--triangles", "23996", "--level", "fast", "--time", times[k], "--seed", "3", "--out",
                         (frames / frame_name(k)).string()},
                        root / "camera.log"),
              0);
  ASSERT_EQ(frdac_cli({"track", "--model", model.string(), "--clouds", frames.string(), "--out", out.string()},
                      root / "track.log"),
            0);
  std::ifstream in(out / "track.json");
  const nlohmann::json j = nlohmann::json::parse(in);
  ASSERT_EQ(j["frames"].get<std::size_t>(), times.size());
  ASSERT_TRUE(fs::exists(out / "frames.csv"));

  // In-process: the study's construction on the same files.
  const experiment::StudyConfig cfg = experiment::default_study_config();
  const TriangleMesh mesh = read_mesh(model.string());
  registration::RegistrationTracker tracker(study::mapping::model_cloud(cfg, mesh), study::mapping::tracker_config(cfg));
  std::size_t tracked = 0;
  for (std::size_t k = 0; k < times.size(); ++k) {
    const PointCloud cloud = read_cloud((frames / frame_name(k)).string());
    const registration::TrackingResult r =
        tracker.update(downsample_uniform(cloud, static_cast<std::size_t>(cfg.registration.n_m)));
    const nlohmann::json& f = j["per_frame"][k];
    EXPECT_EQ(f["status"].get<std::string>(), registration::to_string(r.status)) << "frame " << k;
    EXPECT_EQ(f["inliers"].get<std::size_t>(), r.inliers);
    const Mat4 T = r.T_camera_model.matrix();
    for (int a = 0; a < 4; ++a)
      for (int b = 0; b < 4; ++b) EXPECT_NEAR(f["T_camera_model"][a][b].get<double>(), T(a, b), 1e-9) << k;
    tracked += r.status == registration::TrackStatus::Tracked ? 1 : 0;
  }
  EXPECT_EQ(j["per_frame"][0]["status"], "initialized");
  EXPECT_GE(tracked, 3u);  // the correspondences are reused, not re-solved every frame
}

TEST(TrackCli, BadInputsExitNonZeroWithAMessage) {
  const fs::path root = frdac::test::fresh_temp_dir("track_cli_bad");
  const fs::path log = root / "log.txt";
  auto message = [&] {
    std::ifstream in(log);
    return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  };
  EXPECT_EQ(frdac_cli({"track", "--model", (root / "missing.ply").string(), "--clouds", root.string(), "--out",
                       (root / "o").string()},
                      log),
            1);
  EXPECT_NE(message().find("missing.ply"), std::string::npos) << message();
  ASSERT_EQ(frdac_cli({"phantom", "--triangles", "2000", "--out", (root / "m.ply").string()}, log), 0);
  fs::create_directories(root / "empty");
  EXPECT_EQ(frdac_cli({"track", "--model", (root / "m.ply").string(), "--clouds", (root / "empty").string(), "--out",
                       (root / "o").string()},
                      log),
            1);
  EXPECT_NE(message().find("no .ply/.pcd frames"), std::string::npos) << message();
  // A garbage frame: the run goes on, the frame is listed as failed, the exit is 1.
  fs::create_directories(root / "bad");
  std::ofstream(root / "bad" / "f0.ply") << "ply\nformat ascii 1.0\nelement vertex 2\n";
  EXPECT_EQ(frdac_cli({"track", "--model", (root / "m.ply").string(), "--clouds", (root / "bad").string(), "--out",
                       (root / "o").string()},
                      log),
            1);
  std::ifstream in(root / "o" / "track.json");
  const nlohmann::json j = nlohmann::json::parse(in);
  EXPECT_EQ(j["failed"], 1);
  EXPECT_NE(j["per_frame"][0]["reason"].get<std::string>().find("unreadable frame"), std::string::npos);
}

}  // namespace
