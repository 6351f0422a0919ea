#pragma once
// The simulated wheeled mobile manipulator: a Bullet Featherstone multibody built from the project URDF.
//
// Model (see docs in plant.cpp for the details):
// - Kinematic planar base: virtual prismatic x, prismatic y and revolute yaw joints from the world; the yaw link
//   is the platform (platform_link + wheels + arm base_link lumped with the parallel-axis theorem). The base
//   joints are driven by strong velocity motors so that the pose follows WmmKinematics::integratePlatform of the
//   commanded wheel rates exactly (pure rolling, no slip); the double-precision pose is authoritative and written
//   back into Bullet after every step. Wheel angles are integrated from the commanded wheel rates.
// - 7 arm joints, velocity controlled by btMultiBodyJointMotor with max impulse = URDF effort x dt, so a load
//   beyond a joint's limit saturates it. Measured torque = motor impulse / dt (torque the motor supplies, the
//   sign convention of ArmKinematics::gravityTorques). Tool bodies (F/T sensor, gripper) lumped into the last link.
// - Each link's inertia is rotated to its principal axes and the Bullet link frame rotated with it.
// - Objects: a box (user-carried object) or a compact payload (a floating-base btMultiBody), held at the tool frame by
//   a btMultiBodyFixedConstraint (rigid grasp) or a pivot, attach / release at run time.
// - Ground contact: the arm links and the object collide with the ground plane (Dantzig solver: compliant contact
//   rows, contact_stiffness); GroundTruth reports the contact wrenches. No self- or arm-platform collision.
// - Sensors: a tool-compensated ATI Axia80 at ft_sensor_link (the wrench the object and the people exert on the
//   tool, at the sensor origin, in the task frame, plus Gaussian noise) and a demonstrator-handle force sensor.
#include <Eigen/Geometry>
#include <array>
#include <cstdint>
#include <memory>
#include <string>

#include "cocarry/model/wmm_kinematics.hpp"
#include "cocarry/sim/people.hpp"
#include "cocarry/util/limits.hpp"
#include "cocarry/util/parse.hpp"  // InputError

