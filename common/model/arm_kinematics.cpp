#include "cocarry/model/arm_kinematics.hpp"

#include <cmath>

#include "cocarry/model/fast_trig.hpp"

#if defined(__GNUC__) && (defined(__x86_64__) || defined(__i386__))
#define COCARRY_ARM_AVX2 1
#define COCARRY_ARM_INLINE inline __attribute__((always_inline))
#else
#define COCARRY_ARM_AVX2 0
#define COCARRY_ARM_INLINE inline
#endif

namespace cocarry {
namespace {
// A rotation A with A e_z = k (k unit): the identity for k = +z exactly, otherwise the shortest rotation taking z to
// k (a half turn about x for k = -z).
Eigen::Matrix3d axisFrame(const Eigen::Vector3d& k) {
  if (k == Eigen::Vector3d::UnitZ()) return Eigen::Matrix3d::Identity();
  if (k.z() < -1.0 + 1e-12) return Eigen::Vector3d(1, -1, -1).asDiagonal();
  return Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), k.normalized()).toRotationMatrix();
}

// One joint in axis frames: p += G d; G = (G C) Rz(q) (given sin, cos).
COCARRY_ARM_INLINE void advance(Eigen::Matrix3d& g, Eigen::Vector3d& p, const Eigen::Matrix3d& c,
                                const Eigen::Vector3d& d, double sn, double cs) {
  p.noalias() += g * d;
  const Eigen::Matrix3d m = g * c;
  g.col(0) = cs * m.col(0) + sn * m.col(1);
  g.col(1) = cs * m.col(1) - sn * m.col(0);
  g.col(2) = m.col(2);
}

COCARRY_ARM_INLINE void setPose(Eigen::Isometry3d& t, const Eigen::Matrix3d& r, const Eigen::Vector3d& p) {
  auto& m = t.matrix();
  m.topLeftCorner<3, 3>() = r;
  m.topRightCorner<3, 1>() = p;
  m.row(3) << 0, 0, 0, 1;
}
}  // namespace

ArmKinematics::ArmKinematics(const RobotModel& model) : model_(model) {
  Eigen::Matrix3d prev_a = Eigen::Matrix3d::Identity();
  for (int i = 0; i < kNumArmJoints; ++i) {
    const Eigen::Matrix3d ro = model_.joints[i].origin.linear();
    const Eigen::Matrix3d a = axisFrame(model_.joints[i].axis);
    c_[i] = prev_a.transpose() * ro * a;
    d_[i] = prev_a.transpose() * model_.joints[i].origin.translation();
    a_t_[i] = a.transpose();
    a_identity_[i] = a == Eigen::Matrix3d::Identity();
    prev_a = a;
  }
  flange_rot_ = prev_a.transpose() * model_.last_link_to_flange.linear();
  flange_pos_ = prev_a.transpose() * model_.last_link_to_flange.translation();
  tool_rot_ = prev_a.transpose() * model_.last_link_to_tool.linear();
  tool_pos_ = prev_a.transpose() * model_.last_link_to_tool.translation();
  double m = 0;
  Eigen::Vector3d first = Eigen::Vector3d::Zero();
  for (const auto& b : model_.tool_bodies) {
    m += b.second.mass;
    first += b.second.mass * b.second.com;
  }
  tool_lumped_.mass = m;
  tool_lumped_.com = m > 0 ? Eigen::Vector3d(first / m) : Eigen::Vector3d::Zero();
}

// The FK passes, compiled twice: portable (SSE2) and for AVX2 + FMA (fused multiply-adds in the 3x3 products), the
// latter chosen at run time when the CPU has it. The two differ by FMA rounding only (~1e-16; the URDF-chain test
// holds both to 1e-12).
struct ArmKernels {
  static COCARRY_ARM_INLINE void forward(const ArmKinematics& a, const Vector7d& q, ArmState& s) {
    Eigen::Matrix3d g = Eigen::Matrix3d::Identity();
    Eigen::Vector3d p = Eigen::Vector3d::Zero();
    double sn[kNumArmJoints], cs[kNumArmJoints];
    for (int i = 0; i < kNumArmJoints; ++i) fastSinCos(q[i], sn[i], cs[i]);  // independent: they overlap
    for (int i = 0; i < kNumArmJoints; ++i) {
      advance(g, p, a.c_[i], a.d_[i], sn[i], cs[i]);
      s.joint_pos[i] = p;
      s.joint_axis[i] = g.col(2);
      if (a.a_identity_[i]) {
        setPose(s.link_pose[i], g, p);
      } else {
        setPose(s.link_pose[i], g * a.a_t_[i], p);
      }
    }
    setPose(s.flange, g * a.flange_rot_, g * a.flange_pos_ + p);
    setPose(s.tool, g * a.tool_rot_, g * a.tool_pos_ + p);
  }

