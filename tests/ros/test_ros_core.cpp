// Start-up and safe defaults of the nodes' engine (C++20 side, no ROS): clear errors for bad
// parameters and files, a hold before the pipeline is started, and the mock arm's servo semantics.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "frdac/core/io.hpp"
#include "frdac/pipeline/error_bound.hpp"
#include "frdac/proximity/synthetic_meshes.hpp"
#include "frdac/ros/engine.hpp"
#include "frdac_test/temp_dir.hpp"

using namespace frdac;
using namespace frdac::ros1;

namespace {

std::string expect_error(const NodeSetupSpec& spec) {
  try {
    Constraint c(spec);
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  ADD_FAILURE() << "no error";
  return {};
}

struct Files {
  std::filesystem::path dir = frdac::test::fresh_temp_dir("ros_core");
  std::string mesh, reference;
  Files() {
    mesh = (dir / "sphere.ply").string();
    reference = (dir / "ref.csv").string();
    write_mesh(mesh, proximity::icosphere(3, 0.05));
    std::ofstream(reference) << "0,0,0.08\n0.01,0,0.08\n0.02,0,0.08\n";
  }
};

}  // namespace

TEST(RosCore, BadParametersAndFilesGiveClearErrors) {
  const Files f;
  // One field wrong at a time (strings are move-assigned: GCC 12 warns falsely on some literal assignments).
  auto with = [&](auto change) {
    NodeSetupSpec spec;
    spec.model_mesh = f.mesh;
    spec.reference = f.reference;
    change(spec);
    return expect_error(spec);
  };
  EXPECT_NE(with([](NodeSetupSpec& s) { s.scenario = std::string("nope"); }).find("scenario 'nope'"), std::string::npos);
  EXPECT_NE(with([](NodeSetupSpec& s) { s.method = std::string("magic"); }).find("method 'magic'"), std::string::npos);
  EXPECT_NE(with([&](NodeSetupSpec& s) { s.model_mesh = (f.dir / "missing.ply").string(); }).find("missing.ply"), std::string::npos);
  EXPECT_NE(with([&](NodeSetupSpec& s) { s.reference = (f.dir / "missing.csv").string(); }).find("missing.csv"), std::string::npos);
  EXPECT_NE(with([](NodeSetupSpec& s) { s.model_units = std::string("furlong"); }).find("model_units"), std::string::npos);
  EXPECT_NE(with([](NodeSetupSpec& s) { s.haptic_rate_hz = 5.0; }).find("rate_hz"), std::string::npos);
}

TEST(RosCore, HoldsUntilStartedAndWithoutAModel) {
  const Files f;
  NodeSetupSpec spec;
  spec.model_mesh = f.mesh;
  spec.reference = f.reference;
  Constraint c(spec);
  EXPECT_EQ(c.model_mesh().num_triangles(), 1280u);
  TickIn in;
  in.tip = in.setpoint = Vec3(0.0, 0.0, 0.1);
  in.rcm = Vec3(0.0, 0.0, 0.2);
  auto out = c.tick(in);  // not started: hold
  EXPECT_TRUE(out.stopped);
  EXPECT_TRUE((out.command - in.setpoint).isZero());
  EXPECT_TRUE(out.force.isZero());
  EXPECT_FALSE(c.on_cloud({Vec3(0, 0, 0.5)}, 0.0, 0.0).ok);
  c.start(Rigid3::Identity());
  c.reset(0.0);
  for (int k = 0; k < 1500; ++k) {  // no camera frame at all: never a move, stopped after 1 s
    in.t = 0.001 * k;
    out = c.tick(in);
    ASSERT_TRUE((out.command - in.setpoint).norm() < 1e-12) << k;
    ASSERT_TRUE(out.force.isZero());
  }
  EXPECT_TRUE(out.stopped);
  EXPECT_EQ(out.safety, "stopped");
  const auto bad = c.on_cloud({Vec3(std::nan(""), 0, 0)}, 1.5, 1.5);  // garbage: a status, not a crash
  EXPECT_FALSE(bad.ok);
  EXPECT_FALSE(bad.cause.empty());
}

// The calibration's fiducials reach the error bound: a flat parameter list is checked, and with
// fiducials the calibration term is the TRE at the tool instead of the 1 mm fallback.
TEST(RosCore, CalibrationFiducialsAreCheckedAndSetTheBoundsCalibrationTerm) {
  std::string err;
  EXPECT_FALSE(fiducials_from_list({0, 0, 0, 1, 1}, 0.001, &err));
  EXPECT_NE(err.find("multiple of 3"), std::string::npos) << err;
  EXPECT_FALSE(fiducials_from_list({0, 0, 0, 1, 0, 0, 0, 1, 0}, 0.001, &err));
  EXPECT_NE(err.find("fewer than 4"), std::string::npos) << err;
  const std::vector<double> four{0, 0, 0, 0.05, 0, 0, 0, 0.05, 0, 0, 0, 0.05};
  EXPECT_FALSE(fiducials_from_list(four, std::nan(""), &err));
  EXPECT_NE(err.find("residual"), std::string::npos) << err;
  auto nan_point = four;
  nan_point[4] = std::nan("");
  EXPECT_FALSE(fiducials_from_list(nan_point, 0.001, &err));
  EXPECT_NE(err.find("point 1"), std::string::npos) << err;
  const auto f = fiducials_from_list(four, 0.0005, &err);
  ASSERT_TRUE(f) << err;
  EXPECT_EQ(f->points_R.size(), 4u);

  // Through the engine: sim_camera's world (the study's phantom, camera and calibration), one frame.
  SimScene scene("", "dynamic-fast", 1);
  const CalibrationFiducials fid = scene.calibration_fiducials();
  ASSERT_GE(fid.points_R.size(), 4u);
  ASSERT_TRUE(std::isfinite(fid.fre_m));
  const Vec3 tip = scene.home_tip_psmbase();
  auto calibration_term = [&](const CalibrationFiducials& given) {
    Constraint c(NodeSetupSpec{});  // the study's defaults: procedural phantom, the scenario's reference
    c.start(scene.T_psmbase_camera_estimate(), given);
    c.reset(0.0);
    std::vector<Vec3> points;
    EXPECT_GT(scene.render(0, tip, points), 100u);
    const auto frame = c.on_cloud(points, scene.capture_time(0), scene.delivery_time(0));
    EXPECT_TRUE(frame.ok) << frame.cause << ": " << frame.reason;
    TickIn in;
    in.tip = in.setpoint = tip;
    in.rcm = tip + Vec3(0.0, 0.0, 0.1);
    in.t = scene.delivery_time(0) + 0.001;
    const TickOut out = c.tick(in);
    EXPECT_GT(out.error_bound_m, 0.0);
    return out.margin_calibration_m;
  };
  EXPECT_NEAR(calibration_term({}), 0.001 / std::sqrt(3.0), 1e-12) << "no fiducials: the 1 mm fallback";
  const pipeline::CalibrationTre tre(fid.points_R, fid.fre_m);
  ASSERT_TRUE(tre.available());
  EXPECT_NEAR(calibration_term(fid), tre.tre(tip, 0.001) / std::sqrt(3.0), 1e-12) << "the calibration's TRE at the tool";
}

TEST(RosCore, SimMasterFollowsTheTargetAndBooksThePortEnergy) {
  SimMaster mtm("", "teleop-dynamic-fast", 1);
  EXPECT_DOUBLE_EQ(mtm.dt(), 1e-3);
  const Vec3 target(0.02, 0.0, 0.0);
  for (int k = 0; k < 2000; ++k) mtm.step(k * 1e-3, target, Vec3::Zero());  // 2 s, no force
  EXPECT_LT((mtm.position() - target).norm(), 0.002) << "the operator reached the target after its delay";
  EXPECT_LE(mtm.port_max_prefix_energy(), 0.0);
  // A constant force is not a passive element: the hand yields by F / K and the meter books the
  // force's work on the hand (F . dx > 0, less the device's damping).
  const Vec3 before = mtm.position();
  for (int k = 2000; k < 4000; ++k) mtm.step(k * 1e-3, target, Vec3(1.0, 0.0, 0.0));
  const double dx = mtm.position().x() - before.x();
  EXPECT_NEAR(dx, 1.0 / 300.0, 5e-4) << "the arm (300 N/m) yields to 1 N";
  EXPECT_GT(mtm.port_energy(), 0.0);
  EXPECT_LT(mtm.port_energy(), 1.0 * dx);
  EXPECT_NEAR(mtm.operator_work_against(), -1.0 * dx, 1e-4);
  EXPECT_THROW(SimMaster("", "no-such-scenario", 1), std::runtime_error);
}

TEST(RosCore, SimArmServoReplacesTheGoalAndMeasuredFollows) {
  SimArm arm("", "dynamic-fast", 1);
  const Vec3 home = arm.home();
  EXPECT_LT((arm.setpoint_cp() - home).norm(), 1e-12);
  const Vec3 a = home + Vec3(0.004, 0.0, 0.0), b = home + Vec3(0.0, 0.004, 0.0);
  EXPECT_TRUE(arm.servo_cp(a));
  EXPECT_TRUE(arm.servo_cp(b));  // replaces a (queue of depth one once arrived)
  EXPECT_FALSE(arm.servo_cp(Vec3(std::nan(""), 0, 0)));
  for (int k = 0; k < 1000; ++k) arm.tick();  // 1 s at 1 kHz
  EXPECT_LT((arm.setpoint_cp() - b).norm(), 1e-9) << "the setpoint reached the newest goal";
  EXPECT_LT((arm.true_tip() - b).norm(), 1e-4) << "the true tip followed with the lag";
  EXPECT_LT((arm.measured_cp() - arm.true_tip()).norm(), 0.01) << "measured = true tip + bias + jitter";
}
