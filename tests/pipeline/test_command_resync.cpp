// FrdacPipeline::resync_command: after a pause in commanding (the ROS node's gate), the next
// servo_cp goal restarts from the robot's setpoint instead of leading it by up to max_command_lead.
#include <gtest/gtest.h>

#include "frdac/core/mesh_ops.hpp"
#include "frdac/pipeline/pipeline.hpp"
#include "frdac/proximity/synthetic_meshes.hpp"

using namespace frdac;

namespace {
pipeline::PipelineInputs sphere_inputs() {
  pipeline::PipelineInputs in;
  in.mesh_model = proximity::icosphere(3, 0.05);
  if (in.mesh_model.vertex_normals.size() != in.mesh_model.vertices.size())
    in.mesh_model.vertex_normals = area_weighted_vertex_normals(in.mesh_model);
  in.cloud_model = vertices_as_cloud(in.mesh_model);
  in.reference_model = {Vec3(0.0, 0.0, 0.08), Vec3(0.01, 0.0, 0.08)};
  return in;
}
}  // namespace

TEST(PipelineCommand, ResyncRestartsTheGoalFromTheSetpoint) {
  pipeline::PipelineConfig cfg;
  pipeline::FrdacPipeline pipe(cfg, sphere_inputs());
  pipe.reset(0.0);
  pipeline::TickInput in;
  in.rcm = Vec3(0.0, 0.0, 0.2);
  in.tip = in.setpoint = Vec3(0.0, 0.0, 0.1);
  in.t = 0.0;
  auto out = pipe.tick(in);
  EXPECT_TRUE((out.command - in.setpoint).norm() < 1e-12);
  // The robot's setpoint jumps 10 mm (e.g. the arm was restarted): without a resync the goal
  // keeps its history and leads the new setpoint by max_command_lead.
  const Vec3 jumped = in.setpoint + Vec3(0.010, 0.0, 0.0);
  in.t = 0.001;
  in.tip = in.setpoint = jumped;
  out = pipe.tick(in);
  EXPECT_NEAR((out.command - jumped).norm(), cfg.max_command_lead, 1e-9);
  // After resync_command the goal starts again at the setpoint.
  pipe.resync_command();
  in.t = 0.002;
  out = pipe.tick(in);
  EXPECT_LT((out.command - jumped).norm(), 1e-12);
  EXPECT_TRUE(out.force.isZero());
}