  static COCARRY_ARM_INLINE void flangeJacobian(const ArmKinematics& a, const Vector7d& q, Eigen::Isometry3d& flange,
                                                Matrix6x7d& j) {
    Eigen::Matrix3d g = Eigen::Matrix3d::Identity();
    Eigen::Vector3d p = Eigen::Vector3d::Zero();
    double sn[kNumArmJoints], cs[kNumArmJoints];
    for (int i = 0; i < kNumArmJoints; ++i) fastSinCos(q[i], sn[i], cs[i]);
    Eigen::Matrix<double, 3, kNumArmJoints> pos;
    for (int i = 0; i < kNumArmJoints; ++i) {
      advance(g, p, a.c_[i], a.d_[i], sn[i], cs[i]);
      pos.col(i) = p;
      j.block<3, 1>(3, i) = g.col(2);
    }
    const Eigen::Vector3d pf = g * a.flange_pos_ + p;
    setPose(flange, g * a.flange_rot_, pf);
    for (int i = 0; i < kNumArmJoints; ++i) j.block<3, 1>(0, i) = j.block<3, 1>(3, i).cross(pf - pos.col(i));
  }

  static void forwardPortable(const ArmKinematics& a, const Vector7d& q, ArmState& s) { forward(a, q, s); }
  static void flangeJacobianPortable(const ArmKinematics& a, const Vector7d& q, Eigen::Isometry3d& f, Matrix6x7d& j) {
    flangeJacobian(a, q, f, j);
  }
#if COCARRY_ARM_AVX2
  __attribute__((target("avx2,fma"))) static void forwardAvx2(const ArmKinematics& a, const Vector7d& q, ArmState& s) {
    forward(a, q, s);
  }
  __attribute__((target("avx2,fma"))) static void flangeJacobianAvx2(const ArmKinematics& a, const Vector7d& q,
                                                                     Eigen::Isometry3d& f, Matrix6x7d& j) {
    flangeJacobian(a, q, f, j);
  }
#endif
};

namespace {
#if COCARRY_ARM_AVX2
bool cpuHasAvx2() {
  __builtin_cpu_init();
  return __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
}
// Zero (portable) until dynamic initialisation: a call from another static initialiser takes the portable path.
const bool kArmAvx2 = cpuHasAvx2();
#endif
}  // namespace

void ArmKinematics::forward(const Vector7d& q, ArmState& s) const {
#if COCARRY_ARM_AVX2
  if (kArmAvx2) return ArmKernels::forwardAvx2(*this, q, s);
#endif
  ArmKernels::forwardPortable(*this, q, s);
}

void ArmKinematics::flangePoseAndJacobian(const Vector7d& q, Eigen::Isometry3d& flange, Matrix6x7d& j) const {
#if COCARRY_ARM_AVX2
  if (kArmAvx2) return ArmKernels::flangeJacobianAvx2(*this, q, flange, j);
#endif
  ArmKernels::flangeJacobianPortable(*this, q, flange, j);
}

Eigen::Isometry3d ArmKinematics::flangePose(const Vector7d& q) const {
  ArmState s;
  forward(q, s);
  return s.flange;
}

Matrix6x7d ArmKinematics::pointJacobian(const ArmState& s, const Eigen::Vector3d& point) const {
  Matrix6x7d j;
  for (int i = 0; i < kNumArmJoints; ++i) {
    j.block<3, 1>(0, i) = s.joint_axis[i].cross(point - s.joint_pos[i]);
    j.block<3, 1>(3, i) = s.joint_axis[i];
  }
  return j;
}

Matrix6x7d ArmKinematics::flangeJacobian(const ArmState& s) const {
  return pointJacobian(s, s.flange.translation());
}

Vector7d ArmKinematics::gravityTorques(const ArmState& s, const GravityOptions& opt,
                                       std::array<Eigen::Vector3d, kNumArmJoints>* lever) const {
  // tau_i = axis_i . ( sum_{j>=i} (c_j - p_i) x m_j g_up ) computed by a backward sweep of mass and first moment.
  const Eigen::Vector3d g_up(0, 0, opt.g);
  Vector7d tau;
  double mass = 0;
  Eigen::Vector3d moment = Eigen::Vector3d::Zero();  // sum m_j c_j
  const auto& last = s.link_pose[kNumArmJoints - 1];
  if (opt.include_tool && tool_lumped_.mass > 0) {
    mass += tool_lumped_.mass;
    moment += tool_lumped_.mass * (last * tool_lumped_.com);
  }
  if (opt.payload_kg > 0) {
    mass += opt.payload_kg;
    moment += opt.payload_kg * s.tool.translation();
  }
  for (int i = kNumArmJoints - 1; i >= 0; --i) {
    const PointMass& l = model_.joints[i].link;
    mass += l.mass;
    moment += l.mass * (s.link_pose[i] * l.com);
    const Eigen::Vector3d h = moment - mass * s.joint_pos[i];
    if (lever) (*lever)[i] = h;
    tau[i] = s.joint_axis[i].dot(h.cross(g_up));
  }
  return tau;
}

Vector7d ArmKinematics::gravityTorques(const Vector7d& q, const GravityOptions& opt) const {
  ArmState s;
  forward(q, s);
  return gravityTorques(s, opt);
}

}  // namespace cocarry
