#include "frdac/sim/psm.hpp"

#include <cmath>
#include <numbers>
#include <random>
#include <stdexcept>

namespace frdac::sim {

Vec3 PsmKinematics::forward(const Joints& q) const {
  const double r = q.q3 - insertion_offset + wrist_to_tip;
  return r * Vec3(std::sin(q.q1) * std::cos(q.q2), -std::sin(q.q2), -std::cos(q.q1) * std::cos(q.q2));
}

PsmKinematics::IkResult PsmKinematics::inverse(const Vec3& tip) const {
  IkResult res;
  if (!tip.allFinite()) { res.status = Status::NonFinite; return res; }
  const double d = tip.norm();
  if (d < rcm_safe_distance || !(d > 0.0)) { res.status = Status::TooCloseToRcm; return res; }
  const Vec3 u = tip / d;
  res.q.q2 = -std::asin(std::clamp(u.y(), -1.0, 1.0));
  res.q.q1 = std::atan2(u.x(), -u.z());
  res.q.q3 = d - wrist_to_tip + insertion_offset;
  if (std::abs(res.q.q1) > q1_limit || std::abs(res.q.q2) > q2_limit || res.q.q3 < q3_min || res.q.q3 > q3_max)
    res.status = Status::JointLimit;
  return res;
}

const char* to_string(PsmKinematics::Status s) {
  switch (s) {
    case PsmKinematics::Status::Ok: return "ok";
    case PsmKinematics::Status::TooCloseToRcm: return "too_close_to_rcm";
    case PsmKinematics::Status::JointLimit: return "joint_limit";
    case PsmKinematics::Status::NonFinite: return "non_finite";
  }
  return "unknown";
}

SmoothBias::SmoothBias(double rms, double wavelength, int modes, std::uint64_t seed) {
  n_ = std::clamp(modes, 0, kMaxModes);
  if (n_ == 0 || !(rms > 0.0) || !(wavelength > 0.0)) { n_ = 0; return; }
  Rng rng(seed);
  std::normal_distribution<double> g(0.0, 1.0);
  std::uniform_real_distribution<double> u(0.0, 2.0 * std::numbers::pi);
  const double kmag = 2.0 * std::numbers::pi / wavelength;
  double power = 0.0;
  for (int i = 0; i < n_; ++i) {
    const auto j = static_cast<std::size_t>(i);
    amp_[j] = Vec3(g(rng), g(rng), g(rng));
    Vec3 dir(g(rng), g(rng), g(rng));
    k_[j] = kmag * dir.normalized();
    phase_[j] = u(rng);
    power += 0.5 * amp_[j].squaredNorm();   // mean of |a cos(.)|^2 over phase
  }
  const double s = rms / std::sqrt(power);
  for (int i = 0; i < n_; ++i) amp_[static_cast<std::size_t>(i)] *= s;
}

Vec3 SmoothBias::operator()(const Vec3& x) const {
  Vec3 b = Vec3::Zero();
  for (int i = 0; i < n_; ++i) {
    const auto j = static_cast<std::size_t>(i);
    b += amp_[j] * std::cos(k_[j].dot(x) + phase_[j]);
  }
  return b;
}

std::string PsmConfig::validate() const {
  if (!(dt > 0.0)) return "dt must be > 0";
  if (!(latency >= 0.0)) return "latency must be >= 0";
  if (!(v_max > 0.0)) return "v_max must be > 0";
  if (!(tau >= 0.0)) return "tau must be >= 0";
  if (!(bias_rms >= 0.0) || !(bias_wavelength > 0.0)) return "bias parameters invalid";
  if (bias_modes < 0 || bias_modes > SmoothBias::kMaxModes) return "bias_modes must be in [0, 16]";
  if (!(jitter_sigma >= 0.0)) return "jitter_sigma must be >= 0";
  if (!(tool_radius >= 0.0)) return "tool_radius must be >= 0";
  if (latency / dt > 200.0) return "latency too long for the command queue (> 200 ticks)";
  return {};
}

void PsmConfig::scale_noise(double k) {
  k = std::max(k, 0.0);
  bias_rms *= k;
  jitter_sigma *= k;
}

SimulatedPsm::SimulatedPsm(const PsmConfig& config, const Vec3& tip0)
    : cfg_(config), rng_(derive_seed(config.seed, 0x5053)) {
  if (const std::string why = cfg_.validate(); !why.empty()) throw std::invalid_argument("SimulatedPsm: " + why);
  if (!tip0.allFinite()) throw std::invalid_argument("SimulatedPsm: initial tip is not finite");
  bias_ = SmoothBias(cfg_.bias_rms, cfg_.bias_wavelength, cfg_.bias_modes, derive_seed(cfg_.seed, 0xB1A5));
  alpha_ = cfg_.tau > 0.0 ? 1.0 - std::exp(-cfg_.dt / cfg_.tau) : 1.0;
  goal_ = setpoint_ = tip_ = tip0;
  update_measured();
}

SimulatedPsm::CommandResult SimulatedPsm::servo_cp(const Vec3& p) {
  CommandResult res;
  if (!p.allFinite()) return {CommandStatus::Refused, PsmKinematics::Status::NonFinite};
  if (cfg_.use_kinematics) {
    const auto ik = cfg_.kinematics.inverse(p);
    if (ik.status != PsmKinematics::Status::Ok) return {CommandStatus::Refused, ik.status};
  }
  if (size_ == kQueue) {   // full: drop the oldest pending command (a newer one supersedes it anyway)
    head_ = (head_ + 1) % kQueue;
    --size_;
  }
  queue_[(head_ + size_) % kQueue] = Pending{t_ + cfg_.latency, p};
  ++size_;
  return res;
}

void SimulatedPsm::tick() {
  ++tick_;
  t_ = static_cast<double>(tick_) * cfg_.dt;
  // Commands that have arrived: the newest replaces the goal.
  while (size_ > 0 && queue_[head_].t_apply <= t_ + 1e-12) {
    goal_ = queue_[head_].goal;
    head_ = (head_ + 1) % kQueue;
    --size_;
  }
  // Stride-limited setpoint.
  const Vec3 e = goal_ - setpoint_;
  const double step = cfg_.v_max * cfg_.dt;
  const double en = e.norm();
  setpoint_ = en <= step ? goal_ : Vec3(setpoint_ + (step / en) * e);
  // First-order lag of the tip.
  tip_ += alpha_ * (setpoint_ - tip_);
  update_measured();
}

void SimulatedPsm::advance_to(double t) {
  while (t_ + 0.5 * cfg_.dt <= t) tick();
}

void SimulatedPsm::update_measured() {
  measured_ = tip_ + bias_(tip_);
  if (cfg_.jitter_sigma > 0.0) {
    std::normal_distribution<double> g(0.0, cfg_.jitter_sigma);
    measured_ += Vec3(g(rng_), g(rng_), g(rng_));
  }
}

bool SimulatedPsm::settled(double tol) const {
  return size_ == 0 && (setpoint_ - goal_).norm() <= tol && (tip_ - setpoint_).norm() <= tol;
}

ToolSegment SimulatedPsm::tool_segment() const { return {tip_, Vec3::Zero(), cfg_.tool_radius}; }
ToolSegment SimulatedPsm::measured_tool_segment() const { return {measured_, Vec3::Zero(), cfg_.tool_radius}; }

PsmKinematics::Joints SimulatedPsm::measured_js() const { return cfg_.kinematics.inverse(tip_).q; }

}  // namespace frdac::sim
