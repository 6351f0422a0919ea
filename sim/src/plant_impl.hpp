#pragma once
// Internal to cocarry_sim: the plant's implementation struct, shared by plant.cpp (construction, stepping, objects),
// plant_model_builder.cpp (the Bullet model from the URDF), plant_people.cpp (the simulated people) and
// plant_sensors.cpp (the state, the F/T and contact readouts). The modelling notes are at the top of plant.cpp.
#include <BulletDynamics/Featherstone/btMultiBody.h>
#include <BulletDynamics/Featherstone/btMultiBodyConstraintSolver.h>
#include <BulletDynamics/Featherstone/btMultiBodyDynamicsWorld.h>
#include <BulletDynamics/Featherstone/btMultiBodyFixedConstraint.h>
#include <BulletDynamics/Featherstone/btMultiBodyJointLimitConstraint.h>
#include <BulletDynamics/Featherstone/btMultiBodyJointMotor.h>
#include <BulletDynamics/Featherstone/btMultiBodyLinkCollider.h>
#include <BulletDynamics/Featherstone/btMultiBodyMLCPConstraintSolver.h>
#include <BulletDynamics/Featherstone/btMultiBodyPoint2Point.h>
#include <BulletDynamics/MLCPSolvers/btDantzigSolver.h>
#include <btBulletDynamicsCommon.h>
#include <urdf_model/pose.h>

#include <array>
#include <memory>
#include <utility>
#include <vector>

#include "cocarry/sim/plant.hpp"

namespace cocarry::sim {
namespace plant_internal {

constexpr int kLinkX = 0, kLinkY = 1, kLinkYaw = 2, kFirstArmLink = 3;
constexpr int kNumLinks = kFirstArmLink + kNumArmJoints;
constexpr int kLastLink = kNumLinks - 1;
constexpr int kGroupRobot = 1 << 6, kGroupObject = 1 << 7, kGroupGround = 1 << 8, kGroupArm = 1 << 9;
constexpr double kVirtualMass = 1.0, kVirtualInertia = 0.01;

inline btVector3 bt(const Eigen::Vector3d& v) {
  return btVector3(btScalar(v.x()), btScalar(v.y()), btScalar(v.z()));
}
inline btMatrix3x3 bt(const Eigen::Matrix3d& r) {
  return btMatrix3x3(btScalar(r(0, 0)), btScalar(r(0, 1)), btScalar(r(0, 2)), btScalar(r(1, 0)), btScalar(r(1, 1)),
                     btScalar(r(1, 2)), btScalar(r(2, 0)), btScalar(r(2, 1)), btScalar(r(2, 2)));
}
inline btQuaternion btQuat(const Eigen::Matrix3d& r) {
  const Eigen::Quaterniond q = Eigen::Quaterniond(r).normalized();
  return btQuaternion(btScalar(q.x()), btScalar(q.y()), btScalar(q.z()), btScalar(q.w()));
}
inline btTransform bt(const Eigen::Isometry3d& t) {
  return btTransform(bt(Eigen::Matrix3d(t.linear())), bt(Eigen::Vector3d(t.translation())));
}
inline Eigen::Vector3d eig(const btVector3& v) {
  return Eigen::Vector3d(v.x(), v.y(), v.z());
}
inline Eigen::Matrix3d eig(const btMatrix3x3& m) {
  Eigen::Matrix3d r;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) r(i, j) = m[i][j];
  return r;
}
inline Eigen::Isometry3d eig(const btTransform& t) {
  Eigen::Isometry3d out = Eigen::Isometry3d::Identity();
  out.linear() = eig(t.getBasis());
  out.translation() = eig(t.getOrigin());
  return out;
}
inline Eigen::Isometry3d toIso(const urdf::Pose& p) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() =
      Eigen::Quaterniond(p.rotation.w, p.rotation.x, p.rotation.y, p.rotation.z).normalized().toRotationMatrix();
  t.translation() = Eigen::Vector3d(p.position.x, p.position.y, p.position.z);
  return t;
}

}  // namespace plant_internal
using namespace plant_internal;  // NOLINT: private header of the plant's own files

struct Plant::Impl {
  PlantConfig cfg;
  RobotModel model;
  WmmKinematics kin;
  Rng noise;
  Rng encoder_noise;  // its own stream: the other sensors' noise is the same with or without the encoder

