#include "frdac/control/virtual_surgeon.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace frdac::control {

std::string validate(const VirtualSurgeonConfig& c) {
  if (!(std::isfinite(c.epsilon) && c.epsilon > 0.0)) return "epsilon must be finite and > 0 [m]";
  if (!(std::isfinite(c.stride_max) && c.stride_max > 0.0)) return "stride_max must be finite and > 0 [m]";
  if (!c.hybrid.compliance.allFinite() || (c.hybrid.compliance.array() <= 0.0).any())
    return "compliance entries must be finite and > 0";
  return {};
}

VirtualSurgeon::VirtualSurgeon(const VirtualSurgeonConfig& config) : config_(config) {
  if (const auto why = validate(config_); !why.empty())
    throw std::invalid_argument("VirtualSurgeonConfig: " + why);
}

void VirtualSurgeon::reset() noexcept {
  index_ = 0;
  finished_ = false;
  latched_ = false;
}

bool VirtualSurgeon::reached(const Vec3& target, const Vec3& tip, const Vec3* blocked, bool& by_block) const noexcept {
  by_block = false;
  const Vec3 r = target - tip;
  if (r.norm() < config_.epsilon) return true;
  if (!config_.reach_when_blocked || blocked == nullptr || !blocked->allFinite()) return false;
  if (std::fabs(blocked->squaredNorm() - 1.0) > 1e-6) return false;
  const double rn = r.dot(*blocked);
  if (!(rn < 0.0)) return false;  // the target is not behind the constraint
  by_block = (r - rn * *blocked).norm() < config_.epsilon;
  return by_block;
}

TargetUpdate VirtualSurgeon::update_target(std::span<const Vec3> targets, const Vec3& tip, const Vec3* blocked) noexcept {
  TargetUpdate out;
  out.index = index_;
  out.finished = finished_;
  if (targets.empty() || !tip.allFinite()) return out;
  if (index_ >= targets.size()) index_ = targets.size() - 1;  // trajectory shortened by the caller
  if (!targets[index_].allFinite()) return out;
  Vec3 target = targets[index_];
  double dist = (target - tip).norm();
  bool by_block = false;
  if (reached(target, tip, blocked, by_block)) {
    out.reached_blocked = by_block;
    if (index_ + 1 < targets.size()) {
      if (!targets[index_ + 1].allFinite()) return out;
      ++index_;
      out.advanced = true;
      target = targets[index_];
      dist = (target - tip).norm();
    } else {
      finished_ = true;  // the last target is reached: the run ends
    }
  }
  out.valid = true;
  out.index = index_;
  out.target = target;
  out.distance = dist;
  out.v_mov = dist > 0.0 ? Vec3((target - tip) / dist) : Vec3::Zero();
  out.finished = finished_;
  return out;
}

Vec3 VirtualSurgeon::free_step(const Vec3& tip, const Vec3& target) const noexcept {
  const Vec3 d = target - tip;
  const double len = d.norm();
  if (!(len > 0.0) || !std::isfinite(len)) return Vec3::Zero();
  return d * (std::min(len, config_.stride_max) / len);
}

SurgeonStep VirtualSurgeon::step(const Vec3& tip, const Vec3& target, bool violation, const Vec3& f_ac) noexcept {
  SurgeonStep out;
  if (config_.latch_violation) latched_ = latched_ || violation;
  out.violation = config_.latch_violation ? latched_ : violation;
  if (!tip.allFinite() || !target.allFinite() || (out.violation && !f_ac.allFinite())) {
    out.kind = StepKind::invalid;
    return out;
  }
  if (finished_) {
    out.kind = StepKind::finished;
    return out;
  }
  if (!out.violation) {
    out.kind = StepKind::free;
    out.dx = free_step(tip, target);
    return out;
  }
  const Vec3 g = hybrid_displacement(config_.hybrid, f_ac);  // dx_AC = S F_AC
  const double g_len = g.norm();
  if (!(g_len > 0.0) || !std::isfinite(g_len)) {
    out.kind = StepKind::constrained_fallback;
    out.dx = free_step(tip, target);
    return out;
  }
  out.kind = StepKind::constrained;
  switch (config_.hybrid.constrained_step) {
    case ConstrainedStep::stride: out.dx = g * (config_.stride_max / g_len); break;
    case ConstrainedStep::unit_mm: out.dx = g * (1e-3 / g_len); break;
    case ConstrainedStep::compliance_clipped: {
      const Vec3 dx_m = 1e-3 * g;  // S read in mm/N: S F_AC is in mm
      const double len = 1e-3 * g_len;
      out.dx = len > config_.stride_max ? Vec3(dx_m * (config_.stride_max / len)) : dx_m;
      break;
    }
  }
  return out;
}

}  // namespace frdac::control