namespace cocarry::sim {

using Vector3d = Eigen::Vector3d;

struct ObjectConfig {
  double length = 0.6;         // [m] along the platform's +x at grasp time; grasped at its near end
  double width = 0.10;         // [m]
  double height = 0.05;        // [m]
  double payload_size = 0.05;  // [m] edge of the compact payload cube (centred at the tool frame)
  // The carried box is held at a pivot (ball joint at the tool point: forces only, no moments), as by a handle; a
  // rigid grasp passes the user's lever (0.6 m x their lifting force) to the 16 N m wrist. The compact payload is
  // always held rigidly (centred at the tool point, it exerts no moment anyway).
  bool pivot_grasp = true;
  void validate() const;
};

/// Paper's q0 = [0,0,0,0, 0,44,0,101,0,-55,0] deg (wheel angles, then arm joints).
Vector11d paperQ0();

/// Bullet constraint solver. Dantzig: btMultiBodyMLCPConstraintSolver with btDantzigSolver, a direct boxed-LCP
/// solve of the ~20 constraint rows (exact statics, no drift under a held load, and at this size faster than PGS);
/// it falls back to PGS if the LCP fails (counted in PlantSample::solver_fallbacks). PGS: Bullet's projected
/// Gauss-Seidel btMultiBodyConstraintSolver with solver_iterations (an iterative solve: with 50 iterations a held
/// 1 kg payload drifts joint 6 by about 1e-3 rad/s).
enum class SolverType { Dantzig, PGS };

/// Heaviest object the plant attaches [kg]: util/limits.hpp's.
using cocarry::kMaxObjectMass;

struct PlantConfig {
  std::string urdf = defaultUrdfPath();
  double dt = kControlDt;  // [s]
  SolverType solver = SolverType::Dantzig;
  int solver_iterations = 50;      // PGS iterations (also the Dantzig solver's fallback)
  Vector11d q_init = paperQ0();    // [rad] wheels FL, FR, RL, RR then arm q1..q7
  PlatformPose pose_init;          // [m, m, rad] task frame
  double hold_kp = 20.0;           // [1/s] hold mode: v = hold_kp (q_hold - q)
  double max_wheel_accel = 100.0;  // [rad/s^2] wheel-rate change limit of the base drives (7.6 m/s^2 at r = 0.076 m):
                                   // from task speed (~1 rad/s) a watchdog hold stops the wheels within 50 + 10 ms
  // Axia80 noise (std per axis). Order of the sensor's published resolution (~0.1 N, ~0.005 N m class);
  // not a datasheet value.
  double ft_force_noise = 0.05;      // [N]
  double ft_torque_noise = 0.002;    // [N m]
  double handle_force_noise = 0.05;  // [N] demonstrator handle sensor
  // Pivot encoder (a two-axis angle sensor on the handle's ball joint: hardware the user fits, docs/partner.md):
  // std per angle [rad]. A 12-bit encoder's quantisation (2 pi / 4096 / sqrt(12)) is 4.4e-4 rad.
  double pivot_encoder_noise = 5e-4;  // [rad]
  std::uint64_t seed = 1;             // sensor noise seed
  double platform_motor_force = 1e5;  // [N, N m] max force / torque of the virtual base motors ("strong")
  double gravity = kGravity;          // [m/s^2] along -z
  // [N/m] per contact point between the ground and an arm link or the object (Dantzig solver: the compliance that
  // makes a resting contact determinate; a hard floor under a gripper pad: 30 N sink it by 0.03 mm).
  double contact_stiffness = 5e4;
  ObjectConfig object;
  ScriptConfig script;
  PeopleConfig people;
  PartnerConfig partner;  // scheduled partner behaviours (none: today's partner)
  /// Throws InputError naming the first bad field and its value.
  void validate() const;
};

struct PlantInput {
  Vector11d v_ref = Vector11d::Zero();  // [rad/s] wheel rates FL, FR, RL, RR, arm q1..q7
  bool hold = false;                    // watchdog: wheels stop, arm holds the positions latched at hold start
};

struct GroundTruth {
  Vector6d wrench_flange = Vector6d::Zero();       // external wrench on the robot (object + demonstrator) at the
                                                   // flange origin, task frame [N; N m]
  Vector6d wrench_tool = Vector6d::Zero();         // the same wrench at the tool point
  Vector6d object_wrench_tool = Vector6d::Zero();  // the object's share only (grasp constraint), at the tool
  Vector3d demonstrator_force = Vector3d::Zero();  // force the demonstrator applies at the tool [N]
  Vector3d user_force = Vector3d::Zero();          // force the user applies at the object's far end [N]
  Vector3d user_target = Vector3d::Zero(), user_target_vel = Vector3d::Zero();
  Vector3d user_hand = Vector3d::Zero(), user_hand_vel = Vector3d::Zero();  // object's far end
  Vector3d demonstrator_target = Vector3d::Zero(), demonstrator_target_vel = Vector3d::Zero();
  Vector3d tool_pos = Vector3d::Zero(), tool_vel = Vector3d::Zero();  // tool point, task frame
  Eigen::Isometry3d object_pose = Eigen::Isometry3d::Identity();      // object COM frame (if present)
  // Ground contact, from the contact points' impulses of the last solve (the task frame; force first, then its
  // moment about the task-frame origin): what the ground exerts on each arm link (index i: the link joint i + 1
  // moves, the tool bodies included in the last) and on the object (held or not). Zero without contact.
  std::array<Vector6d, kNumArmJoints> ground_wrench_link = {Vector6d::Zero(), Vector6d::Zero(), Vector6d::Zero(),
                                                            Vector6d::Zero(), Vector6d::Zero(), Vector6d::Zero(),
                                                            Vector6d::Zero()};
  Vector6d ground_wrench_object = Vector6d::Zero();
  int ground_contact_points = 0;  // contact points between the ground and the robot or the object
  double payload_kg = 0.0;        // mass of the attached object (0 when none)
  bool attached = false;          // grasp constraint active
  bool object_present = false;    // an object body exists (held or released)
  bool user_active = false, demonstrator_active = false;
  People people = People::None;
  int stage = kStageIdle;    // script stage (util/vocabulary.hpp Stage)
  double script_time = 0.0;  // [s] since startScript
  // The partner (the user at the far end): total force on the far end (hand law and behaviour; = user_force), the
  // behaviour active now (the latest started; None when none is) and its start, and whether they hold their end.
  Vector3d partner_force = Vector3d::Zero();
  PartnerKind partner_behaviour = PartnerKind::None;
  double partner_behaviour_start = -1.0;  // [s] plant time; < 0 when none is active
  bool partner_grasping = false;
};

struct PlantSample {
  double time = 0.0;                              // [s]
  Vector11d q = Vector11d::Zero();                // wheel angles (integrated commands) + arm joints [rad]
  Vector11d qd = Vector11d::Zero();               // wheel rates (commanded) + arm joint rates [rad/s]
  PlatformPose pose;                              // task frame
  Vector3d twist = Vector3d::Zero();              // platform [xdot, ydot, yawdot] over the last step, task frame
  Vector7d tau_measured = Vector7d::Zero();       // motor torque [N m]
  Vector7d tau_limit = Vector7d::Zero();          // effort limits [N m]
  std::array<bool, kNumArmJoints> saturated{};    // |tau| >= 0.999 limit
  Vector6d ft_wrist = Vector6d::Zero();           // Axia80 reading at the sensor origin, task frame, noisy
  Vector3d demo_handle_force = Vector3d::Zero();  // demonstrator handle sensor, task frame, noisy
  // Pivot encoder: azimuth atan2(a_y, a_x) and elevation asin(a_z) [rad] of the held box's long axis a (near end ->
  // far end) in the tool frame, noisy; valid while a box hangs on the pivot grasp.
  Eigen::Vector2d pivot_encoder = Eigen::Vector2d::Zero();
  bool pivot_encoder_valid = false;
  Eigen::Isometry3d flange_world = Eigen::Isometry3d::Identity();  // from the simulated bodies
  Eigen::Isometry3d tool_world = Eigen::Isometry3d::Identity();
  bool hold_active = false;
  std::uint64_t nonfinite_inputs = 0;  // steps whose v_ref had NaN/inf (treated as hold)
  std::uint64_t clamped_inputs = 0;    // steps where v_ref exceeded a velocity limit (clamped)
  std::uint64_t steps = 0;
  int solver_fallbacks = 0;  // MLCP solves that fell back to PGS (Dantzig solver only)
  GroundTruth truth;
};

class Plant {
 public:
  explicit Plant(const PlantConfig& cfg);
  ~Plant();
  Plant(const Plant&) = delete;
  Plant& operator=(const Plant&) = delete;