  // Bullet world (declaration order = construction order; the destructor tears down explicitly).
  std::unique_ptr<btDefaultCollisionConfiguration> collision_config;
  std::unique_ptr<btCollisionDispatcher> dispatcher;
  std::unique_ptr<btDbvtBroadphase> broadphase;
  std::unique_ptr<btDantzigSolver> mlcp;
  std::unique_ptr<btMultiBodyConstraintSolver> solver;
  std::unique_ptr<btMultiBodyDynamicsWorld> world;
  std::unique_ptr<btMultiBody> mb;
  std::vector<std::unique_ptr<btCollisionShape>> shapes;
  std::vector<std::unique_ptr<btMultiBodyLinkCollider>> colliders;
  std::array<std::unique_ptr<btMultiBodyJointMotor>, kNumLinks> motors;
  std::vector<std::unique_ptr<btMultiBodyJointLimitConstraint>> limits;
  std::unique_ptr<btCollisionShape> ground_shape;
  std::unique_ptr<btRigidBody> ground;

  std::unique_ptr<btCollisionShape> object_shape;
  std::unique_ptr<btMultiBody> object;  // a floating base without links (see "Object" in plant.cpp)
  std::unique_ptr<btMultiBodyLinkCollider> object_collider;
  std::unique_ptr<btMultiBodyConstraint> grasp;
  btMultiBodyFixedConstraint* grasp_fixed = nullptr;
  Eigen::Vector4d last_wheel_rates = Eigen::Vector4d::Zero();  // the grasp, when rigid (angular rows too)
  double object_mass = 0.0;
  bool object_is_box = false;
  Eigen::Matrix3d grasp_axes_pre = Eigen::Matrix3d::Identity();  // angular row axes used in the last solve

  std::array<Eigen::Isometry3d, kNumLinks> link_from_com;  // Bullet COM frame in the URDF link frame
  double arm_mass = 0.0;
  std::array<double, kNumLinks> joint_damping{};

  // State not held by Bullet.
  double time = 0.0;
  PlatformPose pose;
  Eigen::Vector4d wheel_angles = Eigen::Vector4d::Zero();
  bool holding = false;
  Vector7d q_hold = Vector7d::Zero();
  PlantSample s;

  // People.
  People people = People::None;
  bool user_active = false, demo_active = false, script_running = false;
  double script_start = 0.0;
  CarryScript script;
  Vector3d user_start = Vector3d::Zero(), demo_start = Vector3d::Zero(), user_idle_target = Vector3d::Zero();
  // People::UserFollowing: far end minus tool at the start, and the tool's recent motion (ring buffer, oldest at
  // follow_head) the user reacts to.
  Vector3d follow_offset = Vector3d::Zero();
  std::vector<std::pair<Vector3d, Vector3d>> follow_history;
  size_t follow_head = 0;

  // Construction, objects and stepping: plant.cpp; build(): plant_model_builder.cpp.
  explicit Impl(const PlantConfig& c);

  ~Impl();

  void build();

  void setPlatformJoints(const PlatformPose& p, const Eigen::Vector3d& rate) {
    mb->setJointPos(kLinkX, btScalar(p.x));
    mb->setJointPos(kLinkY, btScalar(p.y));
    mb->setJointPos(kLinkYaw, btScalar(p.yaw));
    mb->setJointVel(kLinkX, btScalar(rate.x()));
    mb->setJointVel(kLinkY, btScalar(rate.y()));
    mb->setJointVel(kLinkYaw, btScalar(rate.z()));
  }

  void updateTransforms() {
    btAlignedObjectArray<btQuaternion> world_to_local;
    btAlignedObjectArray<btVector3> local_origin;
    mb->forwardKinematics(world_to_local, local_origin);
    mb->updateCollisionObjectWorldTransforms(world_to_local, local_origin);
  }

  // World pose of the Bullet COM frame of link i.
  Eigen::Isometry3d comWorld(int i) const {
    Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
    t.linear() = eig(mb->localFrameToWorld(i, btMatrix3x3::getIdentity()));
    t.translation() = eig(mb->localPosToWorld(i, btVector3(0, 0, 0)));
    return t;
  }

  // World angular and COM linear velocity of every link.
  void linkVelocities(std::array<Vector3d, kNumLinks>& w, std::array<Vector3d, kNumLinks>& v) const {
    btAlignedObjectArray<btVector3> omega, vel;
    omega.resize(kNumLinks + 1);
    vel.resize(kNumLinks + 1);
    mb->compTreeLinkVelocities(&omega[0], &vel[0]);
    for (int i = 0; i < kNumLinks; ++i) {
      const Eigen::Matrix3d r = eig(mb->localFrameToWorld(i, btMatrix3x3::getIdentity()));
      w[i] = r * eig(omega[i + 1]);
      v[i] = r * eig(vel[i + 1]);
    }
  }

  Eigen::Isometry3d lastLinkWorld() const { return comWorld(kLastLink) * link_from_com[kLastLink].inverse(); }

