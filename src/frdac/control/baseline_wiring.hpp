#pragma once
/// @file baseline_wiring.hpp
/// Algorithm 1's baseline branch (paper Sec. III-D2): the Rydén proxy drives the *shared*
/// dissipative controller. Violation iff HIP != proxy; then v_pen = unit(proxy - HIP), which points
/// away from the tissue (PenAxis::tool). The controller's depth ramp needs a penetration p; this
/// wiring uses the proxy depth |proxy - HIP| (how far the tip is inside the forbidden region), i.e.
/// d_min = d_safe - depth [R, documented in docs/control.md]. Without a violation the controller
/// receives `none_in_range` (it releases and outputs zero force, so the virtual surgeon takes the
/// free step).

#include "frdac/control/dissipative_controller.hpp"
#include "frdac/control/ryden_proxy.hpp"

namespace frdac::control {

/// Builds the controller input of one tick from a proxy evaluation. `v_mov`, `target_distance`,
/// `dx` and `period` are passed through (see DissipativeInput). Units SI.
[[nodiscard]] inline DissipativeInput controller_input_from_proxy(const ProxyResult& proxy,
                                                                 const DissipativeConfig& controller,
                                                                 const Vec3& v_mov, double target_distance,
                                                                 const Vec3& dx, double period) {
  DissipativeInput in;
  in.v_mov = v_mov;
  in.target_distance = target_distance;
  in.dx = dx;
  in.period = period;
  if (proxy.status == ProxyStatus::bad_input || !proxy.violation) {
    in.none_in_range = true;
    return in;
  }
  in.d_min = controller.d_safe - proxy.depth;
  in.v_pen = controller.v_pen_points_to == PenAxis::tool ? proxy.v_pen : Vec3(-proxy.v_pen);
  return in;
}

}  // namespace frdac::control
