#pragma once
// The simulated people of a co-carrying run: the USER (holds the object's far end) and the DEMONSTRATOR
// (guides the robot's tool during demonstrations), and the scripted lift / carry / lower they follow.
//
// Both people are modelled as the compliance of a human arm around an intended hand trajectory:
//   F = K (p_target - p) + D (v_target - v) + F_ff,   F_ff = (0, 0, share * m * g)
// Defaults K = 300 N/m, D = 40 N s/m: measured human hand stiffness is of the order 100-1000 N/m
// (Mussa-Ivaldi, Hogan & Bizzi 1985, J. Neurosci. 5(10); Burdet et al. 2001, Nature 414) and hand viscosity
// of the order 5-50 N s/m (Tsuji et al. 1995, Biol. Cybern. 72). These are order-of-magnitude figures, not fits.
//
// Script (all profiles minimum-jerk, s(tau) = 10 tau^3 - 15 tau^4 + 6 tau^5, peak speed 1.875 D / T):
//   stage 0 idle (start_delay) -> 1 lift by lift_height (lift_duration) + pause -> 2 carry by (carry_dx, carry_dy)
//   (carry_duration) + pause -> 3 lower by lift_height (lower_duration) -> 4 done (targets stay at the end point).
// A stage lasts from the start of its motion to the start of the next motion (the pause after a motion belongs to
// the stage of that motion). Defaults: lift/lower 0.16 m in 4 s (peak 0.075 m/s), carry |(0.9, -1.35)| = 1.622 m
// in 25 s (peak 0.122 m/s), pauses 1.5 s; total 1 + 4 + 1.5 + 25 + 1.5 + 4 = 37 s.
#include <Eigen/Core>
#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include "cocarry/util/minimum_jerk.hpp"
#include "cocarry/util/vocabulary.hpp"

