#pragma once
// Torque saturation, momentary or sustained (no LCM).
// A motor at its torque limit is either riding a dynamic peak (a released box swinging down to hang, an impact: the
// load the arm carries at rest is within the limit and the peak passes within a fraction of a second) or holding a
// static load beyond its capacity (3 kg at q0 beyond joint 2: the arm sinks until its configuration changes). Only
// the second needs the safe stop and its descent; the first is ridden out (the task's commands continue) and
// reported. The rule, per arm joint, every tick:
//   sustained  saturated, and its static torque estimate |tau_g,i| >= static_ratio * limit_i (the gravity of the
//              arm, the tool and the payload, known before the arm has moved: the reaction starts on the first
//              state), or saturated for sustain_s with no gap of clear_s or longer (a load the estimate misses:
//              a partner pressing down, a model error);
//   momentary  saturated otherwise, or in a gap shorter than clear_s of an episode;
//   none       no joint saturated (nor in such a gap).
// The static estimate is the caller's (it owns the kinematics); the payload it uses should be low-passed (see
// PayloadFilter) so that a swing's dynamic force at the flange does not count as weight, and a caller without a
// payload estimate passes an infinite ratio (unknown load: sustained, the conservative answer).
#include <array>

#include "cocarry/model/robot_state.hpp"

namespace cocarry {

struct SaturationParams {
  /// A saturated joint whose static torque estimate is at least this fraction of its limit is sustained at once
  /// [-]. Below 1 by the estimate's error: the payload from the wrench estimate (F/T noise, the filter's lag) and
  /// the URDF's masses; a load 3 % inside the limit that saturates is the dynamics, not the weight.
  double static_ratio = 0.97;
  /// A saturation that lasts this long is sustained whatever the estimate says [s]: twice the longest dynamic peak
  /// measured (a released 3 kg box on the pivot grasp saturated the wrist for up to 0.29 s at the bottom of its
  /// swings and the partner's re-grasp joint 5 for 0.28-0.31 s, static loads 0.25-0.58), so a peak is never taken
  /// for an overload; a load the estimate misses (a partner pressing down) yields that long before the stop.
  double sustain_s = 0.6;
  /// A saturation that stops for at least this long has ended (the timer restarts) [s]; shorter gaps are the
  /// motor's chatter at its limit.
  double clear_s = 0.05;
  void validate() const;  // throws InputError naming the bad value
};

enum class SaturationKind { None = 0, Momentary, Sustained };
const char* toString(SaturationKind k);

struct SaturationVerdict {
  SaturationKind kind = SaturationKind::None;
  int joint = -1;           // the joint it is about: a sustained one first, else the longest-saturated one
  double static_ratio = 0;  // that joint's static estimate / limit [-]
  double saturated_s = 0;   // how long that joint has been saturated [s]
};

class SaturationJudge {
 public:
  SaturationJudge(const SaturationParams& p, double dt);
  /// One tick (every tick, saturated or not: the timers count ticks). saturated[i]: joint i at its torque limit;
  /// static_ratio[i]: |tau_g,i| / limit_i of the static estimate (read only for saturated joints).
  SaturationVerdict update(const std::array<bool, kNumArmJoints>& saturated, const Vector7d& static_ratio);
  void reset();
  const SaturationParams& params() const { return p_; }

 private:
  SaturationParams p_;
  double dt_;
  long sustain_ticks_ = 1, clear_ticks_ = 1;
  std::array<long, kNumArmJoints> saturated_{};  // ticks saturated in the current episode (gaps < clear_s join)
  std::array<long, kNumArmJoints> gap_{};        // ticks since the joint was last saturated
};

/// First-order low-pass of the payload estimated from the wrench, seeded by its first valid sample (so a load
/// present from the start counts from the first state). A released box's swing pulls on the flange with several
/// times its weight for ~0.1 s at the bottom: filtered with tau_s = 0.5 s that peak moves the estimate by a fraction
/// of it, while a load that stays is followed within ~2 tau_s.
class PayloadFilter {
 public:
  PayloadFilter(double tau_s, double dt) : alpha_(dt / (tau_s + dt)) {}
  double update(double measured_kg);
  double value() const { return value_; }
  bool seeded() const { return seeded_; }
  void reset() { seeded_ = false, value_ = 0; }

 private:
  double alpha_;
  double value_ = 0;
  bool seeded_ = false;
};

}  // namespace cocarry
