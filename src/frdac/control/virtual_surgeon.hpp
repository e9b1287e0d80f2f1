#pragma once
/// @file virtual_surgeon.hpp
/// The hybrid force-position controller and the "virtual surgeon" step of the paper's Algorithm 1
/// (Sec. III-C, III-D2, III-F; what the paper leaves open: docs/control.md, 2).
///
/// Per iteration the pipeline calls, in this order:
///   1. `update_target(targets_R, tip_R, blocked)`: P_tar = Ref[i]; when |P_tar - P_tip| < epsilon the
///      index advances by one (once per iteration, capped at the last target); the run is finished when
///      the last target is reached. With `reach_when_blocked` and the constraint engaged on the previous
///      tick (`blocked` = its outward unit normal n), a target that lies deeper than the tip
///      ((P_tar - P_tip) . n < 0) also counts as reached once its offset across n is below epsilon:
///      the tool is as close as the constraint lets it be (a surgeon slides along a constraint and goes
///      on; without this, a target inside the engaged zone stops the run);
///   2. evaluates the AC (DIBS or the Rydén proxy) and the dissipative controller;
///   3. `step(tip_R, target_R, violation, F_AC)`: the commanded displacement.
/// Free motion: dx = unit(P_tar - P_tip) * min(|P_tar - P_tip|, stride_max). Constrained motion:
/// dx_AC = S F_AC (S = diag(1000, 1000, 1000)), then a step along unit(dx_AC) whose length is the
/// configured reading (default stride_max). A zero F_AC during a violation falls back to the free step.
///
/// Units: metres and newtons; every vector in the PSM base frame R. Never throws or allocates in
/// `update_target` / `step`; non-finite input gives a zero step and `StepKind::invalid`.

#include <string_view>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <type_traits>

#include "frdac/core/config_fields.hpp"
#include "frdac/core/types.hpp"

namespace frdac::control {

/// How long the constrained step is (the paper normalises S F_AC "to unit length" in unstated units).
enum class ConstrainedStep : std::uint8_t {
  stride,              ///< stride_max * unit(S F_AC) (default [A])
  unit_mm,             ///< 1 mm * unit(S F_AC) (Algorithm 1 read with millimetre units)
  compliance_clipped,  ///< S F_AC with S in mm/N (converted to m), clipped to stride_max
};

/// The names in the study's files.
inline constexpr NameTable<ConstrainedStep, 3> kConstrainedStepNames{{{ConstrainedStep::stride, "stride"},
                                                                       {ConstrainedStep::unit_mm, "unit-mm"},
                                                                       {ConstrainedStep::compliance_clipped, "compliance-clipped"}}};
/// "stride" / "unit-mm" / "compliance-clipped".
[[nodiscard]] constexpr std::string_view constrained_step_name(ConstrainedStep s) {
  return name_of(kConstrainedStepNames, s, "stride");
}

/// Hybrid force-position controller parameters.
struct HybridConfig {
  Vec3 compliance = Vec3::Constant(1000.0);  ///< diag(S) [paper: 1000, units unstated; mm/N when clipped]
  ConstrainedStep constrained_step = ConstrainedStep::stride;
  bool operator==(const HybridConfig&) const = default;
};

/// dx_AC = S F_AC, component-wise (in S's units: mm when S is read in mm/N).
[[nodiscard]] inline Vec3 hybrid_displacement(const HybridConfig& config, const Vec3& f_ac) {
  return config.compliance.cwiseProduct(f_ac);
}

struct VirtualSurgeonConfig {
  double epsilon = 0.008;      ///< [m] target-advance radius: 8 mm static, 15 mm dynamic [paper III-F]
  double stride_max = 0.002;   ///< [m] longest commanded step (not given in the paper) [A]
  HybridConfig hybrid;
  bool latch_violation = false;  ///< true = Algorithm 1 literally (the flag is never reset); default:
                                 ///< the violation flag is reset every iteration
  bool reach_when_blocked = false;  ///< false = Algorithm 1's rule only; true = also the blocked rule above