namespace cocarry::sim {

enum class People {
  None,                 // nobody acts (the object, if any, hangs on the robot's grasp)
  User,                 // the user holds the far end and follows the script
  Demonstrator,         // only the demonstrator guides the tool
  UserAndDemonstrator,  // a demonstration: both follow the script
  UserFollowing,        // a reproduction: the user holds the far end and follows the robot's lead (see PeopleConfig)
};
const char* peopleName(People p);
/// The people modes a command line offers (--people): "none", "user", "follow" (UserFollowing), "demo"
/// (UserAndDemonstrator).
const std::vector<std::string>& peopleOptionNames();
/// The mode of a --people name; throws InputError for a name not in peopleOptionNames().
People peopleFromOption(const std::string& name);
/// The mode a sim_control_t START_SCRIPT asks for (its PEOPLE_* constant); an unknown code is People::None.
People peopleFromMessage(int code);
/// Whether the user holds the object's far end / the demonstrator guides the tool in this mode.
bool hasUser(People p);
bool hasDemonstrator(People p);

struct ScriptConfig {
  double start_delay = 1.0;      // [s] idle before the lift starts
  double lift_height = 0.16;     // [m]
  double carry_dx = 0.9;         // [m] task frame
  double carry_dy = -1.35;       // [m]
  double place_dz = 0.0;         // [m] placing surface above (+) / below (-) the start height: the lowering ends there
  double lift_duration = 4.0;    // [s]
  double carry_duration = 25.0;  // [s]
  double lower_duration = 4.0;   // [s]
  double pause = 1.5;            // [s] after the lift and after the carry
  void validate() const;         // throws InputError naming the field
};

struct PeopleConfig {
  double user_stiffness = 300.0;          // K_u [N/m]
  double user_damping = 40.0;             // D_u [N s/m]
  double user_weight_share = 0.5;         // share of the object's weight the user carries (feed-forward)
  double demonstrator_stiffness = 300.0;  // K_d [N/m]
  double demonstrator_damping = 40.0;     // D_d [N s/m]
  // Variation between demonstrations, drawn from the script seed (uniform in +-):
  double timing_variation = 0.10;  // relative, all durations scaled by one factor
  double path_variation = 0.02;    // [m] per axis, a sin(pi s) bump on the carry path (end points kept)
  double gain_variation = 0.10;    // relative, each person's K and D scaled by one factor
  // People::UserFollowing: the user's hand aims at where the far end would be if the object kept the pose it had
  // at the start relative to the robot's tool (level, same heading), seen `user_follow_delay` late and
  // extrapolated over it: target = p_tool(t - d) + d v_tool(t - d) + offset, target velocity = v_tool(t - d). A
  // person following a partner's lead through the object reacts to haptic cues in ~0.1-0.2 s and predicts the
  // motion (ballpark of reaction times to force perturbations); the same K, D and weight share as the scripted user.
  double user_follow_delay = 0.15;  // [s]
  // What the partner sees of the robot's task (a behaviour's `timing: seen`): the stage they see begin when the
  // robot's end of the object (the tool) has risen `seen_rise_m` above its start (lift), then moved `seen_move_m`
  // horizontally from its start (carry), then fallen `seen_drop_m` below the highest it reached since (lower).
  double seen_rise_m = 0.01;  // [m]
  double seen_move_m = 0.05;  // [m]
  double seen_drop_m = 0.01;  // [m]
  // A re-grasp (PartnerBehaviour release with regrasp_after_s) swings the partner's end back up about the robot's
  // end of the object, as a person picks up a hanging end: the hand's target turns on the arc of the object's length
  // from where the end hangs to where the partner holds it when following (level), in minimum jerk over
  // max(resume_s, 1.875 angle / regrasp_peak_rate), so that it turns at most this fast. Pulling the hanging end
  // straight up instead pulls along the object, through the grasp, on the robot: a compliant robot yields upward and
  // a following partner's target rises with it (measured before: the flange 23-36 cm up at up to 1.8 m/s).
  double regrasp_peak_rate = 1.5;  // [rad/s]
  // A partner who follows the robot (People::UserFollowing) and stopped walks on by themselves, as a person does:
  // over the stop's resume_s their hand leads walk_on_step_m (minimum jerk) on from where they stood, along the
  // way they were going (where following the robot took them as they stopped, if at walk_on_dir_speed or faster;
  // else their stage's: the script's carry direction, up in the lift, down in the lowering; never above the lift's
  // height or below the placing height), and holds that lead
  // until the robot has come walk_on_step_m on from where it stood (following it then takes them on) or they see
  // the next stage begin; then the lead blends out over resume_s. Without it they went back to where following the
  // robot puts them: a robot that stood for them within a few cm of where they stopped left them nothing to walk on
  // to, and both waited for each other.
  double walk_on_step_m = 0.05;     // [m]
  double walk_on_dir_speed = 0.01;  // [m/s]
  void validate() const;
};

/// What a partner (the user at the far end) can do beyond following the script or the robot's lead. The codes are
/// sim_control_t's PARTNER_* constants. Each behaviour acts on the user's hand law
///   F = g(t) [K (p_target - p) + D (v_target - v) + share m g z] + F_b(t)
/// - Lead: from its start the hand follows the partner's own timetable, not the robot: the remaining carry
///   displacement of the script (to the script's carry end point) in pace x carry_duration (minimum jerk), plus a
///   lateral bump curvature * sin(pi s) to the left of the travel direction (horizontal), then holds, then lowers by
///   lift_height in lower_duration x pace after a pause x pace. Meant for the carry; expects the robot to follow.
/// - Stop: the hand target freezes (v_target = 0) for duration_s, then blends back to where the partner would be
///   (following the robot, or on the script's timetable) over resume_s, minimum jerk: the partner walks on.
/// - Release: g ramps linearly from 1 to 0 in ramp_s (0.1 s): the partner's share of the weight and their grip
///   force go to zero. With regrasp_after_s >= 0 the hand grasps again that long after the release started, where
///   the far end is then: g ramps back to 1 in ramp_s and the target blends back over resume_s.
/// - Impulse (stumble): F_b = force for duration_s (rectangular pulse when ramp_s = 0).
/// - Push (push / pull): F_b = force for duration_s, ramped in and out (linear, ramp_s = 0.2 s by default).
enum class PartnerKind : int { None = 0, Lead = 1, Stop = 2, Release = 3, Impulse = 4, Push = 5 };
/// A behaviour starts at its stage's start + at_s, or at once when a SIM_CONTROL PARTNER_BEHAVIOUR triggers it. The
/// stage's start is on the partner's own clock (`timing`): `script`, the script's timetable (the scripted user's own
/// plan); `seen`, the moment the partner sees the robot begin the stage (PeopleConfig seen_*: the robot's end of the
/// object 1 cm up, 5 cm along, 1 cm down), which is what a partner who follows the robot's lead goes by; `auto`
/// (the default), `seen` for the user who follows the robot (People::UserFollowing: the reproductions), `script`
/// otherwise and for a lead (the partner's own carry, begun on their own clock). Nothing in it is random except the
/// start jitter (seeded), so a scenario with jitter_s = 0 is exactly repeatable.
enum class PartnerTiming : int { Auto = 0, Script = 1, Seen = 2 };
/// "auto", "script", "seen".
const char* partnerTimingName(PartnerTiming t);
/// The timing named `name`; throws InputError naming `key` for another name.
PartnerTiming partnerTimingFromName(const std::string& name, const std::string& key);
/// "none", "lead", "stop", "release", "impulse", "push".
const char* partnerKindName(PartnerKind k);
/// The kind named `name`; throws InputError naming `key` for another name (or "none").
PartnerKind partnerKindFromName(const std::string& name, const std::string& key);
/// The kind of a sim_control_t PARTNER_* code; throws InputError for another code.
PartnerKind partnerKindFromCode(int code);

struct PartnerBehaviour {
  PartnerKind kind = PartnerKind::None;
  int stage = kStageCarry;  // the stage whose start (on the `timing` clock) at_s counts from: lift, carry or lower
  double at_s = 0.0;        // [s] after that stage's start on the `timing` clock (ignored when triggered)
  PartnerTiming timing = PartnerTiming::Auto;  // the clock of the stage's start (above)
  double duration_s = 1.0;      // [s] stop, impulse, push; lead: <= 0 (or any value) the whole remaining carry
  double pace = 1.0;            // lead: partner's carry duration / the demonstrations' [-], 0.6 .. 1.5
  double curvature = 0.0;       // lead: lateral bump at mid-carry, + left of travel [m], -0.5 .. 0.5
  double regrasp_after_s = -1;  // release: re-grasp this long after the release starts [s]; < 0 never
  double force_n = 60.0;        // impulse, push: magnitude [N], 0 .. 500
  Eigen::Vector3d direction = Eigen::Vector3d(0, 1, 0);  // impulse, push: task frame, normalised when used
  double ramp_s = -1;     // [s] < 0: the kind's default (release 0.1, push 0.2, others 0)
  double resume_s = 1.0;  // [s] stop, release with re-grasp: blend back to the partner's own target
  double jitter_s = 0.0;  // [s] start delayed by a draw uniform in [0, jitter_s) from seed
  std::uint64_t seed = 1;
  /// Throws InputError naming `key` and the bad field (e.g. lead outside the carry, pace outside 0.6..1.5).
  void validate(const std::string& key = "partner") const;
  double ramp() const;            // ramp_s or the kind's default [s]
  Eigen::Vector3d force() const;  // force_n * direction / |direction| [N]
  double startDelay() const;      // at_s + the seeded jitter [s]
};

struct PartnerConfig {
  std::vector<PartnerBehaviour> behaviours;  // empty: the partner only follows (today's behaviour)
  void validate() const;
};

/// One demonstration's draw of the variation (identity when all variation amplitudes are 0).
struct ScriptVariation {
  double time_scale = 1.0;
  Eigen::Vector3d path_bump = Eigen::Vector3d::Zero();
  double user_gain_scale = 1.0;
  double demonstrator_gain_scale = 1.0;
  static ScriptVariation draw(const PeopleConfig& cfg, std::uint64_t seed);
};

struct ScriptTarget {
  int stage = kStageIdle;                              // util/vocabulary.hpp Stage: idle, lift, carry, lower, done
  Eigen::Vector3d offset = Eigen::Vector3d::Zero();    // displacement from the start position [m]
  Eigen::Vector3d velocity = Eigen::Vector3d::Zero();  // [m/s]
};

/// The lift / carry / lower displacement profile as a function of time since the script started.
class CarryScript {
 public:
  CarryScript() = default;
  CarryScript(const ScriptConfig& cfg, const ScriptVariation& var);
  ScriptTarget at(double t) const;
  double duration() const;             // time at which kStageDone begins [s]
  double stageStart(int stage) const;  // start of stage kStageLift..kStageDone [s]
  const ScriptConfig& config() const { return cfg_; }
  const ScriptVariation& variation() const { return var_; }