  Vector7d armPositions() const {
    Vector7d q;
    for (int i = 0; i < kNumArmJoints; ++i) q[i] = mb->getJointPos(kFirstArmLink + i);
    return q;
  }

  const btCollisionObject* objectCollisionObject() const { return object_collider.get(); }

  btTransform objectWorld() const { return object->getBaseWorldTransform(); }
  Vector3d objectFarEnd() const { return eig(objectWorld() * btVector3(btScalar(cfg.object.length / 2), 0, 0)); }
  Vector3d objectFarEndVel() const {
    const btVector3 rel = objectWorld().getBasis() * btVector3(btScalar(cfg.object.length / 2), 0, 0);
    return eig(object->getBaseVel() + object->getBaseOmega().cross(rel));
  }

  void removeObject();

  void attach(double mass, bool with_user);

  void release();

  // The people's script (plant_people.cpp).
  void start(People mode, std::uint64_t seed);

  void resetFollow();

  /// The tool's position and velocity user_follow_delay ago (the start values until that much has passed).
  std::pair<Vector3d, Vector3d> followSample();

  void stop();

  // Partner behaviours (plant_people.cpp): the scheduled ones of cfg.partner (pending until their stage time) and
  // those started at run time.
  struct PartnerState {
    PartnerBehaviour b;
    double start = -1;  // [s] plant time, < 0 pending
    bool scheduled = false;
    Vector3d from = Vector3d::Zero();      // stop: frozen target; lead: start target; release: far end at re-grasp
    Vector3d lead_end = Vector3d::Zero();  // lead: end of the carry motion
    double lead_carry_s = 0, lead_pause_s = 0, lead_lower_s = 0, lead_drop = 0;
    bool regrasped = false;
    // release with re-grasp: the swing back up (PeopleConfig::regrasp_peak_rate) from the angle the end hung at
    Vector3d regrasp_axis = Vector3d::UnitY();
    double regrasp_angle = 0, regrasp_s = 0;
    // stop, a following partner's walk-on (PeopleConfig::walk_on_step_m): the way on, the lead, the tool where the
    // robot stood as the walk-on began, and when the lead began to blend out (< 0 not yet)
    Vector3d walk_dir = Vector3d::UnitX();
    double walk_step = 0;
    Vector3d walk_tool = Vector3d::Zero();
    double walk_out = -1;
    bool walk_set = false;
  };
  std::vector<PartnerState> partner;
  bool partner_lead_hold = false;  // a lead finished: the partner stays at its end point
  Vector3d partner_hold = Vector3d::Zero();
  void startPartner(const PartnerBehaviour& b);
  void activatePartner(PartnerState& ps);
  /// A following partner's walk-on after a stop (PeopleConfig::walk_on_step_m), v [s] after the stop's end: keeps
  /// the hand's target at least the lead on from where they stood.
  void walkOn(PartnerState& ps, double v, Vector3d& target, Vector3d& target_vel);
  /// The partner's behaviours applied to the hand's base target: target and its velocity, the grip scale g, the
  /// added force; also the reported behaviour.
  void partnerModify(Vector3d& target, Vector3d& target_vel, double& grip, Vector3d& extra);
  /// What the partner sees of the robot's task (PeopleConfig seen_*): the plant time each stage was seen to begin
  /// (index kStageLift..kStageLower; < 0 not yet), from the tool's position since the script started.
  double seen_start[kStageDone + 1] = {-1, -1, -1, -1, -1};
  Vector3d seen_origin = Vector3d::Zero();
  double seen_peak_z = 0;
  void updateSeen();
  /// The plant time at which a scheduled behaviour's stage begins on its clock; < 0 not yet.
  double stageStartFor(const PartnerBehaviour& b) const;
  PartnerKind partner_now = PartnerKind::None;
  double partner_now_start = -1;
  bool partner_grasping = true;

  void step(const PlantInput& in);

  // The people's forces (plant_people.cpp).
  Vector3d user_force = Vector3d::Zero(), demo_force = Vector3d::Zero();
  Vector3d user_target = Vector3d::Zero(), user_target_vel = Vector3d::Zero();
  Vector3d demo_target = Vector3d::Zero(), demo_target_vel = Vector3d::Zero();
  int stage = kStageIdle;

  void applyPeople();

  // The readouts (plant_sensors.cpp).
  // Contact forces on the robot's links and on the object from the ground, from the manifolds of the last step: a
  // contact point's impulses act on body 0 along +normal (normal on body 1 pointing to body 0) and +friction
  // directions, and on body 1 opposite.
  void readContacts(GroundTruth& t) const;

  void readState(const Eigen::Vector3d& rate);
};

}  // namespace cocarry::sim
