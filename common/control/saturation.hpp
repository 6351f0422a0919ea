#pragma once
// Torque saturation, momentary or sustained (no LCM).
// A motor at its torque limit is either riding a dynamic peak (a released box swinging down to hang, an impact: the
// load the arm carries at rest is within the limit and the peak passes within a fraction of a second) or holding a
// static load beyond its capacity (3 kg at q0 beyond joint 2: the arm sinks until its configuration changes). Only
// the second needs the safe stop and its descent; the first is ridden out (the task's commands continue) and
// reported. What tells them apart is what the joint does: a velocity motor at its limit that cannot carry its load
// falls behind its command in the load's direction (the load's torque opposes the motor's), steadily, and keeps
// falling until the configuration changes; in a swing the excess torque alternates with the box (the saturated
// torque's sign flips), and a joint pressed into its hard stop or held by the structure stays where it is
// commanded to be, its motor at the limit without yielding. The rule, per arm joint, every tick:
//   sustained  saturated, and its static torque estimate |tau_g,i| >= static_ratio * limit_i (the gravity of the
//              arm, the tool and the payload, known before the arm has moved: the reaction starts on the first
//              state), or yielding for sustain_s: saturated with its motor's torque of one sign and its lag behind
//              the command in that torque's direction, sign(tau_i) * (qd_cmd,i - qd_i), at least yield_speed and
//              not shrinking faster than recover_accel (over the last clear_s), with no gap (a tick not saturated
//              or not yielding) of clear_s or longer and no flip of the torque's sign (a load the estimate misses:
//              a partner pressing down, a model error);
//   momentary  saturated otherwise (a peak, a swing's alternating pull, a joint held at its limit without yielding,
//              a motor winning its joint back after a peak), or in a gap shorter than clear_s of an episode;
//   none       no joint saturated (nor in such a gap).
// The static estimate is the caller's (it owns the kinematics); the payload it uses should be low-passed (see
// PayloadFilter) so that a swing's dynamic force at the flange does not count as weight, and a caller without a
// payload estimate passes an infinite ratio (unknown load: sustained, the conservative answer).
#include <array>
#include <vector>

#include "cocarry/model/robot_state.hpp"

namespace cocarry {

struct SaturationParams {
  /// A saturated joint whose static torque estimate is at least this fraction of its limit is sustained at once
  /// [-]. Below 1 by the estimate's error: the payload from the wrench estimate (F/T noise, the filter's lag) and
  /// the URDF's masses; a load 3 % inside the limit that saturates is the dynamics, not the weight.
  double static_ratio = 0.97;
  /// A joint that yields this long is sustained whatever the estimate says [s] (yielding: saturated, one torque
  /// sign, falling behind its command at yield_speed or more; gaps shorter than clear_s join). A yield is bounded
  /// by the dynamics that cause it: a released box's pull on the wrist peaks at the bottom of each swing and
  /// reverses with it (measured: a released 3 kg box saturated the wrist for up to 0.29 s, the partner's re-grasp
  /// joint 5 for 0.28-0.31 s, each saturation at most that long and a yield no longer), while an overload keeps
  /// yielding. A steady yield is judged within sustain_s of its start (plus clear_s if it began with a gap).
  double sustain_s = 0.6;
  /// A saturated joint falls behind its command by at least this to count as yielding [rad/s]. The bound
  /// on a controlled descent is 0.1 m/s at the grasp: a joint lagging less moves the grasp slower than that on
  /// the arm's reach (about 1 m), which is no drop; a velocity motor that follows its command lags by its
  /// command's change in one tick (max_arm_accel * dt, 5 mrad/s), far below. Measured in the main job's 1 kg
  /// release: the wrist pressed into its hard stop by the swing, saturated for 0.6 s at a static load of 0.54,
  /// lagged its command by at most 0.083 rad/s without moving (its torque flipping sign 6 times).
  double yield_speed = 0.1;
  /// A saturated joint whose lag shrinks faster than this is recovering, not yielding [rad/s^2]: while the load's
  /// torque exceeds the motor's limit the joint accelerates away from its command (the lag grows); once it is
  /// under the limit the motor, still at its limit, wins the joint back and the lag shrinks. The command alone
  /// changes the lag by at most the arm's command rate limit (ControllerParams::max_arm_accel, 5 rad/s^2), so a lag
  /// shrinking faster is the motor recovering (a released box's peak on the wrist: 16 N m on an effective inertia
  /// of a few 0.01 kg m^2, tens of rad/s^2). Without it the recovery after each of a swing's peaks counts: the main
  /// job's 1 kg release, joint 4: 185 ms of yield, 128 ms with it. Keep it at least max_arm_accel (with
  /// --max-arm-accel raised, raise it too): a command giving way faster than it would hide a yield.
  double recover_accel = 5.0;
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
  double yielding_s = 0;    // how long that joint has been yielding (sustain_s counts this) [s]
};

/// One tick's readings of the arm's joints for the judge.
struct SaturationInput {
  std::array<bool, kNumArmJoints> saturated{};  // joint i at its torque limit
  /// |tau_g,i| / limit_i of the static estimate (read only for saturated joints) [-]
  Vector7d static_ratio = Vector7d::Zero();
  Vector7d tau = Vector7d::Zero();  // the motors' measured torque (its sign: the direction each motor pushes) [N m]
  /// The lag of each joint behind its command, qd_cmd,i - qd_i (the command the plant is tracking) [rad/s]
  Vector7d lag = Vector7d::Zero();
};

class SaturationJudge {
 public:
  SaturationJudge(const SaturationParams& p, double dt);
  /// One tick (every tick, saturated or not: the timers count ticks).
  SaturationVerdict update(const SaturationInput& in);
  void reset();
  const SaturationParams& params() const { return p_; }

 private:
  SaturationParams p_;
  double dt_;
  long sustain_ticks_ = 1, clear_ticks_ = 1;
  std::array<long, kNumArmJoints> saturated_{};  // ticks saturated in the current episode (gaps < clear_s join)
  std::array<long, kNumArmJoints> gap_{};        // ticks since the joint was last saturated
  std::array<long, kNumArmJoints> yielding_{};   // ticks yielding in the current yield (gaps < clear_s join)
  std::array<long, kNumArmJoints> yield_gap_{};  // ticks since the joint last yielded
  std::array<int, kNumArmJoints> sign_{};        // the torque's sign in the current yield (0: none)
  // The last clear_s of each joint's lag (a ring of clear_ticks_ + 1 samples), for the recovering test.
  std::array<std::vector<double>, kNumArmJoints> lag_hist_;
  long hist_n_ = 0;  // samples in the rings (up to their size)
  long hist_i_ = 0;  // where the next sample goes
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
