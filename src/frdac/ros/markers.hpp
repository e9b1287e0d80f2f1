#pragma once
/// @file markers.hpp
/// RViz markers of the constraint, built from pipeline outputs (pure functions, no ROS calls; C++17).
///
/// One MarkerArray topic carries four markers, each updated in place by (ns, id):
///  - ns "frdac/mesh"         TRIANGLE_LIST (11): the registered AC mesh in frame R
///                            (T_psmbase_model applied to a display copy of the model mesh);
///  - ns "frdac/tool"         CYLINDER (3): the constrained tool geometry (CTG) capsule's cylinder,
///                            from the measured tip back towards the RCM;
///  - ns "frdac/closest_pair" LINE_LIST (5): the closest tool-tissue pair (DELETE when none in range);
///  - ns "frdac/force"        ARROW (0): the constraint force at the tool's closest point,
///                            `force_scale` metres per newton (DELETE when the force is zero).
/// Stamps are zero (RViz then uses the newest tf), alpha > 0, scale set for every type.

#include <string>

#include <visualization_msgs/MarkerArray.h>

#include "frdac/core/transforms.hpp"
#include "frdac/core/types.hpp"
#include "frdac/ros/engine.hpp"

namespace frdac::ros1 {

struct MarkerConfig {
  std::string frame_id = "PSM1_base";   ///< frame R
  double force_scale = 0.01;            ///< [m/N] arrow length per newton
  double line_width = 0.001;            ///< [m] closest-pair line width
  double ctg_radius = 0.005;            ///< [m] drawn tool radius
  double ctg_length = 0.010;            ///< [m] drawn tool length (from the tip towards the RCM)
};

inline constexpr const char* kMeshNs = "frdac/mesh";
inline constexpr const char* kToolNs = "frdac/tool";
inline constexpr const char* kPairNs = "frdac/closest_pair";
inline constexpr const char* kForceNs = "frdac/force";

/// TRIANGLE_LIST of `mesh_model` mapped by `T_psmbase_model` (3 points per triangle, frame R).
[[nodiscard]] visualization_msgs::Marker mesh_marker(const TriangleMesh& mesh_model, const Affine3& T_psmbase_model,
                                                     const MarkerConfig& config);
/// The tool cylinder, the closest pair and the force arrow of one tick (tip and rcm in R).
[[nodiscard]] visualization_msgs::MarkerArray tool_markers(const TickOut& out, const Vec3& tip,
                                                           const Vec3& rcm, const MarkerConfig& config);

}  // namespace frdac::ros1