  /// Advances the simulation by one dt.
  void step(const PlantInput& in);
  const PlantSample& sample() const;

  /// Grasps a new object at the tool frame (any previous object is removed). with_user: the box of
  /// ObjectConfig's size held at its near end, the user holding its far end (holding still until a script
  /// moves them); otherwise a compact payload centred at the tool frame (static load = weight at the tool point).
  /// mass 0 removes the object. Throws InputError for a mass outside [0, kMaxObjectMass].
  void attachObject(double mass_kg, bool with_user);
  /// Opens the grasp (the object falls or stays held by the user). No-op when nothing is attached.
  void releaseObject();
  /// Starts the carry script for `mode` from the current tool point and object far end; `seed` draws this
  /// demonstration's variation (PeopleConfig amplitudes).
  void startScript(People mode, std::uint64_t seed);
  /// Stops both people (they let go).
  void stopScript();
  /// Starts a partner behaviour now (its stage and at_s are ignored). Throws InputError for an invalid one.
  void startPartnerBehaviour(const PartnerBehaviour& b);

  const PlantConfig& config() const;
  const WmmKinematics& kinematics() const;
  /// Number of Bullet links (virtual base joints included) and their masses: for tests and reports.
  int numBulletLinks() const;
  double totalArmMass() const;  // arm links + tool bodies in the simulation [kg]

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace cocarry::sim
