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
#include "sim/src/plant.hpp"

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
#include <urdf_model/model.h>
#include <urdf_parser/urdf_parser.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <vector>

#include "sim/src/inertia.hpp"
#include "util/parse.hpp"

namespace cocarry::sim {
namespace {

constexpr int kLinkX = 0, kLinkY = 1, kLinkYaw = 2, kFirstArmLink = 3;
constexpr int kNumLinks = kFirstArmLink + kNumArmJoints;
constexpr int kLastLink = kNumLinks - 1;
constexpr int kGroupRobot = 1 << 6, kGroupObject = 1 << 7, kGroupGround = 1 << 8, kGroupArm = 1 << 9;
constexpr double kVirtualMass = 1.0, kVirtualInertia = 0.01;

btVector3 bt(const Eigen::Vector3d& v) {
  return btVector3(btScalar(v.x()), btScalar(v.y()), btScalar(v.z()));
}
btMatrix3x3 bt(const Eigen::Matrix3d& r) {
  return btMatrix3x3(btScalar(r(0, 0)), btScalar(r(0, 1)), btScalar(r(0, 2)), btScalar(r(1, 0)), btScalar(r(1, 1)),
                     btScalar(r(1, 2)), btScalar(r(2, 0)), btScalar(r(2, 1)), btScalar(r(2, 2)));
}
btQuaternion btQuat(const Eigen::Matrix3d& r) {
  const Eigen::Quaterniond q = Eigen::Quaterniond(r).normalized();
  return btQuaternion(btScalar(q.x()), btScalar(q.y()), btScalar(q.z()), btScalar(q.w()));
}
btTransform bt(const Eigen::Isometry3d& t) {
  return btTransform(bt(Eigen::Matrix3d(t.linear())), bt(Eigen::Vector3d(t.translation())));
}
Eigen::Vector3d eig(const btVector3& v) {
  return Eigen::Vector3d(v.x(), v.y(), v.z());
}
Eigen::Matrix3d eig(const btMatrix3x3& m) {
  Eigen::Matrix3d r;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) r(i, j) = m[i][j];
  return r;
}
Eigen::Isometry3d eig(const btTransform& t) {
  Eigen::Isometry3d out = Eigen::Isometry3d::Identity();
  out.linear() = eig(t.getBasis());
  out.translation() = eig(t.getOrigin());
  return out;
}
Eigen::Isometry3d toIso(const urdf::Pose& p) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() =
      Eigen::Quaterniond(p.rotation.w, p.rotation.x, p.rotation.y, p.rotation.z).normalized().toRotationMatrix();
  t.translation() = Eigen::Vector3d(p.position.x, p.position.y, p.position.z);
  return t;
}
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

// ---- Contact compliance in the MLCP ------------------------------------------------------------------------
//
// Bullet's MLCP is rigid: a resting contact next to velocity motors that hold still is statically indeterminate
// (any split of the load between the motors and the contact points is a solution), its matrix A is singular and
// the Dantzig solve either fails (falls back to PGS) or picks a split that changes from step to step. This solver
// adds a compliance to the contact rows only (the motors, limits and the grasp stay rigid): the normal row of a
// contact point becomes J v+ = b - c_n p with c_n = erp2 / (k dt^2), p the impulse, i.e. at rest the ground pushes
// with F = k x depth (a spring of stiffness k per contact point, damping k dt / erp2 while it moves), and the
// friction rows get c_t = kFrictionCompliance c_n (viscous creep of 2e-7 m/s per N under a saturated motor, far
// below anything measured). A + C is then positive definite on the contact rows, the solve unique.
constexpr double kFrictionCompliance = 1.0;

class CompliantContactMLCPSolver : public btMultiBodyMLCPConstraintSolver {
 public:
  CompliantContactMLCPSolver(btMLCPSolverInterface* lcp, double normal_compliance)
      : btMultiBodyMLCPConstraintSolver(lcp), c_n_(btScalar(normal_compliance)) {}

