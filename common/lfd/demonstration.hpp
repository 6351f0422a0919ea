#pragma once
// One demonstration of the co-carrying task as the learner sees it: the flange trajectory in the task frame, the
// demonstrator's handle force and (if logged) the observer's external-force estimate, sampled at the robot state
// rate. Built from time-stamped records (whatever transport they came from: a log file or the live bus).
#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

#include "cocarry/model/wmm_kinematics.hpp"
#include "cocarry/util/parse.hpp"

namespace cocarry::lfd {

struct DemoSample {
  double t = 0.0;                                    ///< [s] since the first state of the source
  Eigen::Vector3d x = Eigen::Vector3d::Zero();       ///< flange position, task frame [m]
  Eigen::Vector3d xdot = Eigen::Vector3d::Zero();    ///< flange velocity, task frame [m/s]
  Eigen::Vector3d f_demo = Eigen::Vector3d::Zero();  ///< demonstrator's handle force, task frame [N] (ZOH)
  Eigen::Vector3d f_ext = Eigen::Vector3d::Zero();   ///< wrench-estimate force, task frame [N] (ZOH; 0 if none)
};

struct Demonstration {
  std::string source;               ///< log file basename (or "live-N")
  std::vector<DemoSample> samples;  ///< increasing t
  bool has_f_ext = false;           ///< a wrench estimate was available for the samples
};

/// One robot state: time stamp, sequence number, flange position (ee_pose_task) and, if available, the flange
/// velocity computed from the Jacobian (J.topRows<3>() * qd).
struct StateRecord {
  std::int64_t utime = 0;  ///< [us]
  std::int64_t seq = -1;
  Eigen::Vector3d x = Eigen::Vector3d::Zero();
  Eigen::Vector3d xdot = Eigen::Vector3d::Zero();
  bool has_xdot = false;
};

/// One force reading (DEMO_HANDLE_FT or WRENCH_ESTIMATE force), task frame.
struct ForceRecord {
  std::int64_t utime = 0;  ///< [us]
  std::int64_t seq = -1;   ///< sensor seq (DEMO_HANDLE_FT) or state_seq (WRENCH_ESTIMATE)
  Eigen::Vector3d f = Eigen::Vector3d::Zero();
};

enum class VelocitySource {
  Jacobian,          ///< StateRecord::xdot (J(q) * qd); every state must have it
  FiniteDifference,  ///< central differences of the flange position over +-fd_half_window_s
};

struct AssembleOptions {
  VelocitySource velocity = VelocitySource::Jacobian;
  double fd_half_window_s = 0.005;  ///< finite-difference half window [s] (10 ms baseline: noise vs lag)
  /// Samples are kept from the first to the last demonstrator force reading (the demonstrator acts); states
  /// before or after are dropped. Demonstrator force at a state = the latest reading with utime <= the state's
  /// utime (zero-order hold); a state whose latest reading is older than this is dropped (force stream gap) [s].
  double max_force_age_s = 0.05;
};

struct AssembleStats {
  std::size_t states = 0, demo_forces = 0, wrench_forces = 0;
  std::size_t samples = 0;              ///< samples in the demonstration
  std::size_t dropped_stale_force = 0;  ///< states inside the span without a fresh demonstrator force
  std::size_t duplicate_states = 0;     ///< states with a utime not after the previous one (dropped)
  double max_force_gap_s = 0.0;         ///< largest gap between demonstrator force readings [s]
};

/// Sorts the records by utime, matches forces to states (zero-order hold), computes velocities, and returns the
/// demonstration. Throws InputError naming `source` when there is no state, no demonstrator force (not a
/// demonstration), no state overlapping the demonstrator's readings, or a state without a Jacobian velocity when
/// VelocitySource::Jacobian is asked for.
Demonstration assembleDemonstration(const std::string& source, std::vector<StateRecord> states,
                                    std::vector<ForceRecord> demo_forces, std::vector<ForceRecord> wrench_forces,
                                    const AssembleOptions& options = {}, AssembleStats* stats = nullptr);

/// Flange position and velocity from the robot's joint state (WmmKinematics from the URDF).
class FlangeKinematics {
 public:
  explicit FlangeKinematics(const RobotModel& model);
  /// Flange velocity in the task frame: J.topRows<3>() * qd (11 WMM rates: wheels, then arm joints).
  Eigen::Vector3d velocity(const PlatformPose& pose, const Vector11d& q, const Vector11d& qd);
  /// Flange position from forward kinematics (for checks).
  Eigen::Vector3d position(const PlatformPose& pose, const Vector11d& q);
  const WmmKinematics& kinematics() const { return kin_; }

 private:
  WmmKinematics kin_;
  WmmState state_;
};

}  // namespace cocarry::lfd
