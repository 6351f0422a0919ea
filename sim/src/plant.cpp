// The Bullet plant. Notes on the modelling choices:
//
// Multibody layout (fixed base at the task-frame origin, 10 links):
//   0 prismatic x, 1 prismatic y (virtual, 1 kg each so no articulated inertia is singular),
//   2 revolute yaw = the platform: platform_link + the four wheels (at q = 0; they are axisymmetric) + the arm's
//     base_link, lumped with the parallel-axis theorem,
//   3..9 the arm joints 1..7; link 9 also carries every body fixed below the last arm link (F/T sensor, gripper).
// Every Bullet link frame sits at the link's COM with its axes along the principal axes of its inertia tensor
// (btMultiBody only stores a diagonal inertia); joint axes, pivot offsets and parent rotations are expressed in
// those frames. Each link has a btMultiBodyLinkCollider (compound of its URDF collision shapes). The arm links
// (3..9) and the object collide with the ground plane and with nothing else (no self-collision, no arm-platform,
// arm-object or object-platform contact); the platform link (kinematic base, wheels included) collides with nothing.
//
// Base: the double-precision pose p_{k+1} = WmmKinematics::integratePlatform(p_k, w, dt) is authoritative. The
// virtual joints' motors get the velocity target (p_{k+1} - p_k) / dt so that the dynamics (reaction of the arm,
// inertial loads) are those of a platform moving that way; after the step, the joint positions are set to p_{k+1}
// exactly (the correction is solver residual and float rounding only).
//
// Arm: btMultiBodyJointMotor per joint, velocity target = command, max impulse = effort limit x dt. The motor's
// applied impulse / dt is the torque it supplies (positive along the joint axis), the convention of
// ArmKinematics::gravityTorques. Joint damping from the URDF (0 here) is applied as a joint torque; Bullet's
// default link damping (0.04) is set to 0.
//
// Object: a box as a floating-base btMultiBody without links (so that its ground contacts, the grasp and the motors
// are rows of one MLCP; as a btRigidBody its contacts were solved in a separate LCP and the two alternated, issue
// 16), held by a btMultiBodyFixedConstraint (or a point-to-point pivot) at the tool frame. The constraint's rows are
// world x, y, z (linear, at the pivot) and the three axes of the grasp frame (angular); a positive applied impulse
// acts on the robot along +row (and on the object along -row), so the wrench the object exerts on the robot at the
// tool point is (lambda_lin, sum lambda_ang_k n_k) / dt.
//
// F/T: the Axia80 reading is that external wrench (object + demonstrator, i.e. what lies beyond the sensor minus
// the tool's own weight and inertia: an ideally tool-compensated sensor), moved to the sensor origin, in the task
// frame, plus Gaussian noise.
#include "cocarry/sim/plant.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "cocarry/sim/plant_impl.hpp"
#include "cocarry/util/parse.hpp"