 protected:
  void createMLCPFast(const btContactSolverInfo& info) override {
    btMultiBodyMLCPConstraintSolver::createMLCPFast(info);
    // Row order (btMultiBodyMLCPConstraintSolver::solveGroupCacheFriendlySetup): non-contact constraints, then
    // the contact normals, then the friction rows.
    const int first = m_multiBodyNonContactConstraints.size();
    const int friction = first + m_multiBodyNormalContactConstraints.size();
    const btScalar c_t = btScalar(kFrictionCompliance) * c_n_;
    for (int i = first; i < m_multiBodyA.rows(); ++i)
      m_multiBodyA.setElem(i, i, m_multiBodyA(i, i) + (i < friction ? c_n_ : c_t));
  }

 private:
  btScalar c_n_;
};

// ---- URDF rigid groups -------------------------------------------------------------------------------------

struct ShapeSpec {
  urdf::GeometryConstSharedPtr geometry;
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();  // in the group's root link frame
};

struct RigidGroup {
  PointMass body;  // in the root link frame
  std::vector<ShapeSpec> shapes;
  std::vector<std::string> links;
};

void addLink(const urdf::Link& l, const Eigen::Isometry3d& root_from_link, RigidGroup& g) {
  g.links.push_back(l.name);
  if (l.inertial && l.inertial->mass > 0) {
    const auto& in = *l.inertial;
    PointMass pm;
    pm.mass = in.mass;
    Eigen::Matrix3d i_local;
    i_local << in.ixx, in.ixy, in.ixz, in.ixy, in.iyy, in.iyz, in.ixz, in.iyz, in.izz;
    const Eigen::Isometry3d link_from_inertial = toIso(in.origin);
    pm.com = link_from_inertial.translation();
    pm.inertia = link_from_inertial.linear() * i_local * link_from_inertial.linear().transpose();
    g.body = combined(g.body, transformed(pm, root_from_link));
  }
  for (const auto& c : l.collision_array)
    if (c && c->geometry) g.shapes.push_back({c->geometry, root_from_link * toIso(c->origin)});
}

// The links hanging rigidly from `root` (fixed joints; the listed wheel joints at q = 0), not crossing `stop`.
void collectGroup(const urdf::ModelInterface& m, const urdf::LinkConstSharedPtr& root, const std::string& stop,
                  const std::vector<std::string>& rigid_movable, RigidGroup& g) {
  std::vector<std::pair<urdf::LinkConstSharedPtr, Eigen::Isometry3d>> stack = {{root, Eigen::Isometry3d::Identity()}};
  while (!stack.empty()) {
    const auto [l, t] = stack.back();
    stack.pop_back();
    addLink(*l, t, g);
    for (const auto& j : l->child_joints) {
      if (j->name == stop) continue;
      const bool rigid = j->type == urdf::Joint::FIXED ||
                         std::find(rigid_movable.begin(), rigid_movable.end(), j->name) != rigid_movable.end();
      if (!rigid) throw ModelError("plant: unexpected movable joint '" + j->name + "' below link '" + l->name + "'");
      stack.emplace_back(m.getLink(j->child_link_name), t * toIso(j->parent_to_joint_origin_transform));
    }
  }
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
  requirePositive(platform_motor_force, 1e9, "plant.platform_motor_force");
  requireRange(gravity, 0.0, 20.0, "plant.gravity");
  requirePositive(contact_stiffness, 1e9, "plant.contact_stiffness");
  object.validate();
  script.validate();
  people.validate();
}

// ---- Impl ----------------------------------------------------------------------------------------------------

struct Plant::Impl {
  PlantConfig cfg;
  RobotModel model;
  WmmKinematics kin;
  Rng noise;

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
  std::unique_ptr<btMultiBody> object;  // a floating base without links (see "Object" above)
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

  explicit Impl(const PlantConfig& c)
      : cfg(c), model((c.validate(), RobotModel::load(c.urdf))), kin(model), noise(c.seed) {
    build();
    readState(Vector3d::Zero());
  }

