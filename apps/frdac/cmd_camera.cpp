/// `frdac camera`: one simulated depth frame of the (deformed) phantom with the instrument at the
/// PSM home pose, in the camera optical frame (docs/sim.md, "Depth camera"). Writes the cloud
/// (PLY/PCD, metres) and prints JSON on stdout.
#include <cmath>
#include <memory>

#include "command.hpp"
#include "frdac/core/io.hpp"
#include "frdac/core/timer.hpp"
#include "frdac/phantom/deformation.hpp"
#include "frdac/phantom/phantom.hpp"
#include "frdac/sim/depth_camera.hpp"
#include "frdac/sim/scene.hpp"
#include "frdac/study/world.hpp"

namespace {

struct Options {
  std::uint64_t seed = 1;
  double time = 0.0;
  std::string level = "static";
  int width = 640, height = 400;
  std::size_t triangles = 122806;
  bool no_tool = false;
  bool keep_tool = false;
  bool no_shadow = false;
  double noise_scale = 1.0;
  std::string out;
};

void add(frdac::cli::Parents& p) {
  auto* c = p.root.add_subcommand("camera", "Render one simulated depth-camera frame of the phantom");
  auto o = std::make_shared<Options>();
  c->add_option("--seed", o->seed, "noise seed (frame k uses derive_seed(seed, k))")->check(frdac::cli::seed_range());
  c->add_option("--time", o->time, "capture time [s] (selects the deformation phase and the frame index)")->check(frdac::cli::in_range<double>(0.0, 10000000.0));
  c->add_option("--level", o->level, "deformation level: static|slow|fast|super-fast|mixed|inspiration|expiration");
  c->add_option("--width", o->width, "render width [px] (sensor 1280; experiment default 640)")->check(frdac::cli::in_range<int>(16, 8192));
  c->add_option("--height", o->height, "render height [px] (sensor 800; experiment default 400)")->check(frdac::cli::in_range<int>(16, 8192));
  c->add_option("--triangles", o->triangles, "phantom triangle count (paper: 122806)")->check(frdac::cli::in_range<std::size_t>(1000, frdac::cli::kMaxTriangles));
  c->add_option("--noise-scale", o->noise_scale, "multiplies the camera noise terms (0 = exact depths)")->check(frdac::cli::in_range<double>(0.0, 100.0));
  c->add_flag("--no-tool", o->no_tool, "leave the instrument out of the scene");
  c->add_flag("--keep-tool-points", o->keep_tool, "keep points on the instrument (default: dropped)");
  c->add_flag("--no-shadow", o->no_shadow, "disable the projector shadow");
  c->add_option("--out", o->out, "output cloud (.ply or .pcd), camera frame, metres")->required();
  c->callback([o] {
    using namespace frdac;
    using namespace frdac::sim;
    if (!std::isfinite(o->time) || o->time < 0.0) {
      frdac::cli::progress("camera: --time must be a finite time >= 0 [s]");
      throw CLI::RuntimeError(1);
    }
    const SceneConfig scene = SceneConfig::default_scene();
    CameraConfig cfg;
    cfg.width = o->width;
    cfg.height = o->height;
    cfg.seed = o->seed;
    cfg.keep_tool_points = o->keep_tool;
    cfg.projector_shadow = !o->no_shadow;
    cfg.scale_noise(o->noise_scale);
    if (const std::string why = cfg.validate(); !why.empty()) {
      frdac::cli::progress("camera: " + why);
      throw CLI::RuntimeError(1);
    }
    phantom::DeformationConfig dc;
    try {
      dc.level = phantom::parse_level(o->level);
    } catch (const std::exception& e) {
      frdac::cli::progress(std::string("camera: ") + e.what());
      throw CLI::RuntimeError(1);
    }
    frdac::cli::progress("camera: generating the phantom (" + std::to_string(o->triangles) + " triangles)");
    Stopwatch gen;
    phantom::PhantomConfig pc;
    pc.triangles = o->triangles;
    TriangleMesh rest;
    try {
      rest = phantom::generate_phantom(pc);
    } catch (const std::exception& e) {
      frdac::cli::progress(std::string("camera: ") + e.what());
      throw CLI::RuntimeError(1);
    }
    const double gen_ms = gen.elapsed_ms();
    study::SimulatedTissue tissue;
    try {
      tissue = study::make_simulated_tissue(rest, dc, cfg, scene.T_world_camera);
    } catch (const std::exception& e) {
      frdac::cli::progress(std::string("frdac camera: ") + e.what());
      throw CLI::RuntimeError(1);
    }
    const phantom::Deformation& deformation = *tissue.deform;
    DepthCamera& cam = *tissue.camera;
    const auto frame_index = static_cast<std::uint64_t>(std::max(0.0, std::floor(o->time / 0.1 + 1e-9)));
    (void)cam.capture(o->time, frame_index);   // warm-up: first BVH build (not part of the frame cost)
    if (!o->no_tool) cam.set_tool(ToolPose{scene.rcm_world(), scene.home_tip_world});
    const auto vertices = deformation.vertices_at(o->time);
    Stopwatch sw;
    if (!cam.update_tissue(vertices)) {  // never a silent rest frame
      frdac::cli::progress("camera: the deformed tissue could not be set (non-finite vertices?)");
      throw CLI::RuntimeError(1);
    }
    CameraFrame frame;
    cam.capture(o->time, frame_index, frame);
    const double ms = sw.elapsed_ms();
    try {
      write_cloud(o->out, frame.cloud);
    } catch (const std::exception& e) {
      frdac::cli::progress(std::string("camera: ") + e.what());
      throw CLI::RuntimeError(1);
    }
    nlohmann::json j;
    j["status"] = to_string(frame.status);
    j["points"] = frame.cloud.size();
    j["dropout_ratio"] = frame.dropout_ratio();
    j["ms"] = ms;
    j["width"] = cfg.width;
    j["height"] = cfg.height;
    j["time"] = o->time;
    j["frame_index"] = frame_index;
    j["level"] = phantom::level_name(deformation.level_at(o->time));
    j["seed"] = o->seed;
    j["triangles"] = rest.num_triangles();
    j["rays"] = frame.rays;
    j["hits"] = frame.hits;
    j["tool_hits"] = frame.tool_hits;
    j["dropped"] = {{"range", frame.dropped_range}, {"grazing", frame.dropped_grazing}, {"random", frame.dropped_random},
                    {"shadow", frame.dropped_shadow}, {"flying", frame.dropped_flying}};
    j["blended_flying"] = frame.blended_flying;
    j["outliers"] = frame.outliers;
    j["frame"] = "camera optical (z forward, x right, y down), metres";
    j["phantom_ms"] = gen_ms;
    j["out"] = o->out;
    frdac::cli::print_json(j);
    if (frame.status != CaptureStatus::Ok) {
      frdac::cli::progress("camera: the frame has no points (" + std::string(to_string(frame.status)) + ")");
      throw CLI::RuntimeError(1);
    }
  });
}

}  // namespace
FRDAC_REGISTER_COMMAND(add);