namespace cocarry::sim {
namespace {

void requireFinite(double v, const std::string& name) {
  if (!std::isfinite(v)) throw InputError(name + ": " + std::to_string(v) + " is not a finite number");
}
void requireRange(double v, double lo, double hi, const std::string& name) {
  requireFinite(v, name);
  if (v < lo || v > hi)
    throw InputError(name + ": " + std::to_string(v) + " must be in [" + std::to_string(lo) + ", " +
                     std::to_string(hi) + "]");
}
void requirePositive(double v, double hi, const std::string& name) {
  requireFinite(v, name);
  if (!(v > 0) || v > hi)
    throw InputError(name + ": " + std::to_string(v) + " must be in (0, " + std::to_string(hi) + "]");
}

}  // namespace

Vector11d paperQ0() {
  const double d = M_PI / 180.0;
  return (Vector11d() << 0, 0, 0, 0, 0, 44 * d, 0, 101 * d, 0, -55 * d, 0).finished();
}

void ObjectConfig::validate() const {
  requirePositive(length, 5.0, "object.length");
  requirePositive(width, 2.0, "object.width");
  requirePositive(height, 2.0, "object.height");
  requirePositive(payload_size, 1.0, "object.payload_size");
}

void PlantConfig::validate() const {
  if (urdf.empty()) throw InputError("plant.urdf: empty path");
  requirePositive(dt, 0.01, "plant.dt");
  if (solver_iterations < 1 || solver_iterations > 10000)
    throw InputError("plant.solver_iterations: " + std::to_string(solver_iterations) + " must be in [1, 10000]");
  for (int i = 0; i < kNumInputs; ++i)
    requireRange(q_init[i], -100.0, 100.0, "plant.q_init[" + std::to_string(i) + "]");
  requireRange(pose_init.x, -1e3, 1e3, "plant.pose_init.x");
  requireRange(pose_init.y, -1e3, 1e3, "plant.pose_init.y");
  requireRange(pose_init.yaw, -100.0, 100.0, "plant.pose_init.yaw");
  requirePositive(hold_kp, 1000.0, "plant.hold_kp");
  requirePositive(max_wheel_accel, 1e4, "plant.max_wheel_accel");
  requireRange(ft_force_noise, 0.0, 100.0, "plant.ft_force_noise");
  requireRange(ft_torque_noise, 0.0, 10.0, "plant.ft_torque_noise");
  requireRange(handle_force_noise, 0.0, 100.0, "plant.handle_force_noise");
  requireRange(pivot_encoder_noise, 0.0, 1.0, "plant.pivot_encoder_noise");
  requirePositive(platform_motor_force, 1e9, "plant.platform_motor_force");
  requireRange(gravity, 0.0, 20.0, "plant.gravity");
  requirePositive(contact_stiffness, 1e9, "plant.contact_stiffness");
  object.validate();
  script.validate();
  people.validate();
  partner.validate();
}

// ---- Impl: construction, objects, stepping ---------------------------------------------------------------

Plant::Impl::Impl(const PlantConfig& c)
    : cfg(c),
      model((c.validate(), RobotModel::load(c.urdf))),
      kin(model),
      noise(c.seed),
      encoder_noise(c.seed ^ 0x9e3779b97f4a7c15ULL) {
  build();
  readState(Vector3d::Zero());
}

Plant::Impl::~Impl() {
  removeObject();
  if (world) {
    for (auto& l : limits) world->removeMultiBodyConstraint(l.get());
    for (auto& m : motors)
      if (m) world->removeMultiBodyConstraint(m.get());
    for (auto& col : colliders) world->removeCollisionObject(col.get());
    if (ground) world->removeRigidBody(ground.get());
    if (mb) world->removeMultiBody(mb.get());
  }
  for (int i = 0; mb && i < mb->getNumLinks(); ++i) mb->getLink(i).m_collider = nullptr;
}

void Plant::Impl::removeObject() {
  if (grasp) {
    world->removeMultiBodyConstraint(grasp.get());
    grasp.reset();
    grasp_fixed = nullptr;
  }
  if (object) {
    world->removeCollisionObject(object_collider.get());
    world->removeMultiBody(object.get());
    object->setBaseCollider(nullptr);
    object_collider.reset();
    object.reset();
  }
  object_shape.reset();
  object_mass = 0.0;
  object_is_box = false;
  user_active = false;
}

void Plant::Impl::attach(double mass, bool with_user) {
  if (!std::isfinite(mass) || mass < 0 || mass > kMaxObjectMass)
    throw InputError("attachObject: mass " + std::to_string(mass) + " kg must be in [0, " +
                     std::to_string(static_cast<int>(kMaxObjectMass)) + "]");
  removeObject();
  if (mass == 0) return;
  const Eigen::Isometry3d last = lastLinkWorld();
  const Eigen::Isometry3d tool = last * model.last_link_to_tool;
  Eigen::Isometry3d body = Eigen::Isometry3d::Identity();
  btVector3 pivot_b(0, 0, 0);
  if (with_user) {
    const double l = cfg.object.length;
    object_shape = std::make_unique<btBoxShape>(
        btVector3(btScalar(l / 2), btScalar(cfg.object.width / 2), btScalar(cfg.object.height / 2)));
    body.linear() = Eigen::AngleAxisd(pose.yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    body.translation() = tool.translation() + body.linear() * Eigen::Vector3d(l / 2, 0, 0);
    pivot_b = btVector3(btScalar(-l / 2), 0, 0);
  } else {
    const btScalar h = btScalar(cfg.object.payload_size / 2);
    object_shape = std::make_unique<btBoxShape>(btVector3(h, h, h));
    body = tool;
  }
  btVector3 inertia(0, 0, 0);
  object_shape->calculateLocalInertia(btScalar(mass), inertia);
  object = std::make_unique<btMultiBody>(0, btScalar(mass), inertia, false, false);
  object->finalizeMultiDof();
  object->setBaseWorldTransform(bt(body));
  object->setLinearDamping(0);
  object->setAngularDamping(0);
  object->setUseGyroTerm(true);
  object->setCanSleep(false);
  // Start with the tool's velocity so the grasp does not jerk.
  std::array<Vector3d, kNumLinks> w, v;
  linkVelocities(w, v);
  const Vector3d com_last = comWorld(kLastLink).translation();
  object->setBaseVel(bt(Vector3d(v[kLastLink] + w[kLastLink].cross(body.translation() - com_last))));
  object->setBaseOmega(bt(w[kLastLink]));
  world->addMultiBody(object.get(), kGroupObject, kGroupGround);
  object_collider = std::make_unique<btMultiBodyLinkCollider>(object.get(), -1);
  object_collider->setCollisionShape(object_shape.get());
  object_collider->setWorldTransform(bt(body));
  object_collider->setActivationState(DISABLE_DEACTIVATION);
  world->addCollisionObject(object_collider.get(), kGroupObject, kGroupGround);
  object->setBaseCollider(object_collider.get());

  const Eigen::Isometry3d com = comWorld(kLastLink);
  const Eigen::Vector3d pivot_a = com.inverse() * tool.translation();
  const Eigen::Matrix3d frame_a = com.linear().transpose() * body.linear();  // grasp frame = object frame
  if (with_user && cfg.object.pivot_grasp) {
    grasp = std::make_unique<btMultiBodyPoint2Point>(mb.get(), kLastLink, object.get(), -1, bt(pivot_a), pivot_b);
    grasp_fixed = nullptr;
  } else {
    auto fixed = std::make_unique<btMultiBodyFixedConstraint>(mb.get(), kLastLink, object.get(), -1, bt(pivot_a),
                                                              pivot_b, bt(frame_a), btMatrix3x3::getIdentity());
    grasp_fixed = fixed.get();
    grasp = std::move(fixed);
  }
  grasp->setMaxAppliedImpulse(btScalar(cfg.platform_motor_force * cfg.dt));
  world->addMultiBodyConstraint(grasp.get());
  object_mass = mass;
  object_is_box = with_user;
  if (with_user) {
    user_active = true;
    user_idle_target = objectFarEnd();
    resetFollow();
    // Mid-script: the user's target continues from where the hand is now.
    if (script_running) user_start = user_idle_target - script.at(time - script_start).offset;
  }
}

void Plant::Impl::release() {
  if (!grasp) return;
  world->removeMultiBodyConstraint(grasp.get());
  grasp.reset();
  grasp_fixed = nullptr;
}

void Plant::Impl::step(const PlantInput& in) {
  Vector11d v = in.v_ref;
  bool hold = in.hold;
  if (!v.allFinite()) {
    ++s.nonfinite_inputs;
    hold = true;
  }
  const Vector7d q_arm = armPositions();
  if (hold) {
    if (!holding) q_hold = q_arm;
    v.head<kNumWheels>().setZero();
    v.tail<kNumArmJoints>() = cfg.hold_kp * (q_hold - q_arm);
  }
  holding = hold;
  bool clamped = false;
  for (int i = 0; i < kNumInputs; ++i) {
    const double lim = i < kNumWheels ? model.wheels.velocity_limit : model.joints[i - kNumWheels].velocity_limit;
    if (std::abs(v[i]) > lim) {
      v[i] = std::clamp(v[i], -lim, lim);
      clamped = true;
    }
  }
  if (clamped && !hold) ++s.clamped_inputs;
  // The base's drives have finite torque: wheel rates change by at most max_wheel_accel * dt per step (scaled as a
  // whole, so a command without wheel fighting stays without). A hold therefore brakes the platform instead of
  // stopping it within one step, which would be an unbounded deceleration of the arm and the object.
  {
    const Eigen::Vector4d dw = v.head<kNumWheels>() - last_wheel_rates;
    const double a = cfg.max_wheel_accel * cfg.dt, m = dw.cwiseAbs().maxCoeff();
    if (m > a) v.head<kNumWheels>() = last_wheel_rates + dw * (a / m);
    last_wheel_rates = v.head<kNumWheels>();
  }

  // People act on the state at the start of the step.
  applyPeople();

  // Platform: the exact pose the wheels roll to; the virtual joints move there at constant rate.
  const Eigen::Vector4d w = v.head<kNumWheels>();
  const PlatformPose next = kin.integratePlatform(pose, w, cfg.dt);
  const Eigen::Vector3d rate((next.x - pose.x) / cfg.dt, (next.y - pose.y) / cfg.dt, (next.yaw - pose.yaw) / cfg.dt);
  for (int i = 0; i < 3; ++i) motors[i]->setVelocityTarget(btScalar(rate[i]));
  for (int i = 0; i < kNumArmJoints; ++i) {
    const int l = kFirstArmLink + i;
    motors[l]->setVelocityTarget(btScalar(v[kNumWheels + i]));
    if (joint_damping[l] != 0) mb->addJointTorque(l, btScalar(-joint_damping[l] * mb->getJointVel(l)));
  }
  if (grasp_fixed) grasp_axes_pre = comWorld(kLastLink).linear() * eig(grasp_fixed->getFrameInA());

  world->stepSimulation(btScalar(cfg.dt), 0, btScalar(cfg.dt));

  pose = next;
  wheel_angles += w * cfg.dt;
  setPlatformJoints(pose, rate);
  updateTransforms();
  time = static_cast<double>(s.steps + 1) * cfg.dt;
  ++s.steps;
  s.qd.head<kNumWheels>() = w;
  s.twist = rate;
  s.hold_active = hold;
  readState(rate);
}

// ---- Plant ---------------------------------------------------------------------------------------------------

Plant::Plant(const PlantConfig& cfg) : impl_(std::make_unique<Impl>(cfg)) {}
Plant::~Plant() = default;
void Plant::step(const PlantInput& in) {
  impl_->step(in);
}
const PlantSample& Plant::sample() const {
  return impl_->s;
}
void Plant::attachObject(double mass_kg, bool with_user) {
  impl_->attach(mass_kg, with_user);
  impl_->readState(impl_->s.twist);
}
void Plant::releaseObject() {
  impl_->release();
}
void Plant::startScript(People mode, std::uint64_t seed) {
  impl_->start(mode, seed);
}
void Plant::stopScript() {
  impl_->stop();
}
void Plant::startPartnerBehaviour(const PartnerBehaviour& b) {
  b.validate("partner behaviour");
  impl_->startPartner(b);
}
const PlantConfig& Plant::config() const {
  return impl_->cfg;
}
const WmmKinematics& Plant::kinematics() const {
  return impl_->kin;
}
int Plant::numBulletLinks() const {
  return kNumLinks;
}
double Plant::totalArmMass() const {
  return impl_->arm_mass;
}

}  // namespace cocarry::sim