  ~Impl() {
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

  void build() {
    const urdf::ModelInterfaceSharedPtr urdf = urdf::parseURDFFile(cfg.urdf);
    if (!urdf) throw ModelError("plant: urdfdom could not parse '" + cfg.urdf + "'");
    const Vector7d q_arm = cfg.q_init.tail<kNumArmJoints>();
    for (int i = 0; i < kNumArmJoints; ++i) {
      const ArmJoint& j = model.joints[i];
      if (!j.continuous && (q_arm[i] < j.lower || q_arm[i] > j.upper))
        throw InputError("plant.q_init[" + std::to_string(kNumWheels + i) + "]: " + std::to_string(q_arm[i]) +
                         " rad is outside the limits of " + j.name);
    }

    // Rigid groups: platform (+ wheels + arm base), each arm link (+ tool bodies for the last one).
    std::array<RigidGroup, kNumLinks> groups;
    std::vector<std::string> wheel_joints(model.wheels.joint_names.begin(), model.wheels.joint_names.end());
    collectGroup(*urdf, urdf->getLink(model.frames.platform_link), model.joints[0].name, wheel_joints,
                 groups[kLinkYaw]);
    for (int i = 0; i < kNumArmJoints; ++i) {
      const std::string stop = i + 1 < kNumArmJoints ? model.joints[i + 1].name : std::string();
      collectGroup(*urdf, urdf->getLink(model.joints[i].child_link), stop, {}, groups[kFirstArmLink + i]);
    }
    // Ground: lowest wheel contact point.
    double ground_z = 0.0;
    for (const auto& wj : model.wheels.joint_names)
      ground_z =
          std::min(ground_z, urdf->getJoint(wj)->parent_to_joint_origin_transform.position.z - model.wheels.radius);

    // Principal frames and Bullet inertias.
    std::array<Eigen::Vector3d, kNumLinks> moments;
    std::array<double, kNumLinks> masses{};
    for (int i = 0; i < kNumLinks; ++i) {
      link_from_com[i] = Eigen::Isometry3d::Identity();
      if (i < kLinkYaw) {
        masses[i] = kVirtualMass;
        moments[i] = Eigen::Vector3d::Constant(kVirtualInertia);
        continue;
      }
      const PointMass& b = groups[i].body;
      if (!(b.mass > 0)) throw ModelError("plant: link group of '" + groups[i].links.front() + "' has no mass");
      const PrincipalInertia p = principalAxes(b.inertia, "plant: link '" + groups[i].links.front() + "'");
      link_from_com[i].linear() = p.axes;
      link_from_com[i].translation() = b.com;
      masses[i] = b.mass;
      // Bullet needs strictly positive moments for a stable ABA; a point-like body gets a tiny floor.
      moments[i] = p.moments.cwiseMax(1e-7);
      if (i >= kFirstArmLink) arm_mass += b.mass;
    }

    // Joint frames at q = 0 (parent URDF link frame -> child URDF link frame) and axes (child link frame).
    std::array<Eigen::Isometry3d, kNumLinks> origin;
    std::array<Eigen::Vector3d, kNumLinks> axis;
    origin.fill(Eigen::Isometry3d::Identity());
    axis[kLinkX] = Eigen::Vector3d::UnitX();
    axis[kLinkY] = Eigen::Vector3d::UnitY();
    axis[kLinkYaw] = Eigen::Vector3d::UnitZ();
    for (int i = 0; i < kNumArmJoints; ++i) {
      origin[kFirstArmLink + i] = model.joints[i].origin;
      axis[kFirstArmLink + i] = model.joints[i].axis;
      joint_damping[kFirstArmLink + i] = model.joints[i].damping;
    }
    origin[kFirstArmLink] = model.platform_to_arm_base * model.joints[0].origin;

    mb = std::make_unique<btMultiBody>(kNumLinks, btScalar(0), btVector3(0, 0, 0), true, false);
    mb->setBaseWorldTransform(btTransform::getIdentity());
    for (int i = 0; i < kNumLinks; ++i) {
      const int parent = i - 1;
      const Eigen::Isometry3d parent_link_from_com =
          parent >= 0 ? link_from_com[parent] : Eigen::Isometry3d::Identity();
      const Eigen::Isometry3d pcom_from_pivot = parent_link_from_com.inverse() * origin[i];
      const Eigen::Isometry3d pcom_from_com = pcom_from_pivot * link_from_com[i];
      const btQuaternion rot_parent_to_this = btQuat(pcom_from_com.linear().transpose());
      const Eigen::Matrix3d r_cp = link_from_com[i].linear();
      const btVector3 axis_this = bt(Eigen::Vector3d(r_cp.transpose() * axis[i]));
      const btVector3 e = bt(Eigen::Vector3d(pcom_from_pivot.translation()));
      const btVector3 d = bt(Eigen::Vector3d(r_cp.transpose() * link_from_com[i].translation()));
      const btVector3 inertia = bt(moments[i]);
      if (i == kLinkX || i == kLinkY)
        mb->setupPrismatic(i, btScalar(masses[i]), inertia, parent, rot_parent_to_this, axis_this, e, d, true);
      else
        mb->setupRevolute(i, btScalar(masses[i]), inertia, parent, rot_parent_to_this, axis_this, e, d, true);
    }
    mb->finalizeMultiDof();
    mb->setLinearDamping(0);
    mb->setAngularDamping(0);
    mb->setUseGyroTerm(true);
    mb->setHasSelfCollision(false);
    mb->setCanSleep(false);

    pose = cfg.pose_init;
    wheel_angles = cfg.q_init.head<kNumWheels>();
    setPlatformJoints(pose, Eigen::Vector3d::Zero());
    for (int i = 0; i < kNumArmJoints; ++i) {
      mb->setJointPos(kFirstArmLink + i, btScalar(q_arm[i]));
      mb->setJointVel(kFirstArmLink + i, 0);
    }

    collision_config = std::make_unique<btDefaultCollisionConfiguration>();
    dispatcher = std::make_unique<btCollisionDispatcher>(collision_config.get());
    broadphase = std::make_unique<btDbvtBroadphase>();
    if (cfg.solver == SolverType::Dantzig) {
      mlcp = std::make_unique<btDantzigSolver>();
      const double erp2 = btContactSolverInfo().m_erp2;
      solver =
          std::make_unique<CompliantContactMLCPSolver>(mlcp.get(), erp2 / (cfg.contact_stiffness * cfg.dt * cfg.dt));
    } else {
      solver = std::make_unique<btMultiBodyConstraintSolver>();
    }
    world = std::make_unique<btMultiBodyDynamicsWorld>(dispatcher.get(), broadphase.get(), solver.get(),
                                                       collision_config.get());
    world->setGravity(btVector3(0, 0, btScalar(-cfg.gravity)));
    world->getSolverInfo().m_numIterations = cfg.solver_iterations;
    // Two friction directions per contact point (Bullet's default is one, along the sliding direction or an
    // arbitrary tangent, which leaves a resting contact frictionless across it).
    world->getSolverInfo().m_solverMode |= SOLVER_USE_2_FRICTION_DIRECTIONS;
    world->addMultiBody(mb.get(), kGroupRobot, 0);

    // A collider on every link (without them Bullet never solves the motors), colliding with nothing.
    for (int i = 0; i < kNumLinks; ++i) {
      auto compound = std::make_unique<btCompoundShape>();
      for (const ShapeSpec& sp : groups[i].shapes) {
        std::unique_ptr<btCollisionShape> child;
        switch (sp.geometry->type) {
          case urdf::Geometry::BOX: {
            const auto& b = static_cast<const urdf::Box&>(*sp.geometry);
            child = std::make_unique<btBoxShape>(
                btVector3(btScalar(b.dim.x / 2), btScalar(b.dim.y / 2), btScalar(b.dim.z / 2)));
            break;
          }
          case urdf::Geometry::CYLINDER: {
            const auto& c = static_cast<const urdf::Cylinder&>(*sp.geometry);
            child = std::make_unique<btCylinderShapeZ>(
                btVector3(btScalar(c.radius), btScalar(c.radius), btScalar(c.length / 2)));
            break;
          }
          case urdf::Geometry::SPHERE:
            child = std::make_unique<btSphereShape>(btScalar(static_cast<const urdf::Sphere&>(*sp.geometry).radius));
            break;
          default:
            break;  // meshes are not used by the plant's colliders
        }
        if (!child) continue;
        compound->addChildShape(bt(link_from_com[i].inverse() * sp.pose), child.get());
        shapes.push_back(std::move(child));
      }
      if (compound->getNumChildShapes() == 0) {
        auto sphere = std::make_unique<btSphereShape>(btScalar(0.01));
        compound->addChildShape(btTransform::getIdentity(), sphere.get());
        shapes.push_back(std::move(sphere));
      }
      auto col = std::make_unique<btMultiBodyLinkCollider>(mb.get(), i);
      col->setCollisionShape(compound.get());
      col->setActivationState(DISABLE_DEACTIVATION);
      shapes.push_back(std::move(compound));
      if (i >= kFirstArmLink)
        world->addCollisionObject(col.get(), kGroupArm, kGroupGround);
      else
        world->addCollisionObject(col.get(), kGroupRobot, 0);
      mb->getLink(i).m_collider = col.get();
      colliders.push_back(std::move(col));
    }
    updateTransforms();

    // Motors: strong ones on the virtual base joints, effort-limited ones on the arm.
    for (int i = 0; i < kNumLinks; ++i) {
      const double max_force =
          i < kFirstArmLink ? cfg.platform_motor_force : model.joints[i - kFirstArmLink].effort_limit;
      motors[i] = std::make_unique<btMultiBodyJointMotor>(mb.get(), i, btScalar(0), btScalar(max_force * cfg.dt));
      world->addMultiBodyConstraint(motors[i].get());
    }
    for (int i = 0; i < kNumArmJoints; ++i) {
      const ArmJoint& j = model.joints[i];
      if (j.continuous) continue;
      auto lim = std::make_unique<btMultiBodyJointLimitConstraint>(mb.get(), kFirstArmLink + i, btScalar(j.lower),
                                                                   btScalar(j.upper));
      lim->setMaxAppliedImpulse(btScalar(cfg.platform_motor_force * cfg.dt));
      world->addMultiBodyConstraint(lim.get());
      limits.push_back(std::move(lim));
    }

    ground_shape = std::make_unique<btStaticPlaneShape>(btVector3(0, 0, 1), btScalar(ground_z));
    btRigidBody::btRigidBodyConstructionInfo gi(0, nullptr, ground_shape.get());
    ground = std::make_unique<btRigidBody>(gi);
    world->addRigidBody(ground.get(), kGroupGround, kGroupObject | kGroupArm);
  }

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

  void removeObject() {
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

  void attach(double mass, bool with_user) {
    if (!std::isfinite(mass) || mass < 0 || mass > kMaxObjectMass)
      throw InputError("attachObject: mass " + std::to_string(mass) + " kg must be in [0, 8]");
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

  void release() {
    if (!grasp) return;
    world->removeMultiBodyConstraint(grasp.get());
    grasp.reset();
    grasp_fixed = nullptr;
  }

  void start(People mode, std::uint64_t seed) {
    people = mode;
    const bool with_user = hasUser(mode);
    const bool with_demo = hasDemonstrator(mode);
    const ScriptVariation var = ScriptVariation::draw(cfg.people, seed);
    script = CarryScript(cfg.script, var);
    script_running = mode != People::None;
    script_start = time;
    demo_start = (lastLinkWorld() * model.last_link_to_tool).translation();
    user_active = with_user && object && object_is_box;
    if (user_active) user_start = objectFarEnd();
    demo_active = with_demo;
    resetFollow();
  }

  void resetFollow() {
    const size_t n = std::max<size_t>(1, static_cast<size_t>(std::lround(cfg.people.user_follow_delay / cfg.dt)));
    follow_history.assign(n, {s.truth.tool_pos, s.truth.tool_vel});
    follow_head = 0;
    if (object && object_is_box) follow_offset = objectFarEnd() - s.truth.tool_pos;
  }

  /// The tool's position and velocity user_follow_delay ago (the start values until that much has passed).
  std::pair<Vector3d, Vector3d> followSample() {
    auto& slot = follow_history[follow_head];
    const std::pair<Vector3d, Vector3d> oldest = slot;
    slot = {s.truth.tool_pos, s.truth.tool_vel};
    follow_head = (follow_head + 1) % follow_history.size();
    return oldest;
  }

  void stop() {
    people = People::None;
    script_running = false;
    user_active = false;
    demo_active = false;
  }

  // ---- stepping --------------------------------------------------------------------------------------------

  void step(const PlantInput& in) {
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

  Vector3d user_force = Vector3d::Zero(), demo_force = Vector3d::Zero();
  Vector3d user_target = Vector3d::Zero(), user_target_vel = Vector3d::Zero();
  Vector3d demo_target = Vector3d::Zero(), demo_target_vel = Vector3d::Zero();
  int stage = 0;

  void applyPeople() {
    user_force.setZero();
    demo_force.setZero();
    ScriptTarget tgt;
    if (script_running) tgt = script.at(time - script_start);
    stage = script_running ? tgt.stage : 0;
    const double g = cfg.gravity;
    const ScriptVariation& var = script.variation();
    const double user_share = user_active && object ? cfg.people.user_weight_share : 0.0;

    if (user_active && object) {
      if (script_running && people == People::UserFollowing) {
        const auto [p_late, v_late] = followSample();
        user_target = p_late + cfg.people.user_follow_delay * v_late + follow_offset;
        user_target_vel = v_late;
      } else if (script_running) {
        user_target = user_start + tgt.offset;
        user_target_vel = tgt.velocity;
      } else {
        user_target = user_idle_target;
        user_target_vel.setZero();
      }
      const double k = script_running ? var.user_gain_scale : 1.0;
      user_force = personForce(cfg.people.user_stiffness * k, cfg.people.user_damping * k, user_target, user_target_vel,
                               s.truth.user_hand, s.truth.user_hand_vel, user_share * object_mass * g);
      const btVector3 rel = objectWorld().getBasis() * btVector3(btScalar(cfg.object.length / 2), 0, 0);
      object->addBaseForce(bt(user_force));
      object->addBaseTorque(rel.cross(bt(user_force)));
    }
    if (demo_active && script_running) {
      demo_target = demo_start + tgt.offset;
      demo_target_vel = tgt.velocity;
      const double ff = grasp ? (1.0 - user_share) * object_mass * g : 0.0;
      const double k = var.demonstrator_gain_scale;
      demo_force = personForce(cfg.people.demonstrator_stiffness * k, cfg.people.demonstrator_damping * k, demo_target,
                               demo_target_vel, s.truth.tool_pos, s.truth.tool_vel, ff);
      const Vector3d arm = s.truth.tool_pos - comWorld(kLastLink).translation();
      mb->addLinkForce(kLastLink, bt(demo_force));
      mb->addLinkTorque(kLastLink, bt(Vector3d(arm.cross(demo_force))));
    }
  }

  // Contact forces on the robot's links and on the object from the ground, from the manifolds of the last step: a
  // contact point's impulses act on body 0 along +normal (normal on body 1 pointing to body 0) and +friction
  // directions, and on body 1 opposite.
  void readContacts(GroundTruth& t) const {
    for (auto& w : t.ground_wrench_link) w.setZero();
    t.ground_wrench_object.setZero();
    t.ground_contact_points = 0;
    if (s.steps == 0) return;
    for (int m = 0; m < dispatcher->getNumManifolds(); ++m) {
      const btPersistentManifold* man = dispatcher->getManifoldByIndexInternal(m);
      const bool ground0 = man->getBody0() == ground.get();
      if (!ground0 && man->getBody1() != ground.get()) continue;
      const btCollisionObject* other = ground0 ? man->getBody1() : man->getBody0();
      Vector6d* out = nullptr;
      if (object && other == objectCollisionObject()) {
        out = &t.ground_wrench_object;
      } else if (const auto* col = btMultiBodyLinkCollider::upcast(other);
                 col && col->m_multiBody == mb.get() && col->m_link >= kFirstArmLink) {
        out = &t.ground_wrench_link[static_cast<size_t>(col->m_link - kFirstArmLink)];
      } else {
        continue;
      }
      const double sign = ground0 ? -1.0 : 1.0;  // the other body is body 0 (+) or body 1 (-)
      for (int k = 0; k < man->getNumContacts(); ++k) {
        const btManifoldPoint& pt = man->getContactPoint(k);
        const Vector3d impulse = eig(pt.m_normalWorldOnB) * pt.m_appliedImpulse +
                                 eig(pt.m_lateralFrictionDir1) * pt.m_appliedImpulseLateral1 +
                                 eig(pt.m_lateralFrictionDir2) * pt.m_appliedImpulseLateral2;
        const Vector3d f = sign * impulse / cfg.dt;
        const Vector3d p = eig(ground0 ? pt.getPositionWorldOnB() : pt.getPositionWorldOnA());
        out->head<3>() += f;
        out->tail<3>() += p.cross(f);
        ++t.ground_contact_points;
      }
    }
  }

  void readState(const Eigen::Vector3d& rate) {
    PlantSample& o = s;
    o.time = time;
    o.solver_fallbacks = mlcp ? static_cast<btMultiBodyMLCPConstraintSolver&>(*solver).getNumFallbacks() : 0;
    o.pose = pose;
    o.twist = rate;
    o.q.head<kNumWheels>() = wheel_angles;
    for (int i = 0; i < kNumArmJoints; ++i) {
      o.q[kNumWheels + i] = mb->getJointPos(kFirstArmLink + i);
      o.qd[kNumWheels + i] = mb->getJointVel(kFirstArmLink + i);
      const double limit = model.joints[i].effort_limit;
      o.tau_limit[i] = limit;
      // The motor's row data exist only once it has been solved (first step).
      o.tau_measured[i] = s.steps > 0 ? motors[kFirstArmLink + i]->getAppliedImpulse(0) / cfg.dt : 0.0;
      o.saturated[i] = std::abs(o.tau_measured[i]) >= 0.999 * limit;
    }
    const Eigen::Isometry3d last = lastLinkWorld();
    o.flange_world = last * model.last_link_to_flange;
    o.tool_world = last * model.last_link_to_tool;
    const Eigen::Vector3d p_sensor = (last * model.last_link_to_ft_sensor).translation();
    const Eigen::Vector3d p_tool = o.tool_world.translation();

    std::array<Vector3d, kNumLinks> w, v;
    linkVelocities(w, v);
    const Vector3d com_last = comWorld(kLastLink).translation();

    GroundTruth& t = o.truth;
    t.tool_pos = p_tool;
    t.tool_vel = v[kLastLink] + w[kLastLink].cross(p_tool - com_last);
    t.object_present = static_cast<bool>(object);
    t.attached = static_cast<bool>(grasp);
    t.payload_kg = grasp ? object_mass : 0.0;
    t.object_pose = object ? eig(objectWorld()) : Eigen::Isometry3d::Identity();
    if (object && object_is_box) {
      t.user_hand = objectFarEnd();
      t.user_hand_vel = objectFarEndVel();
    } else {
      t.user_hand.setZero();
      t.user_hand_vel.setZero();
    }
    t.user_active = user_active && object;
    t.demonstrator_active = demo_active && script_running;
    t.people = people;
    t.stage = stage;
    t.script_time = script_running ? time - script_start : 0.0;
    t.user_force = user_force;
    t.demonstrator_force = demo_force;
    t.user_target = t.user_active ? user_target : Vector3d::Zero();
    t.user_target_vel = t.user_active ? user_target_vel : Vector3d::Zero();
    t.demonstrator_target = t.demonstrator_active ? demo_target : Vector3d::Zero();
    t.demonstrator_target_vel = t.demonstrator_active ? demo_target_vel : Vector3d::Zero();

    // Wrench on the robot at the tool point, task frame.
    Vector6d obj = Vector6d::Zero();
    if (grasp && s.steps > 0) {
      for (int r = 0; r < 3; ++r) {
        // btMultiBodyPoint2Point's rows act on the robot along -row (the fixed constraint's along +row).
        obj[r] = (grasp_fixed ? 1.0 : -1.0) * grasp->getAppliedImpulse(r) / cfg.dt;
        if (grasp_fixed) obj.tail<3>() += grasp_axes_pre.col(r) * (grasp->getAppliedImpulse(3 + r) / cfg.dt);
      }
    }
    t.object_wrench_tool = obj;
    t.wrench_tool = obj;
    t.wrench_tool.head<3>() += demo_force;
    const auto moved = [&](const Vector3d& point) {
      Vector6d out = t.wrench_tool;
      out.tail<3>() += (p_tool - point).cross(Vector3d(t.wrench_tool.head<3>()));
      return out;
    };
    t.wrench_flange = moved(o.flange_world.translation());

    readContacts(t);

    o.ft_wrist = moved(p_sensor);
    for (int i = 0; i < 3; ++i) o.ft_wrist[i] += cfg.ft_force_noise * noise.gaussian();
    for (int i = 3; i < 6; ++i) o.ft_wrist[i] += cfg.ft_torque_noise * noise.gaussian();
    o.demo_handle_force = demo_force;
    for (int i = 0; i < 3; ++i) o.demo_handle_force[i] += cfg.handle_force_noise * noise.gaussian();
  }
};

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
