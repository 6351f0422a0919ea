// Speed of the model and controller maths, with Orocos KDL on the same chain in the same run as the reference.
// Every benchmark changes all joints between calls (KDL caches joint rotations while an angle is unchanged).
// Run: build/bench/bench_model  (results in BENCHMARKS.md)
#include <benchmark/benchmark.h>

#include <cmath>
#include <random>
#include <stdexcept>

#include "cocarry/control/whole_body_controller.hpp"
#include "cocarry/model/force_capability.hpp"
#include "cocarry/model/pseudoinverse.hpp"

#ifdef COCARRY_HAVE_KDL
#include <kdl/chain.hpp>
#include <kdl/chaindynparam.hpp>
#include <kdl/chainfksolverpos_recursive.hpp>
#include <kdl/chainjnttojacsolver.hpp>
#endif

using namespace cocarry;

namespace {

const RobotModel& model() {
  static const RobotModel m = RobotModel::load(defaultUrdfPath());
  return m;
}

/// 256 random configurations around the paper's q0, cycled through by every benchmark.
const std::vector<Vector7d>& configs() {
  static const std::vector<Vector7d> c = [] {
    std::mt19937_64 rng(1);
    std::uniform_real_distribution<double> u(-0.3, 0.3);
    Vector7d q0;
    q0 << 0, 44, 0, 101, 0, -55, 0;
    q0 *= M_PI / 180.0;
    std::vector<Vector7d> v;
    for (int i = 0; i < 256; ++i) v.push_back(q0 + Vector7d::NullaryExpr([&](Eigen::Index) { return u(rng); }));
    return v;
  }();
  return c;
}

void BM_FkAndWholeBodyJacobian(benchmark::State& st) {
  const WmmKinematics k(model());
  WmmState s;
  size_t i = 0;
  for (auto _ : st) {
    k.compute(PlatformPose{0.1, 0.2, 0.3}, configs()[i++ & 255], s);
    benchmark::DoNotOptimize(s.jacobian.data());
  }
}
BENCHMARK(BM_FkAndWholeBodyJacobian);

void BM_FkAndArmJacobian(benchmark::State& st) {
  const ArmKinematics arm(model());
  ArmState s;
  size_t i = 0;
  for (auto _ : st) {
    arm.forward(configs()[i++ & 255], s);
    Matrix6x7d j = arm.flangeJacobian(s);
    benchmark::DoNotOptimize(j.data());
  }
}
BENCHMARK(BM_FkAndArmJacobian);

// The fast path (ArmKinematics::flangePoseAndJacobian): flange pose and Jacobian only, no link poses.
void BM_FkAndArmJacobianFast(benchmark::State& st) {
  const ArmKinematics arm(model());
  Eigen::Isometry3d f;
  Matrix6x7d j;
  size_t i = 0;
  for (auto _ : st) {
    arm.flangePoseAndJacobian(configs()[i++ & 255], f, j);
    benchmark::DoNotOptimize(j.data());
    benchmark::DoNotOptimize(f.data());
  }
}
BENCHMARK(BM_FkAndArmJacobianFast);

void BM_GravityTorques(benchmark::State& st) {
  const ArmKinematics arm(model());
  const GravityOptions opt{true, 1.0, 9.81};
  size_t i = 0;
  for (auto _ : st) {
    Vector7d t = arm.gravityTorques(configs()[i++ & 255], opt);
    benchmark::DoNotOptimize(t.data());
  }
}
BENCHMARK(BM_GravityTorques);

void BM_WeightedPinvAndProjector(benchmark::State& st) {
  const WmmKinematics k(model());
  std::vector<Matrix6x11d> js;
  WmmState s;
  for (const auto& q : configs()) {
    k.compute(PlatformPose{}, q, s);
    js.push_back(s.jacobian);
  }
  const Vector11d w = ControllerParams().w;
  Eigen::Matrix<double, 11, 6> jp;
  size_t i = 0;
  for (auto _ : st) {
    const Matrix6x11d& j = js[i++ & 255];
    weightedPinv<6, 11>(j, w, PinvOptions{}, jp, st.range(0) != 0);
    Matrix11d n = Matrix11d::Identity() - jp * j;
    benchmark::DoNotOptimize(n.data());
  }
}
// exact_sigma_min 1: the previous cost (an eigensolve every call); 0: the controller's (Cholesky threshold test).
BENCHMARK(BM_WeightedPinvAndProjector)->ArgName("exact_sigma_min")->Arg(0)->Arg(1);

void BM_SigmaAndGradient(benchmark::State& st) {
  const ArmKinematics arm(model());
  const ForceCapability fc(arm, CapabilityParams{});
  size_t i = 0;
  for (auto _ : st) {
    CapabilityValue v;
    Vector7d g = fc.gradient(configs()[i++ & 255], &v);
    benchmark::DoNotOptimize(g.data());
  }
}
BENCHMARK(BM_SigmaAndGradient);

// The previous scheme, kept as the reference: forward differences, 8 evaluations of sigma (8 FK passes).
void BM_SigmaAndGradientForwardDifference(benchmark::State& st) {
  const ArmKinematics arm(model());
  const ForceCapability fc(arm, CapabilityParams{});
  size_t i = 0;
  for (auto _ : st) {
    CapabilityValue v;
    Vector7d g = fc.gradientForwardDifference(configs()[i++ & 255], &v);
    benchmark::DoNotOptimize(g.data());
  }
}
BENCHMARK(BM_SigmaAndGradientForwardDifference);

// One whole 1 kHz step: FK, 6x11 Jacobian, admittance, weighted pinv, sigma gradient, null-space projection,
// limit handling and rate limiting. The state follows the command (kinematic integration), as on the robot.
void BM_ControllerTick(benchmark::State& st) {
  const WmmKinematics k(model());
  ControllerParams p;
  WholeBodyController c(k, p);
  c.setMode(ControlMode::Admittance);
  ControllerInput in;
  in.state.tau_limit = model().effortLimits();
  in.state.q.tail<7>() = configs()[0];
  in.wrench_valid = true;
  size_t i = 0;
  for (auto _ : st) {
    in.state.utime += 1000;
    in.wrench_utime = in.state.utime;
    in.wrench[0] = 5.0 * std::sin(1e-3 * static_cast<double>(i));  // a person pushing to and fro
    in.wrench[2] = 5.0 * std::cos(1e-3 * static_cast<double>(i++));
    const ControllerOutput& out = c.tick(in);
    in.state.pose = k.integratePlatform(in.state.pose, out.v.head<4>(), p.dt);
    in.state.q += out.v * p.dt;
    in.state.qd = out.v;
    benchmark::DoNotOptimize(out.v.data());
  }
}
BENCHMARK(BM_ControllerTick);

// Worst case: every tick a jump to another configuration, so the references lead and bounds bind (limit handling
// iterates, one pseudoinverse per pinned input).
void BM_ControllerTickWorstCase(benchmark::State& st) {
  const WmmKinematics k(model());
  WholeBodyController c(k, ControllerParams{});
  c.setMode(ControlMode::Admittance);
  ControllerInput in;
  in.state.tau_limit = model().effortLimits();
  in.wrench_valid = true;
  in.wrench[2] = 5.0;
  size_t i = 0;
  for (auto _ : st) {
    in.state.q.tail<7>() = configs()[i++ & 255];
    in.state.utime += 1000;
    in.wrench_utime = in.state.utime;
    const ControllerOutput& out = c.tick(in);
    benchmark::DoNotOptimize(out.v.data());
  }
}
BENCHMARK(BM_ControllerTickWorstCase);

#ifdef COCARRY_HAVE_KDL
KDL::Frame toKdl(const Eigen::Isometry3d& t) {
  const Eigen::Matrix3d& r = t.linear();
  return KDL::Frame(KDL::Rotation(r(0, 0), r(0, 1), r(0, 2), r(1, 0), r(1, 1), r(1, 2), r(2, 0), r(2, 1), r(2, 2)),
                    KDL::Vector(t.translation().x(), t.translation().y(), t.translation().z()));
}

/// The same chain for KDL, from the same RobotModel (URDF): segment i = joint i, then the origin of joint i+1.
KDL::Chain kdlChain() {
  const RobotModel& m = model();
  KDL::Chain chain;
  chain.addSegment(KDL::Segment("mount", KDL::Joint(KDL::Joint::None), toKdl(m.joints[0].origin)));
  for (int i = 0; i < kNumArmJoints; ++i) {
    const Eigen::Isometry3d tip = i + 1 < kNumArmJoints ? m.joints[i + 1].origin : m.last_link_to_flange;
    PointMass pm = m.joints[i].link;
    if (i + 1 == kNumArmJoints) {  // tool bodies lumped into the last link (as ArmKinematics does for gravity)
      for (const auto& b : m.tool_bodies) {
        const double mm = pm.mass + b.second.mass;
        pm.com = (pm.mass * pm.com + b.second.mass * b.second.com) / mm;
        pm.mass = mm;
      }
    }
    const KDL::RigidBodyInertia in_link(pm.mass, KDL::Vector(pm.com.x(), pm.com.y(), pm.com.z()),
                                        KDL::RotationalInertia(pm.inertia(0, 0), pm.inertia(1, 1), pm.inertia(2, 2),
                                                               pm.inertia(0, 1), pm.inertia(0, 2), pm.inertia(1, 2)));
    const KDL::Vector axis(m.joints[i].axis.x(), m.joints[i].axis.y(), m.joints[i].axis.z());
    chain.addSegment(KDL::Segment(m.joints[i].name,
                                  KDL::Joint(m.joints[i].name, KDL::Vector::Zero(), axis, KDL::Joint::RotAxis),
                                  toKdl(tip), toKdl(tip).Inverse() * in_link));
  }
  return chain;
}

void BM_KDL_FkAndArmJacobian(benchmark::State& st) {
  const KDL::Chain chain = kdlChain();
  KDL::ChainFkSolverPos_recursive fk(chain);
  KDL::ChainJntToJacSolver jac(chain);
  KDL::JntArray q(7);
  KDL::Frame f;
  KDL::Jacobian j(7);
  size_t i = 0;
  for (auto _ : st) {
    q.data = configs()[i++ & 255];
    fk.JntToCart(q, f);
    jac.JntToJac(q, j);
    benchmark::DoNotOptimize(j.data.data());
  }
}
BENCHMARK(BM_KDL_FkAndArmJacobian);

void BM_KDL_GravityTorques(benchmark::State& st) {
  const KDL::Chain chain = kdlChain();
  KDL::ChainDynParam dyn(chain, KDL::Vector(0, 0, -9.81));
  KDL::JntArray q(7), g(7);
  size_t i = 0;
  for (auto _ : st) {
    q.data = configs()[i++ & 255];
    dyn.JntToGravity(q, g);
    benchmark::DoNotOptimize(g.data.data());
  }
}
BENCHMARK(BM_KDL_GravityTorques);

/// Same chain, same answers: refuse to compare speeds otherwise.
void checkKdlAgrees() {
  const KDL::Chain chain = kdlChain();
  KDL::ChainFkSolverPos_recursive fk(chain);
  KDL::ChainDynParam dyn(chain, KDL::Vector(0, 0, -9.81));
  const ArmKinematics arm(model());
  for (const auto& qq : configs()) {
    KDL::JntArray q(7), g(7);
    q.data = qq;
    KDL::Frame f;
    fk.JntToCart(q, f);
    dyn.JntToGravity(q, g);
    const Eigen::Vector3d p = arm.flangePose(qq).translation();
    const Vector7d tau = arm.gravityTorques(qq, GravityOptions{true, 0.0, 9.81});
    if ((p - Eigen::Vector3d(f.p.x(), f.p.y(), f.p.z())).norm() > 1e-9 || (tau - g.data).norm() > 1e-6)
      throw std::runtime_error("KDL chain disagrees with ArmKinematics: not the same chain");
  }
}
#endif

}  // namespace

int main(int argc, char** argv) {
#ifdef COCARRY_HAVE_KDL
  checkKdlAgrees();
#endif
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
