#include "cocarry/tools/model/model_cli.hpp"

#include <cmath>

#include "cocarry/model/force_capability.hpp"
#include "cocarry/model/mecanum.hpp"
#include "cocarry/model/wmm_kinematics.hpp"
#include "cocarry/util/limits.hpp"
#include "cocarry/util/parse.hpp"

namespace cocarry::tools {
using nlohmann::json;

namespace {
json vec(const Eigen::Ref<const Eigen::VectorXd>& v) {
  return std::vector<double>(v.data(), v.data() + v.size());
}
json mat(const Eigen::Ref<const Eigen::MatrixXd>& m) {
  json rows = json::array();
  for (Eigen::Index r = 0; r < m.rows(); ++r) rows.push_back(vec(m.row(r).transpose()));
  return rows;
}
// The paper's convention: q's first four entries are the wheel angles; the platform pose is the task-frame origin.
WmmState state(const RobotModel& m, const Vector11d& q) {
  const WmmKinematics k(m);
  WmmState s;
  k.compute(PlatformPose{}, q.tail<7>(), s);
  return s;
}
}  // namespace

Vector11d parseQ(const std::string& text, bool degrees) {
  const std::vector<double> v = parseDoubleList(text, "--q", kNumInputs);
  Vector11d q;
  for (int i = 0; i < kNumInputs; ++i) q[i] = degrees ? v[i] * M_PI / 180.0 : v[i];
  return q;
}

json fk(const RobotModel& m, const Vector11d& q) {
  const WmmState s = state(m, q);
  const Eigen::Quaterniond r(s.flange_world.linear());
  return {{"frame", "task"},
          {"flange_position_m", vec(s.flange_world.translation())},
          {"flange_quaternion_wxyz", {r.w(), r.x(), r.y(), r.z()}},
          {"flange_rotation", mat(s.flange_world.linear())},
          {"tool_position_m", vec(s.tool_world.translation())}};
}

json jacobian(const RobotModel& m, const Vector11d& q) {
  const WmmState s = state(m, q);
  const Mecanum mec(m.wheels);
  return {{"frame", "task"},
          {"columns", "wheel FL, FR, RL, RR [rad/s]; joints 1-7 [rad/s]"},
          {"rows", "flange linear velocity [m/s] (3), angular velocity [rad/s] (3)"},
          {"J", mat(s.jacobian)},
          {"J_m_arm_base", mat(s.arm_jacobian_base)},
          {"G", mat(mec.G(0.0))}};
}

json gravity(const RobotModel& m, const Vector11d& q, double payload_kg) {
  if (!(payload_kg >= 0) || !std::isfinite(payload_kg)) throw InputError("--payload must be >= 0 kg");
  const ArmKinematics arm(m);
  const Vector7d with_tool = arm.gravityTorques(q.tail<7>(), GravityOptions{true, payload_kg, kGravity});
  const Vector7d arm_only = arm.gravityTorques(q.tail<7>(), GravityOptions{false, 0.0, kGravity});
  return {{"payload_kg", payload_kg},
          {"payload_point", "tool_frame"},
          {"tau_Nm", vec(with_tool)},
          {"tau_arm_only_Nm", vec(arm_only)},
          {"tau_limit_Nm", vec(m.effortLimits())},
          {"convention", "torque the motors supply to hold still (URDF joint axes)"}};
}

json capability(const RobotModel& m, const Vector11d& q, double payload_kg) {
  const ArmKinematics arm(m);
  const CapabilityParams p;
  const ForceCapability fc(arm, p);
  CapabilityValue v;
  const Vector7d g = fc.gradient(q.tail<7>(), &v);
  ArmState s;
  arm.forward(q.tail<7>(), s);
  const Vector7d tau_load = arm.pointJacobian(s, s.tool.translation()).topRows<3>().transpose() *
                            Eigen::Vector3d(0, 0, payload_kg * kGravity);
  return {{"sigma1", v.sigma1},
          {"sigma2", v.sigma2},
          {"sigma", v.sigma},
          {"grad_sigma", vec(g)},
          {"params", {{"u", vec(p.u)}, {"w_tau", vec(p.w_tau)}, {"alpha", p.alpha}, {"w1", p.w1}, {"w2", p.w2}}},
          {"payload_kg", payload_kg},
          {"load_torque_Nm", vec(tau_load)},
          {"weighted_load_torque_Nm", weightedTorqueNorm(tau_load, p.w_tau)}};
}

}  // namespace cocarry::tools