  [[nodiscard]] static VirtualSurgeonConfig static_experiment() { return {}; }
  [[nodiscard]] static VirtualSurgeonConfig dynamic_experiment() {
    VirtualSurgeonConfig c;
    c.epsilon = 0.015;
    return c;
  }
  bool operator==(const VirtualSurgeonConfig&) const = default;
};

/// The surgeon's parameters (core/config_fields.hpp), as the study's `surgeon` section reads them
/// (epsilon and the blocked rule come from the scenario, the compliance from `controller`).
template <class Config, class Visitor>
  requires std::is_same_v<std::remove_const_t<Config>, VirtualSurgeonConfig>
void visit_fields(Config& c, Visitor&& v) {
  v("stride_max_m", c.stride_max, "[m]", kPositive);
  v("constrained_step", c.hybrid.constrained_step, "stride | unit-mm | compliance-clipped",
    enum_names(kConstrainedStepNames));
}

/// Empty when usable, otherwise a one-line reason.
[[nodiscard]] std::string validate(const VirtualSurgeonConfig& config);

/// Result of the target bookkeeping of one iteration.
struct TargetUpdate {
  bool valid = false;       ///< false for an empty trajectory or non-finite input (nothing changed)
  std::size_t index = 0;    ///< current target index (0-based)
  Vec3 target = Vec3::Zero();  ///< P_tar [m] after the advance
  double distance = 0.0;    ///< |P_tar - P_tip| [m] after the advance
  Vec3 v_mov = Vec3::Zero();   ///< unit(P_tar - P_tip), zero when the tip is on the target
  bool advanced = false;    ///< the index moved this iteration
  bool reached_blocked = false;  ///< a target was reached this iteration by the blocked rule only
  bool finished = false;    ///< the last target has been reached (the run ends)
};

enum class StepKind : std::uint8_t {
  free,                 ///< no violation: bounded step towards the target
  constrained,          ///< violation: along unit(S F_AC)
  constrained_fallback, ///< violation with F_AC = 0: free step instead
  finished,             ///< run over: zero step
  invalid,              ///< non-finite input: zero step
};

struct SurgeonStep {
  Vec3 dx = Vec3::Zero();   ///< commanded displacement [m]
  StepKind kind = StepKind::free;
  bool violation = false;   ///< effective violation flag (after latching, if enabled)
};

class VirtualSurgeon {
 public:
  /// Throws std::invalid_argument for an invalid configuration (start-up only).
  explicit VirtualSurgeon(const VirtualSurgeonConfig& config = {});

  /// Starts a new run at target 0.
  void reset() noexcept;

  /// Target bookkeeping for this iteration (targets in R, re-mapped by the caller every iteration).
  /// `blocked`: the constraint's outward unit normal when it was engaged on the previous tick, else
  /// null (used only with `reach_when_blocked`; a non-finite or non-unit normal is ignored).
  TargetUpdate update_target(std::span<const Vec3> targets, const Vec3& tip, const Vec3* blocked = nullptr) noexcept;

  /// The commanded step for this iteration (Algorithm 1's last block).
  SurgeonStep step(const Vec3& tip, const Vec3& target, bool violation, const Vec3& f_ac) noexcept;

  /// The free step unit(target - tip) * min(|target - tip|, stride_max).
  [[nodiscard]] Vec3 free_step(const Vec3& tip, const Vec3& target) const noexcept;

  [[nodiscard]] std::size_t index() const { return index_; }
  [[nodiscard]] bool finished() const { return finished_; }
  [[nodiscard]] const VirtualSurgeonConfig& config() const { return config_; }

 private:
  /// The target counts as reached (Algorithm 1's radius, or the blocked rule; by_block says which).
  bool reached(const Vec3& target, const Vec3& tip, const Vec3* blocked, bool& by_block) const noexcept;

  VirtualSurgeonConfig config_;
  std::size_t index_ = 0;
  bool finished_ = false;
  bool latched_ = false;
};

}  // namespace frdac::control
