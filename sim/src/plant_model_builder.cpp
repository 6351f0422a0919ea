// The plant's Bullet model, built from the URDF: rigid link groups, principal-axis frames, colliders, motors,
// limits, the ground, and the MLCP solver with compliant contact rows (see the notes at the top of plant.cpp).
#include "cocarry/sim/plant_impl.hpp"

#include <BulletDynamics/Featherstone/btMultiBodyMLCPConstraintSolver.h>
#include <BulletDynamics/MLCPSolvers/btDantzigSolver.h>
#include <urdf_model/model.h>
#include <urdf_parser/urdf_parser.h>

#include <algorithm>
#include <string>

#include "cocarry/sim/inertia.hpp"
#include "cocarry/util/parse.hpp"

namespace cocarry::sim {

namespace {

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

void Plant::Impl::build() {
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
  collectGroup(*urdf, urdf->getLink(model.frames.platform_link), model.joints[0].name, wheel_joints, groups[kLinkYaw]);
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
    const Eigen::Isometry3d parent_link_from_com = parent >= 0 ? link_from_com[parent] : Eigen::Isometry3d::Identity();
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
    solver = std::make_unique<CompliantContactMLCPSolver>(mlcp.get(), erp2 / (cfg.contact_stiffness * cfg.dt * cfg.dt));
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

}  // namespace cocarry::sim
