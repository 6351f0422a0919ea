#pragma once
// The goal a carry heads for, as the reproduction uses it: observations from perception (GOAL, goal_t) filtered into
// a smoothly moving goal, their freshness (silence rules), and whether a goal can be reached at all.
//
//  - Freshness: no valid observation for stale_s (1 s) -> kStale: the last goal is kept and flagged; for lost_s
//    (5 s) -> kLost: the carry stops and the robot holds.
//  - Re-targeting: the goal handed to the TP-GMM's goal frame follows the observations through a critically damped
//    second-order filter (time constant tau_s): a goal jump moves the goal frame, hence the product's components and
//    the GMR velocity, continuously (no velocity step), and the ~1 cm detector noise is low-passed.
//  - Reachability (refusal, with a reason): beyond the base's travel from the carry start, a placing height beyond
//    the arm's range about the start height, inside or behind (the straight carry crosses) a modelled circular
//    obstacle, or a payload beyond the arm's capability.
//  - Holding on a lost goal: GoalHoldPolicy wraps the reproduction and ramps the carry to rest.
// Library code: no LCM (the controller converts goal_t into GoalObservation).
#include <Eigen/Core>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "cocarry/control/whole_body_controller.hpp"
#include "cocarry/model/arm_kinematics.hpp"

namespace cocarry {

struct GoalObservation {
  int64_t utime = 0;                                   // observation time [us]
  Eigen::Vector3d position = Eigen::Vector3d::Zero();  // placing point, task frame [m]
  double heading = 0.0;                                // final heading [rad], if heading_known
  bool heading_known = false;
  bool valid = false;
};

struct CircleObstacle {
  Eigen::Vector2d centre = Eigen::Vector2d::Zero();  // task frame [m]
  double radius = 0.0;                               // including the robot's and the object's clearance [m]
};

/// "x,y,r" [m] (a command-line option's text) -> obstacle; InputError naming the text if malformed or r <= 0.
CircleObstacle parseObstacle(const std::string& text);

struct GoalTrackerOptions {
  double stale_s = 1.0;                    // no valid observation for this long: keep the last goal, flag it [s]
  double lost_s = 5.0;                     // no valid observation for this long: stop the carry and hold [s]
  double tau_s = 0.4;                      // re-targeting filter time constant (critically damped) [s]
  double max_base_travel_m = 3.0;          // farthest planar goal from the carry start [m]
  double max_height_offset_m = 0.10;       // placing surface at most this above/below the start height [m]
  double max_payload_kg = kMaxObjectMass;  // heaviest payload the system takes at all (util/limits.hpp) [kg]
  // Arm capability with the payload at the goal: refused when holding the robot's share of it at the placing height
  // needs a joint torque beyond this fraction of its limit (GoalLoad::hold). The margin is the reproduction's
  // capacity rule's (--repro-capacity-ratio 0.95): a goal that would raise capacity_exceeded at rest is refused.
  double max_torque_ratio = 0.95;  // [-]
  // Fraction of the payload's weight the robot holds (the partner holds the rest): 0.5 for a box carried by its two
  // ends with its centre of mass between them [-].
  double payload_share = 0.5;
  std::vector<CircleObstacle> obstacles;  // modelled obstacles
  void validate() const;                  // throws InputError naming the option
};

enum class GoalFreshness { kNone, kFresh, kStale, kLost };
const char* goalFreshnessName(GoalFreshness f);  // "none", "fresh", "stale", "lost"

/// The kind of a refusal (codes as task_status_t GOAL_REASON_*).
enum class GoalRefusalKind : int { kNone = 0, kNotFinite = 1, kTravel = 2, kHeight = 3, kPayload = 4, kObstacle = 5 };

/// The largest |tau_i| / limit_i of the arm holding itself, its tool and a load at the tool, and that joint.
struct HoldTorque {
  double ratio = 0.0;  // [-]
  int joint = -1;      // arm joint index 0..6
};

/// What the arm must supply to hold still (gravity of the arm, the tool and `load_kg` at the tool frame) with the
/// flange moved `dz` along the arm base's vertical from configuration q: q is moved by damped least squares on the
/// flange's linear Jacobian (orientation free) in steps of at most 2 cm, so a placing height within the tracker's
/// +-10 cm is reached to millimetres. `damping` [m] regularises the step near a singularity.
HoldTorque holdTorqueAtHeight(const ArmKinematics& arm, const Vector7d& q, double load_kg, double dz,
                              double damping = 1e-3);

/// What the goal check knows of the load: the payload mass (for the system's mass limit) and, where the caller has
/// the robot's configuration and model, the hold torque at a placing height dz above the start [m] (empty: the
/// capability is not judged).
struct GoalLoad {
  double payload_kg = 0.0;  // [kg]
  std::function<HoldTorque(double dz)> hold;
};

/// Why a goal is refused; empty if it is reachable. `kind` (if given) receives the kind.
std::string goalRefusal(const Eigen::Vector3d& start, const Eigen::Vector3d& goal, const GoalLoad& load,
                        const GoalTrackerOptions& o, GoalRefusalKind* kind = nullptr);

/// Re-targeting a position-driven TP carry: the start frame that puts the current position x on the straight
/// start -> goal line at the progress it had on the old one, s' = (x - phi g') / (1 - phi), phi = the progress of x
/// along start -> old_goal (>= 0). A demonstration from s' to g' passes x at that phase, so the product's
/// components surround x again (a moved goal frame alone leaves x off the new path, where the goal frame's thin
/// components give no usable velocity). From phi >= max_progress on, the start is returned unchanged: there the
/// goal frame dominates and s' would amplify the goal's motion by phi / (1 - phi).
Eigen::Vector2d reanchorStart(const Eigen::Vector2d& start, const Eigen::Vector2d& old_goal,
                              const Eigen::Vector2d& new_goal, const Eigen::Vector2d& x, double max_progress = 0.8);

class GoalTracker {
 public:
  explicit GoalTracker(const GoalTrackerOptions& o);
  /// An observation received at now_us [us] (receipt time on the node's clock: the silence rules are about what
  /// the controller has, not about the detector's latency). Invalid observations do not refresh the goal.
  void observe(const GoalObservation& g, int64_t now_us);
  /// Forgets the goal: the next observation is taken as it is (as the first).
  void reset() { has_ = false; }
  /// Advances the filter to time now_us [us] (call every control tick) and returns the freshness.
  GoalFreshness update(int64_t now_us);
  bool hasGoal() const { return has_; }
  /// The filtered goal (what the goal frame uses) and its rate [m, m/s].
  const Eigen::Vector3d& goal() const { return x_; }
  const Eigen::Vector3d& goalRate() const { return v_; }
  /// The latest valid observation [m].
  const Eigen::Vector3d& observed() const { return target_; }
  double heading() const { return heading_; }
  bool headingKnown() const { return heading_known_; }
  /// Seconds since the latest valid observation (0 before any).
  double silenceS(int64_t now_us) const;