 private:
  ScriptConfig cfg_;
  ScriptVariation var_;
};

/// Minimum-jerk profile: s(tau) and ds/dtau for tau in [0, 1] (clamped outside; util/minimum_jerk.hpp).
using cocarry::minimumJerk;
using cocarry::minimumJerkRate;

/// The spring-damper law of a person's hand (see the header comment).
inline Eigen::Vector3d personForce(double stiffness, double damping, const Eigen::Vector3d& target_pos,
                                   const Eigen::Vector3d& target_vel, const Eigen::Vector3d& pos,
                                   const Eigen::Vector3d& vel, double feedforward_up) {
  return stiffness * (target_pos - pos) + damping * (target_vel - vel) + Eigen::Vector3d(0, 0, feedforward_up);
}

/// Deterministic random numbers (same sequence on every platform: mt19937_64's output is fixed by the standard;
/// the uniform and Gaussian transforms are our own, not the library's implementation-defined distributions).
class Rng {
 public:
  explicit Rng(std::uint64_t seed);
  double uniform();  // [0, 1)
  double uniform(double lo, double hi);
  double gaussian();  // standard normal (Box-Muller, pairs cached)

 private:
  std::mt19937_64 engine_;
  bool has_spare_ = false;
  double spare_ = 0.0;
};

}  // namespace cocarry::sim
