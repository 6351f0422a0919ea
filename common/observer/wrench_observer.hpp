#pragma once
// End-effector wrench observer (no LCM).
//
// Which observer: a filtered static-inverse disturbance observer. The joint-torque residual
//   r = tau_g(q) - tau_measured          (tau_g: the model's gravity torques of arm + tool, from the URDF)
// is the torque external loads cause (at rest, tau_measured = tau_g - J_m^T F_ext). The flange wrench is
//   F_ext = (J_m^T)^+ r = (J_m J_m^T + lambda^2 I)^-1 J_m r      (6x7 arm Jacobian; lambda = 0 away from
//   singularities, rising smoothly near them as in model/pseudoinverse.hpp)
// rotated into the task frame, then low-pass filtered (first order, cut-off `cutoff_hz`, exact discretisation).
// Inertial and Coriolis torques are not modelled: they are small at the hand-guiding speeds of the task
// (< 0.1 m/s, < 1 m/s^2); their effect is measured against ground truth in the tests (RMS during motion).
// The part of r that no flange wrench explains (||r - J^T F||) is reported as the residual norm.
#include "cocarry/model/robot_state.hpp"
#include "cocarry/util/limits.hpp"

namespace cocarry {

struct ObserverParams {
  double cutoff_hz = 20.0;           // low-pass cut-off [Hz]
  double dt = kControlDt;            // sample period [s]: the plant's step
  double damping = 0.02;             // lambda_max of the damped pseudoinverse (see model/pseudoinverse.hpp)
  double singular_threshold = 0.02;  // smallest singular value of J_m below which damping starts
  bool include_tool = true;          // the tool (sensor, gripper) is part of the model, not an external load
  double g = kGravity;               // [m/s^2]: the plant's gravity
  void validate() const;
};

struct WrenchEstimate {
  int64_t utime = 0;
  int64_t state_seq = -1;
  Vector6d wrench = Vector6d::Zero();  // [N, N m] force on the flange and torque about it, task frame
  double residual_norm = 0;            // [N m]
  bool valid = false;                  // true once the filter has run for 5 time constants
};

class WrenchObserver {
 public:
  WrenchObserver(const WmmKinematics& kin, const ObserverParams& p);
  const WrenchEstimate& update(const RobotStateData& s);
  /// The instantaneous (unfiltered) wrench for a state: exposed for tests.
  Vector6d instantaneous(const RobotStateData& s, double* residual = nullptr) const;
  void reset();
  const WrenchEstimate& estimate() const { return est_; }

 private:
  const WmmKinematics& kin_;
  ObserverParams p_;
  double alpha_;  // filter coefficient
  int64_t samples_ = 0;
  int64_t warmup_samples_;
  WrenchEstimate est_;
};

}  // namespace cocarry