 private:
  GoalTrackerOptions o_;
  bool has_ = false;
  Eigen::Vector3d target_ = Eigen::Vector3d::Zero(), x_ = Eigen::Vector3d::Zero(), v_ = Eigen::Vector3d::Zero();
  double heading_ = 0.0;
  bool heading_known_ = false;
  int64_t last_valid_us_ = 0, last_update_us_ = -1;  // [us]
};

/// Stops the carry and holds while the goal is lost (or refused), without a velocity step: while holding in
/// `hold_stage`, the inner policy's feed-forward velocity is scaled by a factor ramped linearly to 0 over ramp_s
/// (deceleration |v| / ramp_s), and back to 1 when released. The inner policy runs on a clock advanced at that factor
/// (tau' = factor), so its stage time stands still while held: a long hold does not run the carry into its time-out,
/// and a resumed carry continues where it stopped. The force offset and compliant axes pass unchanged (the object
/// stays supported). Other stages are not held.
/// The start gate: while it is closed (a TP carry with no usable goal yet: none seen, or the one seen refused) the
/// task does not begin: the output is the idle stage (no feed-forward, no compliant axis: the flange holds where it
/// is), so a refused goal moves nothing. Once open the task has begun; closing it later does not undo that (the
/// carry's hold does).
class GoalHoldPolicy final : public TaskPolicy {
 public:
  GoalHoldPolicy(std::shared_ptr<TaskPolicy> inner, int hold_stage, double ramp_s);  // ramp_s > 0, else InputError
  void setStartGate(bool open) { gate_ = open; }
  bool begun() const { return begun_; }
  void setHold(bool hold) { hold_ = hold; }
  bool holdRequested() const { return hold_; }
  double factor() const { return factor_; }  // 1 running, 0 held [-]
  void start(const PolicyInput& in) override;
  PolicyOutput update(const PolicyInput& in) override;

 private:
  std::shared_ptr<TaskPolicy> inner_;
  int hold_stage_;
  double ramp_s_;
  void begin(const PolicyInput& in);
  bool hold_ = false;
  bool gate_ = true, begun_ = false;
  double factor_ = 1.0, tau_ = 0.0, last_t_ = 0.0;
  int last_stage_ = -1;
};

}  // namespace cocarry
